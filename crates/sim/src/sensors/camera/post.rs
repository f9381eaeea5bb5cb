//! From scene radiance to the sensor's bytes: motion blur, exposure, vignetting, sRGB, noise.
//!
//! - Motion blur: during an exposure `T` the camera turns by `omega T`; the image slides by
//!   `f |omega_y| T` pixels across and `f |omega_x| T` down (optical-frame rates). Both become box
//!   filters of that many pixels (rounded, at most 16), applied in linear light before the noise,
//!   as in a real sensor. At 4 ms and 0.5 rad/s of yaw that is 1.5 px.
//! - Exposure: `L * m * (1 - vignette r^2)`, `m` the exposure multiplier, `r` the normalised
//!   image radius (natural vignetting of a wide lens, compensated in part).
//! - Order: in a frame without blur the background's samples are exposed and encoded before
//!   they are interpolated (the encoding is then a quarter of the pixels' work), the parts at
//!   their pixels; with blur, every pixel is blurred in linear light and then encoded.
//! - sRGB encoding (a call-free quartic in `x^(1/4)`, see [`srgb255`]), then noise: `sigma` of full scale, from a
//!   precomputed buffer of Irwin-Hall deviates read at a fresh random offset per row and frame
//!   (cheap, and no pattern repeats from frame to frame), then rounding with saturation: the sun,
//!   its glint and lit LEDs clip at 255 like on the real sensor.

use super::{CameraParams, FrameCtx};
use crate::sensors::motion::BodyState;
use crate::sensors::noise::FastRng;
use robotx_calib::CameraCalib;

/// `255 * sRGB(x)` for `x > 0.0031308` as a quartic in `x^(1/4)`, least-squares fitted: within
/// 0.03 of a count over the range, and call-free, so the row loop vectorises.
const SRGB_Q: [f32; 5] = [-16.756_12, 52.063_9, 281.095_5, -80.091_26, 18.697_887];

/// `255 * sRGB(x)` for `x` in `[0, 1]`.
#[inline(always)]
pub(crate) fn srgb255(x: f32) -> f32 {
    let q = quartic_root(x);
    let poly = SRGB_Q[0] + q * (SRGB_Q[1] + q * (SRGB_Q[2] + q * (SRGB_Q[3] + q * SRGB_Q[4])));
    if x <= 0.003_130_8 { 12.92 * 255.0 * x } else { poly }
}
/// `x^(1/4)` for `x` in `[0.003, 1]` within 5e-5 (relative), from multiplies and adds only:
/// `y ~ x^(-1/4)` from the float's bits (the exponent field is a scaled `log2`, so
/// `K - bits(x) / 4` is a first guess within 10 %), two Newton steps `y <- y (5/4 - x y^4 / 4)`,
/// then `x^(1/4) = x y^3`. Two square roots cost twice as much in a vector loop, and this gives
/// the same bits in every build.
#[inline(always)]
fn quartic_root(x: f32) -> f32 {
    const K: u32 = 0x4F58_2000;
    let mut y = f32::from_bits(K.wrapping_sub(x.to_bits() >> 2));
    for _ in 0..2 {
        let y2 = y * y;
        y *= 1.25 - 0.25 * x * (y2 * y2);
    }
    x * (y * y * y)
}

/// Noise buffer length (plus a row's worth so a row never wraps).
pub(crate) const NOISE: usize = 1 << 18;
/// Longest blur box, px.
const MAX_BLUR: usize = 16;

/// Tables shared by every frame of a camera.
pub(crate) struct Post {
    /// Noise * 255, `NOISE + 3 * width` values.
    noise: Vec<f32>,
    /// Normalised `x^2` of each column and `y^2` of each row, for vignetting (one past the
    /// last column and row too: the background's samples reach `x = w`, `y = h`).
    x2: Vec<f32>,
    y2: Vec<f32>,
    /// `x^2` of the sample columns `x = 0, 2, .., w`.
    x2_samples: Vec<f32>,
    vignette: f32,
}

/// Exposure of one frame.
pub(crate) struct ExposeFrame<'a> {
    /// Exposure multiplier over the reference.
    pub scale: f32,
    /// Blur box lengths, px: horizontal, vertical (1: none).
    pub blur: [usize; 2],
    /// Noise buffer offset of each row.
    pub row_noise: &'a [u32],
    /// Multiplier of the sensor noise (1; more during a fault's noise burst).
    pub noise_gain: f32,
}

