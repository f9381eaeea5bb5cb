//! The Realtime executor's clock: the wall clock on the boat, or a simulator's clock followed
//! from `system/clock` when the sensors come from `robotx sim --serve` in another process.
//!
//! A followed clock maps wall time onto the simulator's: with the newest anchor `(s, w)` (the
//! simulator's stamp `s` received at wall time `w`) and the announced rate `k` (simulated
//! seconds per wall second),
//!
//! ```text
//! now = s + k (wall - w)
//! ```
//!
//! and it never goes back: a re-anchor that would move it backwards holds it until the wall
//! catches up. Periods and timeouts, given in the run's time, last `1/k` as long on the wall.

use robotx_msgs::Stamp;
use std::sync::Arc;
use std::sync::Mutex;
use std::sync::atomic::{AtomicI64, Ordering};
use std::time::Duration;

/// UTC now, ns: the wall clock. Only executors and drivers read it; nodes get the time from their
/// context.
pub fn wall_clock() -> Stamp {
    let ns =
        std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_nanos() as i64).unwrap_or(0);
    Stamp(ns)
}

/// A run's clock, shared by every node thread of a [`crate::Realtime`] executor.
#[derive(Clone, Debug)]
pub struct RunClock {
    inner: Arc<Inner>,
}

#[derive(Debug)]
struct Inner {
    /// Simulated seconds per wall second (1 for the wall clock).
    rate: f64,
    /// `None`: the wall clock itself.
    anchor: Option<Mutex<Anchor>>,
    /// The latest time handed out, ns (the clock never goes back).
    last: AtomicI64,
}

#[derive(Clone, Copy, Debug)]
struct Anchor {
    sim: Stamp,
    wall: Stamp,
}

/// Rates a followed clock accepts: a simulator from a hundredth of real time to a hundred times it.
pub const RATE_RANGE: core::ops::RangeInclusive<f64> = 0.01..=100.0;

impl RunClock {
    /// The wall clock (UTC ns).
    pub fn wall() -> Self {
        Self { inner: Arc::new(Inner { rate: 1.0, anchor: None, last: AtomicI64::new(i64::MIN) }) }
    }

    /// A clock that follows a simulator running at `rate`, anchored at `sim` now. `None` when the
    /// rate is outside [`RATE_RANGE`].
    pub fn follow(sim: Stamp, rate: f64) -> Option<Self> {
        if !(rate.is_finite() && RATE_RANGE.contains(&rate)) {
            return None;
        }
        let anchor = Anchor { sim, wall: wall_clock() };
        Some(Self { inner: Arc::new(Inner { rate, anchor: Some(Mutex::new(anchor)), last: AtomicI64::new(i64::MIN) }) })
    }

    /// True when this is the wall clock.
    pub fn is_wall(&self) -> bool {
        self.inner.anchor.is_none()
    }

    /// Simulated seconds per wall second.
    pub fn rate(&self) -> f64 {
        self.inner.rate
    }

    /// Re-anchors a followed clock: the simulator said `sim` just now. No effect on the wall clock.
    pub fn sync(&self, sim: Stamp) {
        if let Some(a) = &self.inner.anchor {
            let wall = wall_clock();
            match a.lock() {
                Ok(mut g) => *g = Anchor { sim, wall },
                Err(p) => *p.into_inner() = Anchor { sim, wall },
            }
        }
    }

    /// The run's time now.
    pub fn now(&self) -> Stamp {
        let wall = wall_clock();
        let t = match &self.inner.anchor {
            None => wall.0,
            Some(a) => {
                let g = match a.lock() {
                    Ok(g) => *g,
                    Err(p) => *p.into_inner(),
                };
                g.sim.0 + ((wall.0 - g.wall.0) as f64 * self.inner.rate) as i64
            }
        };
        let prev = self.inner.last.fetch_max(t, Ordering::Relaxed);
        Stamp(t.max(prev))
    }

    /// How long `d` of the run's time lasts on the wall.
    pub fn to_wall(&self, d: Duration) -> Duration {
        Duration::from_secs_f64(d.as_secs_f64() / self.inner.rate)
    }
}

impl Default for RunClock {
    fn default() -> Self {
        Self::wall()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_wall_clock_is_utc() {
        let c = RunClock::wall();
        let (a, b) = (wall_clock(), c.now());
        assert!(c.is_wall());
        assert!((b.0 - a.0).abs() < 1_000_000_000);
        assert_eq!(c.to_wall(Duration::from_millis(100)), Duration::from_millis(100));
    }

    #[test]
    fn a_followed_clock_runs_at_its_rate_from_its_anchor() {
        let c = RunClock::follow(Stamp::from_secs_f64(10.0), 4.0).expect("rate in range");
        let t0 = c.now();
        std::thread::sleep(Duration::from_millis(50));
        let t1 = c.now();
        let dt = (t1.0 - t0.0) as f64 * 1e-9;
        assert!((10.0..10.5).contains(&t0.secs_f64()), "{}", t0.secs_f64());
        assert!((0.19..0.6).contains(&dt), "4x of 50 ms wall is 0.2 s, got {dt}");
        assert_eq!(c.to_wall(Duration::from_millis(100)), Duration::from_millis(25));
    }

    #[test]
    fn a_followed_clock_never_goes_back() {
        let c = RunClock::follow(Stamp::from_secs_f64(100.0), 1.0).expect("rate in range");
        let a = c.now();
        c.sync(Stamp::from_secs_f64(50.0));
        let b = c.now();
        assert!(b >= a, "{b:?} < {a:?}");
        c.sync(Stamp::from_secs_f64(200.0));
        assert!(c.now().secs_f64() >= 200.0);
    }

    #[test]
    fn rates_out_of_range_are_refused() {
        for r in [0.0, -1.0, f64::NAN, f64::INFINITY, 1000.0] {
            assert!(RunClock::follow(Stamp::ZERO, r).is_none(), "{r}");
        }
    }
}
