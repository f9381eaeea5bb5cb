//! The filter's seeded generator: xoshiro256++ (Blackman and Vigna, 2019) from `rand_xoshiro`,
//! seeded through SplitMix64 (`seed_from_u64`), so the filter gives the same particles for the
//! same seed and bearings on every machine, with no wall clock. What is here is only what the
//! filter draws on top of the 64-bit outputs: uniforms (`u = (x >> 11) 2^-53` in `[0, 1)`),
//! Box-Muller normals and the cheap roughening pair.

use rand_xoshiro::Xoshiro256PlusPlus;
use rand_xoshiro::rand_core::{RngCore, SeedableRng};
use std::f64::consts::TAU;

/// xoshiro256++ with helpers for the distributions the filter draws from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rng(Xoshiro256PlusPlus);

impl Rng {
    /// A generator whose state is four SplitMix64 outputs from `seed` (never all zero).
    pub fn new(seed: u64) -> Self {
        Self(Xoshiro256PlusPlus::seed_from_u64(seed))
    }

    /// The next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }

    /// Uniform in `[0, 1)`.
    #[inline]
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in `[lo, hi)`.
    #[inline]
    pub fn uniform_in(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// Standard normal by Box-Muller, `sqrt(-2 ln u1) cos(2 pi u2)` with `u1` in `(0, 1]`.
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
    }

    /// Two independent draws of zero mean and unit variance, bounded, from one 64-bit draw:
    /// each the sum of four 8-bit uniforms (Irwin-Hall, n = 4), `(sum - 2) sqrt 3`, support
    /// `+-2 sqrt 3`. Close enough to a normal for roughening, and a few times cheaper than
    /// Box-Muller.
    #[inline]
    pub fn roughening_pair(&mut self) -> (f64, f64) {
        let x = self.next_u64();
        let four = |v: u64| (v & 0xff) + ((v >> 8) & 0xff) + ((v >> 16) & 0xff) + ((v >> 24) & 0xff);
        // Each 8-bit part, plus one half, over 2^8 is uniform on (0, 1).
        let scale = |sum: u64| ((sum as f64 + 2.0) * (1.0 / 256.0) - 2.0) * 3f64.sqrt();
        (scale(four(x)), scale(four(x >> 32)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The crate's stream is the hand-written one it replaced (the same seeding and outputs),
    /// so the filter's seeded figures stay: for seed 7 the first three outputs, and an FNV-1a
    /// fold of the next 997, as the reference algorithm gives them.
    #[test]
    fn seed_7_gives_the_reference_outputs() {
        let mut r = Rng::new(7);
        assert_eq!(
            [r.next_u64(), r.next_u64(), r.next_u64()],
            [0x0e2c_1a00_2aae_913d, 0x2c0f_c8dd_fa4e_9e14, 0xb7b3_11b3_b0d4_5872]
        );
        let fold = (3..1000).fold(0xcbf2_9ce4_8422_2325u64, |h, _| (h ^ r.next_u64()).wrapping_mul(0x0100_0000_01b3));
        assert_eq!(fold, 0x7181_e236_a1c6_559e);
    }

    #[test]
    fn same_seed_same_stream_other_seed_other_stream() {
        let (mut a, mut b, mut c) = (Rng::new(7), Rng::new(7), Rng::new(8));
        let xa: Vec<u64> = (0..8).map(|_| a.next_u64()).collect();
        let xb: Vec<u64> = (0..8).map(|_| b.next_u64()).collect();
        let xc: Vec<u64> = (0..8).map(|_| c.next_u64()).collect();
        assert_eq!(xa, xb);
        assert_ne!(xa, xc);
    }

    fn moments(mut f: impl FnMut() -> f64, n: usize) -> (f64, f64, f64, f64) {
        let (mut s, mut s2, mut lo, mut hi) = (0.0, 0.0, f64::INFINITY, f64::NEG_INFINITY);
        for _ in 0..n {
            let x = f();
            s += x;
            s2 += x * x;
            lo = lo.min(x);
            hi = hi.max(x);
        }
        let m = s / n as f64;
        (m, s2 / n as f64 - m * m, lo, hi)
    }

    #[test]
    fn distributions_have_their_moments() {
        let mut r = Rng::new(1);
        let (m, v, lo, hi) = moments(|| r.uniform(), 200_000);
        assert!((m - 0.5).abs() < 0.005 && (v - 1.0 / 12.0).abs() < 0.002 && lo >= 0.0 && hi < 1.0);
        let (m, v, _, _) = moments(|| r.normal(), 200_000);
        assert!(m.abs() < 0.01 && (v - 1.0).abs() < 0.02, "normal {m} {v}");
        let mut pairs = Vec::with_capacity(100_000);
        let mut i = 0;
        let (m, v, lo, hi) = moments(
            || {
                if i % 2 == 0 {
                    pairs.push(r.roughening_pair());
                }
                i += 1;
                let p = pairs[pairs.len() - 1];
                if i % 2 == 1 { p.0 } else { p.1 }
            },
            200_000,
        );
        assert!(m.abs() < 0.01 && (v - 1.0).abs() < 0.02, "roughening {m} {v}");
        assert!(lo > -2.0 * 3f64.sqrt() && hi < 2.0 * 3f64.sqrt());
        // The two halves are uncorrelated.
        let c: f64 = pairs.iter().map(|p| p.0 * p.1).sum::<f64>() / pairs.len() as f64;
        assert!(c.abs() < 0.02, "correlation {c}");
    }
}
