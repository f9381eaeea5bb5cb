//! Fast seeded noise for the sensor models: millions of draws per simulated second, so a
//! small-state generator (xoshiro256++, `rand_xoshiro`) rather than ChaCha, seeded from the
//! run's seed so a run is repeatable bit for bit. What is here is only what the sensors draw on
//! top of its 64-bit outputs: uniforms, Box-Muller normals and cheap Irwin-Hall deviates.

use rand::Rng;
use rand_xoshiro::Xoshiro256PlusPlus;
use rand_xoshiro::rand_core::{RngCore, SeedableRng};

/// xoshiro256++ (Blackman and Vigna): 256 bits of state, 2^256 - 1 period, passes BigCrush.
#[derive(Clone, Debug)]
pub struct FastRng {
    bits: Xoshiro256PlusPlus,
    /// A second normal deviate from the last Box-Muller pair.
    spare: Option<f64>,
}

impl FastRng {
    /// A generator from `seed`, its state four SplitMix64 outputs (`seed_from_u64`).
    pub fn new(seed: u64) -> Self {
        Self { bits: Xoshiro256PlusPlus::seed_from_u64(seed), spare: None }
    }

    /// A generator for stream `stream` of `seed`: independent sensors draw from separate streams.
    pub fn stream(seed: u64, stream: u64) -> Self {
        Self::new(seed ^ stream.wrapping_mul(0xD134_2543_DE82_EF95).rotate_left(17))
    }

    /// 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.bits.next_u64()
    }

    /// Uniform in [0, 1): the top 53 bits over 2^53.
    #[inline]
    pub fn uniform(&mut self) -> f64 {
        self.bits.random()
    }

    /// Uniform in [lo, hi).
    #[inline]
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// True with probability `p`.
    #[inline]
    pub fn chance(&mut self, p: f64) -> bool {
        self.uniform() < p
    }

    /// A standard normal deviate (Box-Muller, both values used).
    #[inline]
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let u1 = 1.0 - self.uniform(); // (0, 1]
        let u2 = self.uniform();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }

    /// Four approximately normal f32 deviates from one draw: each the sum of four 16-bit
    /// uniforms (Irwin-Hall), centred and scaled to unit variance. Cheap enough for per-sample
    /// noise; its tails end at +-3.46 sigma, which the front-end filters smooth over.
    #[inline]
    pub fn normal4_f32(&mut self) -> [f32; 4] {
        // Sum of 4 uniforms on [0, 1): mean 2, variance 4/12.
        const SCALE: f32 = 1.0 / 65536.0;
        const NORM: f32 = 1.732_050_8; // 1/sqrt(4/12)
        let mut out = [0.0f32; 4];
        for o in &mut out {
            let w = self.next_u64();
            let s = (w & 0xFFFF) + ((w >> 16) & 0xFFFF) + ((w >> 32) & 0xFFFF) + (w >> 48);
            *o = (s as f32 * SCALE - 2.0) * NORM;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The stream is the one of the hand-written generator this replaced (SplitMix64 seeding,
    /// xoshiro256++ outputs, uniforms from the top 53 bits), so seeded figures stay as they were:
    /// outputs 1-3 and 1000 by the reference algorithm.
    #[test]
    fn the_stream_is_the_reference_xoshiro256pp_seeded_by_splitmix64() {
        let want: [(u64, [u64; 3], u64); 2] = [
            (0, [0x5317_5d61_490b_23df, 0x61da_6f3d_c380_d507, 0x5c0f_df91_ec9a_7bfc], 0x3763_00fa_032f_6483),
            (7, [0x0e2c_1a00_2aae_913d, 0x2c0f_c8dd_fa4e_9e14, 0xb7b3_11b3_b0d4_5872], 0x0e99_781d_434a_21d9),
        ];
        for (seed, first, thousandth) in want {
            let mut r = FastRng::new(seed);
            let got: Vec<u64> = (0..1000).map(|_| r.next_u64()).collect();
            assert_eq!((&got[..3], got[999]), (&first[..], thousandth), "seed {seed}");
        }
        let (mut a, mut b) = (FastRng::new(5), FastRng::new(5));
        assert!((0..1000).all(|_| a.uniform() == (b.next_u64() >> 11) as f64 / (1u64 << 53) as f64));
    }

    #[test]
    fn same_seed_same_stream_and_streams_differ() {
        let (mut a, mut b) = (FastRng::new(7), FastRng::new(7));
        assert!((0..100).all(|_| a.next_u64() == b.next_u64()));
        let (mut c, mut d) = (FastRng::stream(7, 1), FastRng::stream(7, 2));
        assert!((0..100).any(|_| c.next_u64() != d.next_u64()));
    }

    #[test]
    fn moments_are_right() {
        let mut r = FastRng::new(1);
        let n = 200_000;
        let (mut m, mut v) = (0.0, 0.0);
        for _ in 0..n {
            let z = r.normal();
            m += z;
            v += z * z;
        }
        assert!((m / n as f64).abs() < 0.01 && (v / n as f64 - 1.0).abs() < 0.015);
        let (mut m4, mut v4) = (0.0f64, 0.0f64);
        for _ in 0..n / 4 {
            for z in r.normal4_f32() {
                m4 += z as f64;
                v4 += (z * z) as f64;
            }
        }
        assert!((m4 / n as f64).abs() < 0.01 && (v4 / n as f64 - 1.0).abs() < 0.015);
        let u: f64 = (0..n).map(|_| r.uniform()).sum::<f64>() / n as f64;
        assert!((u - 0.5).abs() < 0.005);
    }
}
