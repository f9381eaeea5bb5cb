//! The textures the background samples, built once per camera from its seed: two scrolling,
//! tileable wave-slope maps with their mip chains (ripples and chop), and a cloud tile. Kept
//! apart from the shading so the per-frame passes only read them.

use super::index::{LIMIT, POSITIVE, floor_u22};
use crate::sensors::camera::CameraParams;
use crate::sensors::camera::light::extinction;
use crate::sensors::noise::FastRng;

/// Texels per side of the wave and cloud tiles (a power of two).
pub(super) const TILE: usize = 256;
/// Mip levels of a wave tile (256 down to 1).
pub(super) const LEVELS: usize = 9;
/// Room for a tile's mip chain (`4/3 TILE^2` texels), rounded up to a power of two.
pub(super) const TEXELS: usize = 1 << 17;

/// One tileable slope map with its mip chain.
pub(super) struct WaveTile {
    /// Metres per texel at level 0.
    texel_m: f32,
    /// Slopes of every level, level `l` (`(TILE >> l)^2` texels) from [`level_offset`],
    /// quantised by `scale`. A power-of-two array, so a masked index needs no bounds check.
    pub(super) texels: Box<[[i8; 2]; TEXELS]>,
    scale: f32,
    /// Slope variance the average of each level lost against level 0.
    pub(super) lost_var: [f32; LEVELS],
    /// Rotation of the tile against the world (cos, sin).
    rot: [f32; 2],
    /// Drift of the pattern, m/s.
    drift: [f32; 2],
}

impl WaveTile {
    /// A tile `size_m` across of waves between wavelengths `lambda` (m), travelling mostly along
    /// `heading` (rad, tile frame), with RMS slope `rms`.
    fn new(size_m: f32, lambda: [f32; 2], rms: f32, turn: f32, drift: [f32; 2], rng: &mut FastRng) -> Self {
        let n = TILE;
        let tau = std::f32::consts::TAU;
        // Integer wave numbers keep the tile seamless: k = 2 pi (m, q) / size. 64 of them, |k|
        // log-uniform between the wavelengths (equal slope per octave: a k^-1 slope spectrum),
        // mostly along the tile's +x (the wind), some across.
        let mut comps: Vec<([f32; 2], f32, f32)> = Vec::new();
        let (kmin, kmax) = ((size_m / lambda[1]).max(1.0), size_m / lambda[0]);
        while comps.len() < 64 {
            let kk = kmin * (kmax / kmin).powf(rng.uniform() as f32);
            let spread = if rng.chance(0.7) { 0.5 } else { 1.6 };
            let dir = spread * rng.range(-1.0, 1.0) as f32;
            let (m, q) = ((kk * dir.cos()).round() as i32, (kk * dir.sin()).round() as i32);
            if (m == 0 && q == 0) || comps.iter().any(|c| c.0 == [tau * m as f32 / size_m, tau * q as f32 / size_m]) {
                continue;
            }
            let k = ((m * m + q * q) as f32).sqrt();
            let amp = rng.range(0.5, 1.5) as f32 / k;
            comps.push((
                [tau * m as f32 / size_m, tau * q as f32 / size_m],
                amp,
                rng.range(0.0, std::f64::consts::TAU) as f32,
            ));
        }
        let texel = size_m / n as f32;
        let mut base = vec![[0.0f32; 2]; n * n];
        let mut sin_row = vec![0.0f32; n];
        let mut cos_row = vec![0.0f32; n];
        for &(k, a, phi) in &comps {
            // sin(kx x + ky y + phi) = sin(kx x) cos(ky y + phi) + cos(kx x) sin(ky y + phi).
            for (i, (s, c)) in sin_row.iter_mut().zip(cos_row.iter_mut()).enumerate() {
                (*s, *c) = (k[0] * i as f32 * texel).sin_cos();
            }
            for j in 0..n {
                let (sy, cy) = (k[1] * j as f32 * texel + phi).sin_cos();
                let row = &mut base[j * n..(j + 1) * n];
                for (i, v) in row.iter_mut().enumerate() {
                    let s = sin_row[i] * cy + cos_row[i] * sy;
                    // h = a cos(k.x + phi): grad h = -a k sin(k.x + phi).
                    v[0] -= a * k[0] * s;
                    v[1] -= a * k[1] * s;
                }
            }
        }
        let var = |v: &[[f32; 2]]| v.iter().map(|s| s[0] * s[0] + s[1] * s[1]).sum::<f32>() / v.len() as f32;
        let v0 = var(&base).max(1e-12);
        let norm = rms / v0.sqrt();
        base.iter_mut().for_each(|s| *s = [s[0] * norm, s[1] * norm]);
        let max = base.iter().fold(1e-6f32, |m, s| m.max(s[0].abs()).max(s[1].abs()));
        let scale = max / 127.0;
        let mut texels: Vec<[i8; 2]> = Vec::with_capacity(TEXELS);
        let mut lost_var = [0.0; LEVELS];
        let mut cur = base;
        let v0 = var(&cur);
        for (l, lost) in lost_var.iter_mut().enumerate() {
            let side = n >> l;
            *lost = (v0 - var(&cur)).max(0.0);
            debug_assert_eq!(texels.len() as u32, level_offset(side as u32));
            texels.extend(cur.iter().map(|s| [(s[0] / scale).round() as i8, (s[1] / scale).round() as i8]));
            if side > 1 {
                let half = side / 2;
                let mut next = vec![[0.0f32; 2]; half * half];
                for j in 0..half {
                    for i in 0..half {
                        let mut acc = [0.0; 2];
                        for (di, dj) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                            let s = cur[(2 * j + dj) * side + 2 * i + di];
                            acc = [acc[0] + 0.25 * s[0], acc[1] + 0.25 * s[1]];
                        }
                        next[j * half + i] = acc;
                    }
                }
                cur = next;
            }
        }
        texels.resize(TEXELS, [0; 2]);
        let texels = texels.into_boxed_slice().try_into().unwrap_or_else(|_| unreachable!("sized to TEXELS above"));
        WaveTile { texel_m: texel, texels, scale, lost_var, rot: [turn.cos(), turn.sin()], drift }
    }

    /// The tile's lookup parameters. A ground point `g` at time `t` reads texel
    /// `(u, v) = R(-turn) (g - drift t) / texel` at mip level `floor(log2(footprint / texel))`
    /// (clamped), and the slope is the texel's turned back: `R(turn) q scale` ([`texel_index`],
    /// [`slopes`]). The level's lost variance (`lost_var`) widens the glint lobe.
    pub(super) fn xf(&self) -> TileXf {
        TileXf { inv_texel: 1.0 / self.texel_m, drift: self.drift, rot: self.rot, scale: self.scale }
    }
}

