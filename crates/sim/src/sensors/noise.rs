//! Fast seeded noise for the sensor models: millions of draws per simulated second, so a
//! small-state generator (xoshiro256++) rather than ChaCha, seeded from the run's seed so a run
//! is repeatable bit for bit.

/// xoshiro256++ (Blackman and Vigna): 256 bits of state, 2^256 - 1 period, passes BigCrush.
#[derive(Clone, Debug)]
pub struct FastRng {
    s: [u64; 4],
    /// A second normal deviate from the last Box-Muller pair.
    spare: Option<f64>,
}

impl FastRng {
    /// A generator from `seed`, its state filled by SplitMix64 (never all zero).
    pub fn new(seed: u64) -> Self {
        let mut z = seed;
        let mut next = || {
            z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut x = z;
            x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            x ^ (x >> 31)
        };
        Self { s: [next(), next(), next(), next()], spare: None }
    }

    /// A generator for stream `stream` of `seed`: independent sensors draw from separate streams.
    pub fn stream(seed: u64, stream: u64) -> Self {
        Self::new(seed ^ stream.wrapping_mul(0xD134_2543_DE82_EF95).rotate_left(17))
    }

    /// 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let out = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        out
    }

    /// Uniform in [0, 1).
    #[inline]
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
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