/// Per-thread buffers of the post-processing.
#[derive(Default)]
pub(crate) struct PostScratch {
    /// Prefix sums of one channel of a row.
    sums: Vec<f64>,
    /// Planar rows of the vertical blur.
    ring: Vec<[Vec<f32>; 3]>,
}

/// sRGB's transfer function.
#[cfg(test)]
fn srgb(x: f32) -> f32 {
    if x <= 0.003_130_8 { 12.92 * x } else { 1.055 * x.powf(1.0 / 2.4) - 0.055 }
}

impl Post {
    pub(crate) fn new(calib: &CameraCalib, p: &CameraParams, seed: u64) -> Self {
        let w = calib.width as usize;
        let mut rng = FastRng::stream(seed, 0x9015E);
        let sigma = p.noise_sigma * 255.0;
        let mut noise = Vec::with_capacity(NOISE + 3 * w + 4);
        while noise.len() < NOISE + 3 * w {
            noise.extend(rng.normal4_f32().map(|z| z * sigma));
        }
        let x2: Vec<f32> = (0..=w).map(|i| ((i as f64 - calib.cx) / calib.fx).powi(2) as f32).collect();
        let y2 = (0..=calib.height).map(|v| ((v as f64 - calib.cy) / calib.fy).powi(2) as f32).collect();
        let x2_samples = x2.iter().step_by(2).copied().collect();
        Self { noise, x2, y2, x2_samples, vignette: p.vignette }
    }

    /// Blurs, exposes, encodes and adds noise to row `y` (planar linear `rgb`, consumed) into
    /// `out` (interleaved RGB8); in a frame without blur (`ctx.display`) `rgb` is in display
    /// counts already and only gets the noise.
    #[inline(always)]
    pub(crate) fn finish_row(
        &self,
        ctx: &FrameCtx,
        y: usize,
        rgb: &mut [Vec<f32>; 3],
        s: &mut PostScratch,
        out: &mut [u8],
    ) {
        let w = ctx.width;
        let [hblur, _] = ctx.expose.blur;
        if hblur > 1 {
            for c in rgb.iter_mut() {
                box_blur_row(&mut c[..w], hblur, &mut s.sums);
            }
        }
        let (row_gain, k) = self.gains(ctx, y);
        let off = (ctx.expose.row_noise[y] as usize) % NOISE;
        let ng = ctx.expose.noise_gain;
        let x2 = &self.x2[..w];
        let [r, g, b] = rgb;
        let noise = &self.noise[off..off + 3 * w];
        if ctx.display {
            // Counts already: the noise and the rounding in the one pass that interleaves.
            let (nr, rest) = noise.split_at(w);
            let (ngr, nb) = rest.split_at(w);
            interleave_noisy(ctx.simd, &r[..w], &g[..w], &b[..w], nr, ngr, nb, ng, &mut out[..3 * w]);
            return;
        }
        for (c, ch) in [&mut *r, &mut *g, &mut *b].into_iter().enumerate() {
            encode_row(ctx.simd, &mut ch[..w], x2, &noise[c * w..(c + 1) * w], row_gain, k, ng);
        }
        interleave(ctx.simd, &r[..w], &g[..w], &b[..w], &mut out[..3 * w]);
    }

    /// Exposure and vignetting of row `y` (any `y` up to the height): the gain on the optical
    /// axis's column and its fall-off per unit `x^2`.
    fn gains(&self, ctx: &FrameCtx, y: usize) -> (f32, f32) {
        let scale = ctx.expose.scale;
        (scale * (1.0 - self.vignette * self.y2[y.min(self.y2.len() - 1)]), scale * self.vignette)
    }

    /// Exposes and encodes a background sample row `y` (linear planes, `w / 2 + 1` samples)
    /// to display counts in place, before the sensor's noise (which [`Post::finish_row`] adds per
    /// pixel): the interpolation between samples then runs on what the sensor outputs.
    pub(crate) fn encode_samples(&self, ctx: &FrameCtx, y: usize, rgb: &mut [Vec<f32>; 3]) {
        let (row_gain, k) = self.gains(ctx, y);
        let n = self.x2_samples.len();
        for ch in rgb.iter_mut() {
            encode_row(ctx.simd, &mut ch[..n], &self.x2_samples, &self.noise[..n], row_gain, k, 0.0);
        }
    }