/// The textures the background samples: waves and clouds. Built once per camera.
pub(crate) struct Background {
    pub(super) tiles: [WaveTile; 2],
    /// Cloud density 0..1.
    pub(super) clouds: Box<[f32; TILE * TILE]>,
    pub(super) cover: f32,
    pub(super) ripple_var: f32,
    pub(super) glint: f32,
    /// Extinction of the haze per metre: `T = exp(-k d)`.
    pub(super) haze_k: f32,
}

impl Background {
    pub(crate) fn new(p: &CameraParams, seed: u64) -> Self {
        let mut rng = FastRng::stream(seed, 0xBAC6);
        // Resolved slope variance: 60 % in the ripples, 40 % in the chop.
        let ripples = WaveTile::new(6.0, [0.06, 1.5], p.wave_slope * 0.6f32.sqrt(), 0.35, [0.25, 0.12], &mut rng);
        let chop = WaveTile::new(40.0, [0.6, 10.0], p.wave_slope * 0.4f32.sqrt(), 0.995, [0.7, 0.45], &mut rng);
        Self {
            tiles: [ripples, chop],
            clouds: cloud_tile(&mut rng).into_boxed_slice().try_into().unwrap_or_else(|_| unreachable!("TILE^2")),
            cover: p.clouds,
            ripple_var: p.ripple_slope * p.ripple_slope,
            glint: p.glint,
            haze_k: extinction(p.haze),
        }
    }

    /// Extinction of the haze per metre ([`extinction`]).
    pub(crate) fn haze_k(&self) -> f32 {
        self.haze_k
    }
}

