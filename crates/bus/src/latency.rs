//! A node's recent durations (its tick times, the ages of the stamps it reports) for the
//! percentiles the executors publish on `system/health`.
//!
//! A ring of the last [`WINDOW`] samples: p50 and p99 are order statistics of that ring
//! (sorted on demand, once a second), so they describe the last few seconds to minutes of a
//! node, not its whole life; the maximum is over the whole run.

/// Samples kept.
pub const WINDOW: usize = 2048;

/// The last [`WINDOW`] durations, ns, and the largest ever.
#[derive(Clone, Debug, Default)]
pub struct Window {
    buf: Vec<u64>,
    next: usize,
    max: u64,
    count: u64,
}

/// p50, p99 and max of a [`Window`], ns, and how many samples it has seen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Percentiles {
    /// Median of the window.
    pub p50: u64,
    /// 99th percentile of the window (nearest rank).
    pub p99: u64,
    /// Largest sample of the run.
    pub max: u64,
    /// Samples seen in the run.
    pub count: u64,
}

impl Window {
    /// Adds one sample, ns.
    pub fn push(&mut self, ns: u64) {
        if self.buf.len() < WINDOW {
            self.buf.push(ns);
        } else {
            self.buf[self.next] = ns;
        }
        self.next = (self.next + 1) % WINDOW;
        self.max = self.max.max(ns);
        self.count += 1;
    }

    /// The window's percentiles (all zero before the first sample).
    pub fn percentiles(&self) -> Percentiles {
        if self.buf.is_empty() {
            return Percentiles::default();
        }
        let mut v = self.buf.clone();
        v.sort_unstable();
        // Nearest rank: the smallest sample with at least q of the window at or below it.
        let rank = |q: f64| v[((q * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1];
        Percentiles { p50: rank(0.50), p99: rank(0.99), max: self.max, count: self.count }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_by_nearest_rank() {
        let mut w = Window::default();
        assert_eq!(w.percentiles(), Percentiles::default());
        for x in 1..=100 {
            w.push(x);
        }
        assert_eq!(w.percentiles(), Percentiles { p50: 50, p99: 99, max: 100, count: 100 });
    }

    #[test]
    fn the_window_forgets_old_samples_but_not_the_maximum() {
        let mut w = Window::default();
        w.push(1_000_000);
        for _ in 0..WINDOW {
            w.push(5);
        }
        let p = w.percentiles();
        assert_eq!((p.p50, p.p99, p.max, p.count), (5, 5, 1_000_000, WINDOW as u64 + 1));
    }
}