    /// Exposes and encodes the pixels of row `y` in `xs` where `hit` (the parts, drawn in
    /// linear light over the display-space background) in place.
    pub(crate) fn encode_hits(
        &self,
        ctx: &FrameCtx,
        y: usize,
        xs: std::ops::Range<usize>,
        hit: &[u32],
        rgb: &mut [Vec<f32>; 3],
    ) {
        let (row_gain, k) = self.gains(ctx, y);
        for ch in rgb.iter_mut() {
            encode_where(ctx.simd, &mut ch[xs.clone()], &self.x2[xs.clone()], &hit[xs.clone()], row_gain, k);
        }
    }
}

super::simd_kernel! {
    /// [`encode_row`] without noise, where `hit` names a part.
    fn encode_where(ch: &mut [f32], x2: &[f32], hit: &[u32], gain: f32, k: f32) {
        let n = ch.len();
        let (x2, hit) = (&x2[..n], &hit[..n]);
        for i in 0..n {
            let v = (ch[i] * (gain - k * x2[i])).clamp(0.0, 1.0);
            ch[i] = if hit[i] != u32::MAX { srgb255(v).clamp(0.0, 255.0) } else { ch[i] };
        }
    }
}

/// `v + MAGIC` puts `round(v)` (half to even) in the low mantissa bits for `0 <= v < 2^22`: a
/// float-to-byte conversion without the saturating `as` casts' fix-ups, so it vectorises.
const MAGIC: f32 = 12_582_912.0;

super::simd_kernel! {
    /// Exposes (`gain - k x2`: exposure and vignetting), encodes to sRGB and adds noise times
    /// `ng`, in place: counts in `[0, 255]`, not yet rounded.
    fn encode_row(ch: &mut [f32], x2: &[f32], noise: &[f32], gain: f32, k: f32, ng: f32) {
        let n = ch.len();
        let (x2, noise) = (&x2[..n], &noise[..n]);
        for i in 0..n {
            let v = (ch[i] * (gain - k * x2[i])).clamp(0.0, 1.0);
            ch[i] = (srgb255(v) + ng * noise[i]).clamp(0.0, 255.0);
        }
    }
}

super::simd_kernel! {
    /// Rounds three planar rows of counts into interleaved RGB8.
    fn interleave(r: &[f32], g: &[f32], b: &[f32], out: &mut [u8]) {
        let n = r.len();
        let (g, b, out) = (&g[..n], &b[..n], &mut out[..3 * n]);
        for (x, px) in out.chunks_exact_mut(3).enumerate() {
            px[0] = (r[x] + MAGIC).to_bits() as u8;
            px[1] = (g[x] + MAGIC).to_bits() as u8;
            px[2] = (b[x] + MAGIC).to_bits() as u8;
        }
    }
}

super::simd_kernel! {
    /// Adds noise times `ng` to three planar rows of display counts, clamps them to `[0, 255]`
    /// and rounds them into interleaved RGB8.
    fn interleave_noisy(r: &[f32], g: &[f32], b: &[f32], nr: &[f32], ngr: &[f32], nb: &[f32], ng: f32, out: &mut [u8]) {
        let n = r.len();
        let (g, b, out) = (&g[..n], &b[..n], &mut out[..3 * n]);
        let (nr, ngr, nb) = (&nr[..n], &ngr[..n], &nb[..n]);
        for (x, px) in out.chunks_exact_mut(3).enumerate() {
            px[0] = ((r[x] + ng * nr[x]).clamp(0.0, 255.0) + MAGIC).to_bits() as u8;
            px[1] = ((g[x] + ng * ngr[x]).clamp(0.0, 255.0) + MAGIC).to_bits() as u8;
            px[2] = ((b[x] + ng * nb[x]).clamp(0.0, 255.0) + MAGIC).to_bits() as u8;
        }
    }
}