/// A tileable fBm of value noise (four octaves), stretched so clouds come in patches.
fn cloud_tile(rng: &mut FastRng) -> Vec<f32> {
    let n = TILE;
    let mut out = vec![0.0f32; n * n];
    let mut amp = 0.5;
    let mut total = 0.0;
    for octave in 0..4 {
        let cells = 4usize << octave;
        let lattice: Vec<f32> = (0..cells * cells).map(|_| rng.uniform() as f32).collect();
        let step = n / cells;
        for j in 0..n {
            for i in 0..n {
                let (ci, cj) = (i / step, j / step);
                let (fx, fy) = ((i % step) as f32 / step as f32, (j % step) as f32 / step as f32);
                let (sx, sy) = (fx * fx * (3.0 - 2.0 * fx), fy * fy * (3.0 - 2.0 * fy));
                let at = |a: usize, b: usize| lattice[(b % cells) * cells + a % cells];
                let top = at(ci, cj) + (at(ci + 1, cj) - at(ci, cj)) * sx;
                let bottom = at(ci, cj + 1) + (at(ci + 1, cj + 1) - at(ci, cj + 1)) * sx;
                out[j * n + i] += amp * (top + (bottom - top) * sy);
            }
        }
        total += amp;
        amp *= 0.5;
    }
    out.iter_mut().for_each(|v| *v /= total);
    out
}

/// Where the level of `side` texels a side starts in [`WaveTile::texels`]: after the levels
/// above it, `TILE^2 + (TILE/2)^2 + .. = (4/3) (TILE^2 - side^2)` texels.
#[inline(always)]
fn level_offset(side: u32) -> u32 {
    // In floats (exact to far below 1/2 here), as vectors have no integer divide.
    let s = side as i32 as f32;
    floor_u22(((TILE * TILE) as f32 - s * s) * (4.0 / 3.0) + 0.25)
}

/// What a wave tile's texel lookup needs, by value (so kernels take it as plain numbers).
#[derive(Clone, Copy)]
pub(super) struct TileXf {
    inv_texel: f32,
    drift: [f32; 2],
    rot: [f32; 2],
    scale: f32,
}

crate::sensors::camera::simd_kernel! {
    /// Texel index (into [`WaveTile::texels`]) and mip level of each ground point `(gx, gy)` at
    /// time `t`, for footprints `fp2` (see [`WaveTile::sample`], whose arithmetic this is).
    pub(super) fn texel_index(xf: TileXf, t: f32, gx: &[f32], gy: &[f32], fp2: &[f32], idx: &mut [u32], lvl: &mut [u32]) {
        let n = gx.len();
        let (gy, fp2, idx, lvl) = (&gy[..n], &fp2[..n], &mut idx[..n], &mut lvl[..n]);
        let inv = xf.inv_texel;
        let [c, s] = xf.rot;
        for k in 0..n {
            let x = gx[k] - xf.drift[0] * t;
            let y = gy[k] - xf.drift[1] * t;
            let u = ((c * x + s * y) * inv).clamp(-LIMIT, LIMIT);
            let v = ((-s * x + c * y) * inv).clamp(-LIMIT, LIMIT);
            let e = ((fp2[k] * inv * inv).to_bits() >> 23) as i32 - 127;
            let l = (e >> 1).clamp(0, LEVELS as i32 - 1) as u32;
            let side = TILE as u32 >> l;
            let mask = side - 1;
            let i = (floor_u22(u + POSITIVE) >> l) & mask;
            let j = (floor_u22(v + POSITIVE) >> l) & mask;
            idx[k] = level_offset(side) + j * side + i;
            lvl[k] = l;
        }
    }
}

crate::sensors::camera::simd_kernel! {
    /// World slopes, summed over both tiles, from their quantised texels.
    pub(super) fn slopes(a: TileXf, b: TileXf, qa: &[[i8; 2]], qb: &[[i8; 2]], sx: &mut [f32], sy: &mut [f32]) {
        let n = qa.len();
        let (qb, sx, sy) = (&qb[..n], &mut sx[..n], &mut sy[..n]);
        for k in 0..n {
            let (a0, a1) = (qa[k][0] as f32 * a.scale, qa[k][1] as f32 * a.scale);
            let (b0, b1) = (qb[k][0] as f32 * b.scale, qb[k][1] as f32 * b.scale);
            let ([ca, sa], [cb, sb]) = (a.rot, b.rot);
            sx[k] = (ca * a0 - sa * a1) + (cb * b0 - sb * b1);
            sy[k] = (sa * a0 + ca * a1) + (sb * b0 + cb * b1);
        }
    }
}
