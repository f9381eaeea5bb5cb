//! The heartbeat's rate: pure logic on a clock it is handed, so the 2 Hz is testable without
//! waiting and the same code runs on an `Instant` (the link's timer) or a simulated clock.

use std::time::Duration;

/// Says when a periodic beat is due. Beats are scheduled on a fixed grid from the first one
/// (no drift from late wake-ups); when the clock jumps more than a period, the missed beats are
/// skipped rather than sent in a burst (a burst would make the judges' rate wrong the other way).
#[derive(Debug, Clone, Copy)]
pub struct Pacer {
    period: Duration,
    next: Option<Duration>,
}

impl Pacer {
    /// A pacer of `period`; the first call to [`Self::due`] beats.
    pub fn new(period: Duration) -> Self {
        Self { period, next: None }
    }

    /// The period.
    pub fn period(&self) -> Duration {
        self.period
    }

    /// True when a beat is due at `now` (time since any fixed epoch), and schedules the next.
    pub fn due(&mut self, now: Duration) -> bool {
        match self.next {
            Some(next) if now < next => false,
            Some(next) => {
                let mut n = next + self.period;
                if n <= now {
                    // More than a period late: back on the grid, after now.
                    let behind = (now - next).as_nanos() / self.period.as_nanos().max(1);
                    n = next + self.period * (behind as u32 + 1);
                }
                self.next = Some(n);
                true
            }
            None => {
                self.next = Some(now + self.period);
                true
            }
        }
    }

    /// When the next beat is due (`None` before the first).
    pub fn next_due(&self) -> Option<Duration> {
        self.next
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_hertz_on_a_grid_whatever_the_polling() {
        let mut p = Pacer::new(Duration::from_millis(500));
        // Polled every 7 ms for 10 s: 20 beats (t = 0, 0.5, ..., 9.5), each within a poll of
        // its grid time.
        let mut beats = Vec::new();
        for k in 0..=(10_000 / 7) {
            let t = Duration::from_millis(k * 7);
            if t >= Duration::from_secs(10) {
                break;
            }
            if p.due(t) {
                beats.push(t);
            }
        }
        assert_eq!(beats.len(), 20, "{beats:?}");
        for (i, b) in beats.iter().enumerate() {
            let grid = Duration::from_millis(500 * i as u64);
            assert!(*b >= grid && *b < grid + Duration::from_millis(7), "beat {i} at {b:?}");
        }
    }

    #[test]
    fn a_stall_skips_beats_instead_of_bursting() {
        let mut p = Pacer::new(Duration::from_millis(500));
        assert!(p.due(Duration::ZERO));
        // Stalled 2.2 s: one beat, then the grid resumes at 2.5 s.
        assert!(p.due(Duration::from_millis(2200)));
        assert!(!p.due(Duration::from_millis(2300)));
        assert_eq!(p.next_due(), Some(Duration::from_millis(2500)));
        assert!(p.due(Duration::from_millis(2500)));
    }
}