impl PostScratch {
    /// Makes room for `n` rows of `w` pixels in the blur ring.
    pub(crate) fn ring_resize(&mut self, n: usize, w: usize) {
        self.ring.resize_with(n, Default::default);
        for r in &mut self.ring {
            for c in r.iter_mut() {
                c.resize(w, 0.0);
            }
        }
    }

    /// Stores rendered row `y`.
    pub(crate) fn ring_push(&mut self, y: usize, rgb: &[Vec<f32>; 3]) {
        let n = self.ring.len();
        for (dst, src) in self.ring[y % n].iter_mut().zip(rgb) {
            let n = dst.len();
            dst.copy_from_slice(&src[..n]);
        }
    }

    /// The mean of rows `yo - a ..= yo + b` within `first..last` (all in the ring), into `out`.
    pub(crate) fn ring_average(
        &self,
        yo: usize,
        a: usize,
        b: usize,
        first: usize,
        last: usize,
        out: &mut [Vec<f32>; 3],
    ) {
        let n = self.ring.len();
        let lo = yo.saturating_sub(a).max(first);
        let hi = (yo + b).min(last - 1);
        let k = 1.0 / (hi + 1 - lo) as f32;
        for (c, o) in out.iter_mut().enumerate() {
            o.iter_mut().for_each(|v| *v = 0.0);
            for r in lo..=hi {
                for (o, v) in o.iter_mut().zip(&self.ring[r % n][c]) {
                    *o += v;
                }
            }
            o.iter_mut().for_each(|v| *v *= k);
        }
    }
}

/// A centred box blur of `n` pixels along one channel of a row (edges average what exists).
fn box_blur_row(ch: &mut [f32], n: usize, sums: &mut Vec<f64>) {
    let w = ch.len();
    let a = (n - 1) / 2;
    let b = n - 1 - a;
    // Prefix sums (f64: a row of bright sky would drown the dark pixels in f32).
    sums.clear();
    let mut prefix = 0.0f64;
    sums.push(prefix);
    for &v in ch.iter() {
        prefix += v as f64;
        sums.push(prefix);
    }
    let inv = 1.0 / n as f64;
    for (x, v) in ch.iter_mut().enumerate() {
        let lo = x.saturating_sub(a);
        let hi = (x + b + 1).min(w);
        // Interior pixels average all n; the edges what exists.
        let k = if hi - lo == n { inv } else { 1.0 / (hi - lo) as f64 };
        *v = ((sums[hi] - sums[lo]) * k) as f32;
    }
}

/// Blur box lengths `[horizontal, vertical]`, px, of a body turning at its rates over
/// `exposure_s`.
pub(crate) fn blur_lengths(calib: &CameraCalib, body: &BodyState, exposure_s: f64) -> [usize; 2] {
    // Body angular velocity (small attitude: the Euler rates), into the optical frame.
    let w_body = [body.attitude_rate[0], body.attitude_rate[1], body.yaw_rate];
    let w = calib.body_from_optical().rotation.apply_inverse(w_body);
    let len = |f: f64, rate: f64| ((f * rate.abs() * exposure_s).round() as usize).clamp(1, MAX_BLUR);
    [len(calib.fx, w[1]), len(calib.fy, w[0])]
}

/// Sum of the luminance of every fourth pixel of a planar row (clipped at 2, as the meter sees
/// saturated pixels), and the count.
pub(crate) fn meter_row(rgb: &[Vec<f32>; 3], w: usize) -> (f64, u64) {
    let mut s = 0.0f64;
    let mut n = 0;
    for x in (0..w).step_by(4) {
        s += (0.2126 * rgb[0][x] + 0.7152 * rgb[1][x] + 0.0722 * rgb[2][x]).min(2.0) as f64;
        n += 1;
    }
    (s, n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_srgb_polynomial_matches_the_standard_within_a_tenth_of_a_count() {
        let worst =
            (0..=20_000).map(|i| i as f32 / 20_000.0).map(|x| (srgb255(x) - 255.0 * srgb(x)).abs()).fold(0.0, f32::max);
        assert!(worst < 0.1, "worst {worst}");
        assert_eq!(srgb255(0.0), 0.0);
        assert!((srgb255(1.0) - 255.0).abs() < 0.1);
    }
}
