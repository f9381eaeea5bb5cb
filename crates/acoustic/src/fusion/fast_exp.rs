//! `exp(-z)` for the likelihoods, branch-free so the weighting loop vectorises.
//!
//! With `k = round(z / ln 2)` and `r = z - k ln 2` in `[-ln 2 / 2, ln 2 / 2]`,
//! `exp(-z) = 2^-k exp(-r)`: `2^-k` is built in the exponent bits, and `exp(-r)` is its Taylor
//! polynomial to degree 7 (truncation `r^8 / 8! <= 5e-9`), so the relative error is under 1e-8,
//! measured against `f64::exp`. The rounding is the `1.5 2^52` trick (adding it leaves `k` in the
//! low mantissa bits), which needs no float-to-int conversion. `z` is clamped to `[0, 600]`:
//! `exp(-600)` is 2.6e-261, still a normal number, so no weight turns subnormal.

/// `1.5 * 2^52`: adding it rounds a small non-negative float to an integer in the low bits.
const ROUND: f64 = 6_755_399_441_055_744.0;
/// Largest `z` evaluated.
pub const MAX_Z: f64 = 600.0;

/// `exp(-z)` for `z` in `[0, 600]` (clamped outside; NaN gives `exp(-600)`), relative error
/// under 1e-8.
#[inline(always)]
pub fn exp_neg(z: f64) -> f64 {
    let z = if z < MAX_Z { z.max(0.0) } else { MAX_Z };
    let shifted = z * std::f64::consts::LOG2_E + ROUND;
    let k = shifted - ROUND;
    let r = z - k * std::f64::consts::LN_2;
    // exp(-r), Horner.
    let x = -r;
    let p = 1.0 / 5040.0;
    let p = p * x + 1.0 / 720.0;
    let p = p * x + 1.0 / 120.0;
    let p = p * x + 1.0 / 24.0;
    let p = p * x + 1.0 / 6.0;
    let p = p * x + 0.5;
    let p = p * x + 1.0;
    let p = p * x + 1.0;
    // 2^-k: the biased exponent 1023 - k, with k in the low bits of `shifted`.
    let pow = f64::from_bits((1023u64 + ROUND.to_bits()).wrapping_sub(shifted.to_bits()) << 52);
    p * pow
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_error_under_1e8_on_the_whole_range() {
        let mut worst = 0f64;
        for i in 0..=600_000 {
            let z = i as f64 * 1e-3;
            let e = (exp_neg(z) / (-z).exp() - 1.0).abs();
            worst = worst.max(e);
        }
        assert!(worst < 1e-8, "worst relative error {worst:e}");
        assert_eq!(exp_neg(0.0), 1.0);
        assert_eq!(exp_neg(-3.0), 1.0);
        assert_eq!(exp_neg(1e9), exp_neg(MAX_Z));
        assert!(exp_neg(MAX_Z).is_normal());
        assert!(exp_neg(f64::NAN).is_finite());
    }
}
