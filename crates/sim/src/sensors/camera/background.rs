//! Sky, water and shoreline: everything a ray meets when it misses the course objects.
//!
//! Per pixel, with `d` the unit world ray and `tan_el = d_z / |d_xy|` its elevation:
//! - Shore first: the wall in the ray's azimuth bin (range `R`, top `H`, camera height `h`) covers
//!   `-h/R <= tan_el <= (H - h)/R`.
//! - Above it, sky: `L = horizon + (zenith - horizon) w`, `w = tan_el / (tan_el + 0.3)`, plus the
//!   sun's halo `sun (0.9 / (1 + 800 (1 - c)) + 0.12 / (1 + 25 (1 - c)))` with `c = d . s`, the
//!   disk (`c > cos 0.27 deg`, far above full scale) and clouds on a plane 800 m up.
//! - Below, water at range `t = h / -d_z`: the wave normal `n` from two scrolling tileable slope
//!   maps (a 6 m tile of ripples and a 40 m tile of chop, turned 37 degrees so their repeats do
//!   not line up), at the mip level of the pixel's footprint `t / (f sqrt(sin dep))`. The colour is
//!   `F L_sky(r) + (1 - F) L_body`, `r` the reflected ray, `F = 0.02 + 0.98 (1 - cos i)^5`
//!   (Schlick, water n = 1.33); `L_sky(r)` is the shore's colour where `r` meets the wall.
//!   Glint is the sun in a Beckmann microfacet lobe about `n`:
//!   `L = pi E F(h) D(h) / (4 n.v)`, `D = exp(-tan^2 th / s^2) / (pi s^2 cos^4 th)`, with
//!   `s^2` the ripples' slope variance plus the variance the mip level averaged away, so distant
//!   water keeps its glitter path instead of aliasing.
//! - Haze: `L = L T + L_haze (1 - T)`, `T = (1 - haze)^(range / 1 km)`.
//!
//! Water is shaded at every other pixel of every other row and interpolated ([`WaterRow`]); the
//! row passes are written as structure-of-arrays loops without calls so they vectorise, and the
//! gathers (shore bins, texels) sit in their own loops.

use super::objects::RowBuffers;
use super::{CameraParams, FrameCtx, GRID};
use crate::sensors::geometry::ray_segment_2d;
use crate::sensors::noise::FastRng;
use crate::sensors::scene::{Scene, Shore};

/// Texels per side of the wave and cloud tiles (a power of two).
const TILE: usize = 256;
/// Mip levels of a wave tile (256 down to 1).
const LEVELS: usize = 9;
/// Pseudo-angle bins of the shore over a full turn.
pub(crate) const SHORE_BINS: usize = 16384;

/// Sky colours at the reference exposure (linear): a clear, slightly hazy day.
const ZENITH: [f32; 3] = [0.10, 0.21, 0.45];
const HORIZON: [f32; 3] = [0.56, 0.63, 0.72];
/// The colour haze fades distant things to.
const HAZE: [f32; 3] = [0.58, 0.64, 0.72];
/// Light scattered up out of harbour water (greenish, dark).
const WATER_BODY: [f32; 3] = [0.010, 0.026, 0.030];
/// Cosine of the sun's angular radius (0.27 degrees).
const SUN_DISK_COS: f32 = 0.999_989;
/// Radiance of the sun's disk: far above full scale, so it saturates like the real one.
const SUN_DISK: f32 = 60.0;
/// Height of the cloud layer, m.
const CLOUD_Z_M: f32 = 800.0;
/// Cloud texel, m (a 256-texel tile is 10 km).
const CLOUD_TEXEL_M: f32 = 40.0;

/// The colour haze fades distant things to.
pub(crate) fn haze_rgb() -> [f32; 3] {
    HAZE
}

/// One tileable slope map with its mip chain.
struct WaveTile {
    /// Metres per texel at level 0.
    texel_m: f32,
    /// Slopes per level, `(TILE >> l)^2` texels, quantised by `scale`.
    levels: Vec<Vec<[i8; 2]>>,
    scale: f32,
    /// Slope variance the average of each level lost against level 0.
    lost_var: [f32; LEVELS],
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
        let mut levels = Vec::with_capacity(LEVELS);
        let mut lost_var = [0.0; LEVELS];
        let mut cur = base;
        let v0 = var(&cur);
        for (l, lost) in lost_var.iter_mut().enumerate() {
            let side = n >> l;
            *lost = (v0 - var(&cur)).max(0.0);
            levels.push(cur.iter().map(|s| [(s[0] / scale).round() as i8, (s[1] / scale).round() as i8]).collect());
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
        WaveTile { texel_m: texel, levels, scale, lost_var, rot: [turn.cos(), turn.sin()], drift }
    }

    /// World slope `(dh/dx, dh/dy)` at ground point `g` (m) at time `t`, and the slope variance
    /// lost to averaging, for a footprint whose square over the texel's square is `fp2`.
    #[inline(always)]
    fn sample(&self, g: [f32; 2], t: f32, fp2: f32) -> ([f32; 2], f32) {
        let inv = 1.0 / self.texel_m;
        let x = g[0] - self.drift[0] * t;
        let y = g[1] - self.drift[1] * t;
        let [c, s] = self.rot;
        let u = (c * x + s * y) * inv;
        let v = (-s * x + c * y) * inv;
        // floor(log2(fp)) = floor(log2(fp^2) / 2), from the float's exponent.
        let e = ((fp2 * inv * inv).to_bits() >> 23) as i32 - 127;
        let l = (e >> 1).clamp(0, LEVELS as i32 - 1) as usize;
        let side = TILE >> l;
        let mask = side as i32 - 1;
        let i = (((u + POSITIVE) as i32) >> l) & mask;
        let j = (((v + POSITIVE) as i32) >> l) & mask;
        let q = self.levels[l][j as usize * side + i as usize];
        let (a, b) = (q[0] as f32 * self.scale, q[1] as f32 * self.scale);
        ([c * a - s * b, s * a + c * b], self.lost_var[l])
    }
}

/// The textures the background samples: waves and clouds. Built once per camera.
pub(crate) struct Background {
    tiles: [WaveTile; 2],
    /// Cloud density 0..1, `TILE^2`.
    clouds: Vec<f32>,
    cover: f32,
    ripple_var: f32,
    glint: f32,
    /// Extinction per metre: `T = exp(-k d)`.
    haze_k: f32,
}

impl Background {
    pub(crate) fn new(p: &CameraParams, seed: u64) -> Self {
        let mut rng = FastRng::stream(seed, 0xBAC6);
        // Resolved slope variance: 60 % in the ripples, 40 % in the chop.
        let ripples = WaveTile::new(6.0, [0.06, 1.5], p.wave_slope * 0.6f32.sqrt(), 0.35, [0.25, 0.12], &mut rng);
        let chop = WaveTile::new(40.0, [0.6, 10.0], p.wave_slope * 0.4f32.sqrt(), 0.995, [0.7, 0.45], &mut rng);
        Self {
            tiles: [ripples, chop],
            clouds: cloud_tile(&mut rng),
            cover: p.clouds,
            ripple_var: p.ripple_slope * p.ripple_slope,
            glint: p.glint,
            haze_k: -(1.0 - p.haze).ln() / 1000.0,
        }
    }

    /// Transmittance of `d` metres of air.
    #[inline]
    pub(crate) fn haze_t(&self, d: f32) -> f32 {
        // 1 / (1 + x + x^2 / 2) is exp(-x) within 2 % for x < 0.5 (and still monotonic beyond).
        let x = self.haze_k * d;
        1.0 / (1.0 + x + 0.5 * x * x)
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

/// What kind of shoreline a column shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
enum ShoreKind {
    /// Tree line.
    #[default]
    Trees,
    /// A building with windows.
    Building,
    /// Sea wall, rocks and scrub.
    Low,
}

/// The shoreline seen from the camera, per pseudo-angle bin ([`pseudo_angle`]): recomputed when
/// the camera moves.
#[derive(Default)]
pub(crate) struct ShoreColumns {
    eye: Option<[f64; 3]>,
    key: (usize, [u64; 2]),
    /// `tan` elevation of the waterline and of the top; sky where there is no shore.
    pub tan_lo: Vec<f32>,
    pub tan_hi: Vec<f32>,
    /// Range to the wall, m (`INFINITY`: none).
    pub range: Vec<f32>,
    /// Position along the shoreline, m (world-anchored: the texture stays put as the boat moves).
    arc: Vec<f32>,
    /// Height of the top, m.
    top: Vec<f32>,
    kind: Vec<ShoreKind>,
    base: Vec<[f32; 3]>,
    /// Haze transmittance of the column.
    trans: Vec<f32>,
    /// The column's mean colour after haze (its reflection in the water).
    pub mean: Vec<[f32; 3]>,
    eye_z: f32,
}

/// A monotonic stand-in for `atan2(y, x)` on `[0, 4)` (0 east, 1 north, 2 west, 3 south): one
/// division instead of an arctangent.
#[inline]
pub(crate) fn pseudo_angle(x: f32, y: f32) -> f32 {
    let s = x.abs() + y.abs();
    if s <= 0.0 {
        return 0.0;
    }
    let p = y / s;
    if x >= 0.0 { if y >= 0.0 { p } else { 4.0 + p } } else { 2.0 - p }
}

/// The unit direction of pseudo-angle `p`.
fn pseudo_dir(p: f64) -> [f64; 2] {
    let (x, y) = match p {
        p if p < 1.0 => (1.0 - p, p),
        p if p < 2.0 => (1.0 - p, 2.0 - p),
        p if p < 3.0 => (p - 3.0, 2.0 - p),
        p => (p - 3.0, p - 4.0),
    };
    let n = x.hypot(y);
    [x / n, y / n]
}

/// An integer hash (lowbias32) of two coordinates.
#[inline]
pub(crate) fn hash2(a: i32, b: i32) -> u32 {
    let mut x = (a as u32).wrapping_mul(0x9E37_79B1) ^ (b as u32).wrapping_mul(0x85EB_CA77);
    x ^= x >> 16;
    x = x.wrapping_mul(0x7FEB_352D);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846C_A68B);
    x ^ (x >> 16)
}

/// Uniform in [0, 1) from a hash.
#[inline]
fn unit(h: u32) -> f32 {
    (h >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// Smooth 1D value noise in [0, 1) at `x` (lattice 1), seeded by `salt`.
fn smooth1(x: f32, salt: i32) -> f32 {
    let i = (x as i32) as f32; // x >= 0
    let f = x - i;
    let s = f * f * (3.0 - 2.0 * f);
    let a = unit(hash2(i as i32, salt));
    let b = unit(hash2(i as i32 + 1, salt));
    a + (b - a) * s
}

impl ShoreColumns {
    /// Recomputes the columns for a camera at `eye` (m) when it moved more than 2 cm or the
    /// shore changed.
    pub(crate) fn update(&mut self, shore: &Shore, eye: [f64; 2], eye_z: f64, bg: &Background) {
        let key = (shore.vertices.len(), shore.vertices.first().map_or([0; 2], |v| [v[0].to_bits(), v[1].to_bits()]));
        if let Some(e) = self.eye
            && key == self.key
            && (e[0] - eye[0]).hypot(e[1] - eye[1]) < 0.02
            && (e[2] - eye_z).abs() < 0.02
        {
            return;
        }
        self.eye = Some([eye[0], eye[1], eye_z]);
        self.key = key;
        self.eye_z = eye_z.max(0.05) as f32;
        let n = SHORE_BINS;
        for v in [&mut self.tan_lo, &mut self.tan_hi, &mut self.arc, &mut self.top, &mut self.trans] {
            v.clear();
            v.resize(n, 0.0);
        }
        self.range.clear();
        self.range.resize(n, f32::INFINITY);
        self.kind.clear();
        self.kind.resize(n, ShoreKind::Trees);
        self.base.clear();
        self.base.resize(n, [0.0; 3]);
        self.mean.clear();
        self.mean.resize(n, HAZE);
        let verts = &shore.vertices;
        let m = verts.len();
        if m >= 2 && shore.heights.len() == m {
            let mut cum = 0.0f64;
            let bins = n as f64 / 4.0;
            for i in 0..m {
                let (a, b) = (verts[i], verts[(i + 1) % m]);
                let (ha, hb) = (shore.heights[i], shore.heights[(i + 1) % m]);
                let e = [b[0] - a[0], b[1] - a[1]];
                let len = e[0].hypot(e[1]);
                let pa = pseudo_angle((a[0] - eye[0]) as f32, (a[1] - eye[1]) as f32) as f64;
                let pb = pseudo_angle((b[0] - eye[0]) as f32, (b[1] - eye[1]) as f32) as f64;
                let mut span = pb - pa;
                if span > 2.0 {
                    span -= 4.0;
                } else if span <= -2.0 {
                    span += 4.0;
                }
                let (start, end) = if span >= 0.0 { (pa, pa + span) } else { (pb, pb - span) };
                let first = (start * bins - 0.5).ceil() as i64;
                let last = (end * bins - 0.5).floor() as i64;
                for k in first..=last {
                    let bin = k.rem_euclid(n as i64) as usize;
                    let d = pseudo_dir((bin as f64 + 0.5) / bins);
                    let Some((t, s)) = ray_segment_2d(eye, d, a, b) else { continue };
                    let s = s.clamp(0.0, 1.0);
                    if t > 1.0 && (t as f32) < self.range[bin] {
                        self.range[bin] = t as f32;
                        self.top[bin] = (ha + s * (hb - ha)) as f32;
                        self.arc[bin] = (cum + s * len) as f32;
                    }
                }
                cum += len;
            }
        }
        let z = self.eye_z;
        for b in 0..n {
            let r = self.range[b];
            if !r.is_finite() {
                self.tan_lo[b] = 0.0;
                self.tan_hi[b] = 0.0;
                continue;
            }
            let arc = self.arc[b];
            // Segments of 18 m: 60 % trees, 25 % buildings, 15 % sea wall and scrub.
            let seg = (arc / 18.0) as i32;
            let pick = unit(hash2(seg, 17));
            let (kind, top, base) = if pick < 0.6 {
                // Crowns a few metres across, +-15 % of a 4-14 m tree line.
                let bump = 0.6 * smooth1(arc / 3.0, 3) + 0.4 * smooth1(arc / 1.1, 5);
                let tone = unit(hash2((arc / 7.0) as i32, 9));
                let green = [0.035 + 0.03 * tone, 0.065 + 0.035 * tone, 0.030 + 0.01 * tone];
                (ShoreKind::Trees, self.top[b].clamp(4.0, 14.0) * (0.85 + 0.3 * bump), green)
            } else if pick < 0.85 {
                let g = 0.25 + 0.3 * unit(hash2(seg, 23));
                let warm = 0.06 * unit(hash2(seg, 29));
                let h = 5.0 + 17.0 * unit(hash2(seg, 31));
                (ShoreKind::Building, h, [g + warm, g + 0.5 * warm, g - 0.02])
            } else {
                (ShoreKind::Low, 1.5 + 2.0 * smooth1(arc / 4.0, 7), [0.16, 0.15, 0.12])
            };
            self.kind[b] = kind;
            self.top[b] = top;
            self.base[b] = base;
            self.tan_lo[b] = -z / r;
            self.tan_hi[b] = (top - z) / r;
            let t = (-bg.haze_k * r).exp();
            self.trans[b] = t;
            let shade = 0.8;
            self.mean[b] = std::array::from_fn(|c| base[c] * shade * t + HAZE[c] * (1.0 - t));
        }
    }

    /// The wall's colour in bin `b` at height `z` (m) on it.
    #[inline]
    fn colour(&self, b: usize, z: f32) -> [f32; 3] {
        let arc = self.arc[b];
        let base = self.base[b];
        let top = self.top[b].max(0.1);
        let fine = unit(hash2((arc * 2.8) as i32, (z * 2.8) as i32));
        let mut k = match self.kind[b] {
            ShoreKind::Trees => (0.5 + 0.8 * fine) * (0.55 + 0.45 * (z / top).min(1.0)),
            ShoreKind::Building => {
                let (fx, fy) = (arc / 2.3, z / 3.1);
                let (wx, wy) = (fx - (fx as i32) as f32, fy - (fy as i32) as f32);
                if z > 1.2 && z < top - 0.8 && (0.3..0.72).contains(&wx) && (0.35..0.78).contains(&wy) {
                    0.25 + 0.2 * fine // dark glass
                } else {
                    0.85 + 0.3 * fine
                }
            }
            ShoreKind::Low => 0.6 + 0.8 * fine,
        };
        if z < 0.5 {
            k *= 0.45; // wet rocks, shadow at the waterline
        }
        let t = self.trans[b];
        let k = k * 0.8 * t;
        [base[0] * k + HAZE[0] * (1.0 - t), base[1] * k + HAZE[1] * (1.0 - t), base[2] * k + HAZE[2] * (1.0 - t)]
    }
}

/// The sky and light of one frame.
pub(crate) struct SkyFrame {
    /// Unit vector towards the sun.
    pub sun: [f32; 3],
    /// Sun irradiance colour (a white surface facing it reads this).
    pub sun_rgb: [f32; 3],
    /// Sky light on an upward surface.
    pub sky_ambient: [f32; 3],
    /// Light from the water on a downward surface.
    pub water_ambient: [f32; 3],
    time: f32,
    body: [f32; 3],
    /// Glint only with the sun above the horizon.
    sun_up: bool,
}

impl SkyFrame {
    pub(crate) fn new(scene: &Scene) -> Self {
        let s = scene.sun.direction;
        let n = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt().max(1e-9);
        let sun = [(s[0] / n) as f32, (s[1] / n) as f32, (s[2] / n) as f32];
        // Less direct light and a greyer sky with the sun low.
        let el = sun[2].max(0.0);
        let k = (el / 0.5).min(1.0);
        let sun_rgb = scene.sun.rgb.map(|c| c * (0.35 + 0.65 * k));
        Self {
            sun,
            sun_rgb,
            sky_ambient: [0.20, 0.235, 0.29],
            water_ambient: [0.03, 0.04, 0.045],
            time: scene.time_s as f32,
            body: WATER_BODY.map(|c| c * (0.5 + 0.5 * k)),
            sun_up: sun[2] > 0.0,
        }
    }

    /// Clouds over the sky colour `c` along unit `d`: a layer 800 m up drifting 5 m/s, thinned
    /// towards the horizon where it would alias.
    #[inline(always)]
    fn clouds(&self, c: &mut [f32; 3], d: [f32; 3], tan_el: f32, eye: [f32; 2], bg: &Background) {
        if bg.cover <= 0.0 || tan_el <= 0.01 {
            return;
        }
        let k = CLOUD_Z_M / d[2];
        let x = (eye[0] + d[0] * k + 5.0 * self.time) / CLOUD_TEXEL_M;
        let y = (eye[1] + d[1] * k) / CLOUD_TEXEL_M;
        let i = ((x + POSITIVE) as i32 & (TILE as i32 - 1)) as usize;
        let j = ((y + POSITIVE) as i32 & (TILE as i32 - 1)) as usize;
        let dens = bg.clouds[j * TILE + i];
        let a = ((dens - (1.0 - bg.cover)) * 5.0).clamp(0.0, 1.0) * (tan_el * 6.0).min(1.0);
        if a > 0.0 {
            let cs = d[0] * self.sun[0] + d[1] * self.sun[1] + d[2] * self.sun[2];
            let lit = 0.62 + 0.25 * dens + 0.5 * cs.max(0.0).powi(8);
            for (o, s) in c.iter_mut().zip(self.sun_rgb) {
                *o += (lit * s - *o) * a;
            }
        }
    }
}

/// Water shaded at every other pixel of every other row (a quarter of the pixels; the rest
/// interpolate): water is three quarters of a frame, and its colour varies smoothly between
/// samples except in the near field, where one texel of the ripple map spans several pixels
/// anyway. One sample row, `w / 2 + 1` samples at `x = 0, 2, .., w`.
#[derive(Default)]
pub(crate) struct WaterRow {
    /// Image row of the samples.
    pub y: usize,
    /// Linear colour after haze.
    pub rgb: [Vec<f32>; 3],
    /// Range to the ground point, m.
    pub t: Vec<f32>,
    /// Fresnel weight of the reflection after haze.
    pub fres: Vec<f32>,
    /// Ground point, m.
    pub g: [Vec<f32>; 2],
    /// Reflected ray.
    pub r: [Vec<f32>; 3],
    /// What the reflection shows.
    pub refl: [Vec<f32>; 3],
}

impl WaterRow {
    fn resize(&mut self, n: usize) {
        for v in self.rgb.iter_mut().chain(self.g.iter_mut()).chain(self.r.iter_mut()).chain(self.refl.iter_mut()) {
            v.resize(n, 0.0);
        }
        self.t.resize(n, 0.0);
        self.fres.resize(n, 0.0);
    }
}

/// Per-pixel working arrays of one row (structure of arrays, so the passes vectorise).
#[derive(Default)]
pub(crate) struct RowSoa {
    /// Unit world ray.
    pub d: [Vec<f32>; 3],
    tan_el: Vec<f32>,
    pa: Vec<f32>,
    sky: [Vec<f32>; 3],
    /// Sky, wall or water.
    pub class: Vec<u8>,
    bin: Vec<u32>,
    /// Water sample rows: the even rows at and around this one.
    pub water: [WaterRow; 2],
    /// Scratch of a water sample row.
    wd: [Vec<f32>; 3],
    wbin: Vec<u32>,
    slope: [Vec<f32>; 3],
    /// The shore in each water sample's azimuth: range, top, mean colour.
    wshore: [Vec<f32>; 5],
    /// This row's water colour at the sample columns.
    sky_or_water: [Vec<f32>; 3],
}

impl RowSoa {
    pub(crate) fn resize(&mut self, w: usize) {
        for v in self.d.iter_mut().chain(self.sky.iter_mut()) {
            v.resize(w, 0.0);
        }
        self.tan_el.resize(w, 0.0);
        self.pa.resize(w, 0.0);
        self.class.resize(w, 0);
        self.bin.resize(w, 0);
        let n = w / 2 + 1;
        for wr in &mut self.water {
            wr.resize(n);
        }
        for v in self
            .wd
            .iter_mut()
            .chain(self.slope.iter_mut())
            .chain(self.sky_or_water.iter_mut())
            .chain(self.wshore.iter_mut())
        {
            v.resize(n, 0.0);
        }
        self.wbin.resize(n, 0);
    }

    /// Sample index, first sample row, and weights for pixel `(x, y)`: an even row is a sample
    /// row, an odd one lies halfway between its neighbours.
    #[inline]
    fn water_at(&self, x: usize, y: usize) -> (usize, usize, f32, f32) {
        let (i0, fx) = (x / 2, if x % 2 == 1 { 0.5 } else { 0.0 });
        let base = y - y % 2;
        let a = if self.water[0].y == base { 0 } else { 1 };
        (i0, a, fx, if y % 2 == 1 { 0.5 } else { 0.0 })
    }

    /// Interpolates `pick(row)` at pixel `x` of image row `y`.
    #[inline]
    pub(crate) fn lerp(&self, x: usize, y: usize, pick: impl Fn(&WaterRow) -> &[f32]) -> f32 {
        let (i, a, fx, fy) = self.water_at(x, y);
        let r0 = pick(&self.water[a]);
        let v0 = r0[i] + (r0[(i + 1).min(r0.len() - 1)] - r0[i]) * fx;
        if fy == 0.0 {
            return v0;
        }
        let r1 = pick(&self.water[1 - a]);
        let v1 = r1[i] + (r1[(i + 1).min(r1.len() - 1)] - r1[i]) * fx;
        v0 + (v1 - v0) * fy
    }
}

const SKY: u8 = 0;
const WALL: u8 = 1;
/// A pixel showing a course object (set by the object pass).
pub(crate) const OBJECT: u8 = 3;
/// A pixel showing water.
pub(crate) const WATER: u8 = 2;

/// Offset that keeps texel coordinates positive so `as i32` floors (a multiple of every tile
/// side).
const POSITIVE: f32 = 4_194_304.0;

/// `exp(-e)` for `0 <= e < 14` as `(1 - e/256)^256` (within 1 % for `e < 3`, monotonic, free of
/// calls so it vectorises), 0 beyond: the glint lobe needs no more, and squaring on towards
/// denormals would cost a hundred cycles a multiply.
#[inline(always)]
fn exp_neg(e: f32) -> f32 {
    let mut x = if e < 14.0 { 1.0 - e * (1.0 / 256.0) } else { 0.0 };
    for _ in 0..8 {
        x *= x;
    }
    x
}

/// Unit world rays of image row `y` (any `y` up to the height) at pixels `x = k step`,
/// `k < n`, bilinear in the grid (`step` divides [`GRID`]).
#[inline(always)]
fn rays(ctx: &FrameCtx, y: usize, step: usize, out: &mut [Vec<f32>; 3], n: usize) {
    let gw = ctx.gw;
    let gh = ctx.grid_world.len() / gw;
    let j = (y / GRID).min(gh - 2);
    let fy = (y - j * GRID) as f32 / GRID as f32;
    let g0 = &ctx.grid_world[j * gw..(j + 1) * gw];
    let g1 = &ctx.grid_world[(j + 1) * gw..(j + 2) * gw];
    let per_cell = GRID / step;
    let [ox, oy, oz] = out;
    let (ox, oy, oz) = (&mut ox[..n], &mut oy[..n], &mut oz[..n]);
    // Along each cell the ray is affine in x: a progression the loop vectorises.
    for (cell, start) in (0..n).step_by(per_cell).enumerate() {
        let c = cell.min(gw - 2);
        let fx0 = (start * step - c * GRID) as f32 / GRID as f32;
        let end = (start + per_cell).min(n);
        let mut p = [0.0f32; 3];
        let mut dq = [0.0f32; 3];
        for k in 0..3 {
            let a = g0[c][k] + (g1[c][k] - g0[c][k]) * fy;
            let b = g0[c + 1][k] + (g1[c + 1][k] - g0[c + 1][k]) * fy;
            p[k] = a + (b - a) * fx0;
            dq[k] = (b - a) * step as f32 / GRID as f32;
        }
        for i in 0..end - start {
            let f = i as f32;
            ox[start + i] = p[0] + dq[0] * f;
            oy[start + i] = p[1] + dq[1] * f;
            oz[start + i] = p[2] + dq[2] * f;
        }
    }
    for x in 0..n {
        let inv = 1.0 / (ox[x] * ox[x] + oy[x] * oy[x] + oz[x] * oz[x]).sqrt();
        ox[x] *= inv;
        oy[x] *= inv;
        oz[x] *= inv;
    }
}

/// Pseudo-angle (see [`pseudo_angle`]) as selects, so it vectorises.
#[inline(always)]
fn pseudo_sel(dx: f32, dy: f32) -> f32 {
    let s = dx.abs() + dy.abs() + 1e-20;
    let q = dy / s;
    let right = if dy >= 0.0 { q } else { 4.0 + q };
    if dx >= 0.0 { right } else { 2.0 - q }
}

/// Shades the water samples of image row `y` into `out` (see [`WaterRow`] and the module doc).
#[inline(always)]
pub(crate) fn water_row(ctx: &FrameCtx, y: usize, a: &mut RowSoa, which: usize) {
    let n = ctx.width / 2 + 1;
    let bg = ctx.background;
    let sky = &ctx.sky;
    let shore = ctx.shore;
    let eye = [ctx.eye[0] as f32, ctx.eye[1] as f32];
    let ez = shore.eye_z;
    let inv_f = 1.0 / ctx.calib.fx as f32;
    // A sample stands for 2 x 2 pixels: footprint^2 = 4 t^2 / (f^2 sin dep) = 4 t^3 / (f^2 h).
    let fp_k = 4.0 * inv_f * inv_f / ez;
    let bins_per_unit = SHORE_BINS as f32 / 4.0;
    let sun = sky.sun;
    rays(ctx, y, 2, &mut a.wd, n);
    let out = &mut a.water[which];
    out.y = y;
    let [dxs, dys, dzs] = &a.wd;
    let (dxs, dys, dzs) = (&dxs[..n], &dys[..n], &dzs[..n]);
    // Geometry: range, ground point, footprint^2 = t^2 / (f^2 sin dep); the shore bin.
    {
        let (ts, wbin) = (&mut out.t[..n], &mut a.wbin[..n]);
        let [gx, gy] = &mut out.g;
        let (gx, gy) = (&mut gx[..n], &mut gy[..n]);
        for k in 0..n {
            let t = ez / (-dzs[k]).max(1e-4);
            ts[k] = t;
            gx[k] = eye[0] + t * dxs[k];
            gy[k] = eye[1] + t * dys[k];
            wbin[k] = ((pseudo_sel(dxs[k], dys[k]) * bins_per_unit) as u32).min(SHORE_BINS as u32 - 1);
        }
    }
    // Gathers: wave slopes.
    let t_now = sky.time;
    {
        let [sxs, sys, s2s] = &mut a.slope;
        let [wr, wt, wm0, wm1, wm2] = &mut a.wshore;
        for k in 0..n {
            let b = a.wbin[k] as usize;
            wr[k] = shore.range[b];
            wt[k] = shore.top[b];
            let m = shore.mean[b];
            (wm0[k], wm1[k], wm2[k]) = (m[0], m[1], m[2]);
            let t = out.t[k];
            let g = [out.g[0][k], out.g[1][k]];
            // Biased towards the footprint along the view (t / (f sin dep)), which is what aliases
            // at grazing angles: t^2 / (f^2 sin^1.5 dep), sin dep = h / t.
            let fp2 = t * t * t * fp_k * (t / ez).sqrt();
            let (s1, l1) = bg.tiles[0].sample(g, t_now, fp2);
            let (s2, l2) = bg.tiles[1].sample(g, t_now, fp2);
            sxs[k] = s1[0] + s2[0];
            sys[k] = s1[1] + s2[1];
            s2s[k] = bg.ripple_var + l1 + l2;
        }
    }
    // Shading: Fresnel mix of the reflected sky or shore and the body colour, glint, haze.
    let light = WaterLight {
        sun,
        sun_rgb: sky.sun_rgb,
        body: sky.body,
        glint: if sky.sun_up { bg.glint } else { 0.0 },
        haze_k: bg.haze_k,
    };
    let [sxs, sys, s2s] = &a.slope;
    let [wr, wt, wm0, wm1, wm2] = &a.wshore;
    let [w0, w1, w2] = &mut out.rgb;
    let [r0, r1, r2] = &mut out.r;
    let [f0, f1, f2] = &mut out.refl;
    shade_water(
        ctx.avx2,
        &light,
        dxs,
        dys,
        dzs,
        &sxs[..n],
        &sys[..n],
        &s2s[..n],
        &out.t[..n],
        &wr[..n],
        &wt[..n],
        &wm0[..n],
        &wm1[..n],
        &wm2[..n],
        &mut w0[..n],
        &mut w1[..n],
        &mut w2[..n],
        &mut f0[..n],
        &mut f1[..n],
        &mut f2[..n],
        &mut out.fres[..n],
        &mut r0[..n],
        &mut r1[..n],
        &mut r2[..n],
    );
}

super::simd_kernel! {
    /// Per pixel of a row of unit rays: elevation tangent, pseudo-angle, and the sky's gradient
    /// and halo (see the module doc).
    fn sky_row(
        sun: [f32; 3],
        sun_rgb: [f32; 3],
        dxs: &[f32],
        dys: &[f32],
        dzs: &[f32],
        tan_el: &mut [f32],
        pa: &mut [f32],
        s0: &mut [f32],
        s1: &mut [f32],
        s2: &mut [f32],
    ) {
        let w = dxs.len();
        let (dys, dzs, tan_el, pa) = (&dys[..w], &dzs[..w], &mut tan_el[..w], &mut pa[..w]);
        let (s0, s1, s2) = (&mut s0[..w], &mut s1[..w], &mut s2[..w]);
        for x in 0..w {
            let (dx, dy, dz) = (dxs[x], dys[x], dzs[x]);
            let hl = (dx * dx + dy * dy).max(1e-20).sqrt();
            let te = dz / hl;
            tan_el[x] = te;
            pa[x] = pseudo_sel(dx, dy);
            let te = te.max(0.0);
            let wgt = te / (te + 0.3);
            let c = dx * sun[0] + dy * sun[1] + dz * sun[2];
            let u = (1.0 - c).max(0.0);
            let (p1, p2) = (1.0 + 800.0 * u, 1.0 + 25.0 * u);
            let halo = (0.9 * p2 + 0.12 * p1) / (p1 * p2);
            s0[x] = HORIZON[0] + (ZENITH[0] - HORIZON[0]) * wgt + sun_rgb[0] * halo;
            s1[x] = HORIZON[1] + (ZENITH[1] - HORIZON[1]) * wgt + sun_rgb[1] * halo;
            s2[x] = HORIZON[2] + (ZENITH[2] - HORIZON[2]) * wgt + sun_rgb[2] * halo;
        }
    }
}

/// The light the water shading needs.
pub(crate) struct WaterLight {
    sun: [f32; 3],
    sun_rgb: [f32; 3],
    body: [f32; 3],
    glint: f32,
    haze_k: f32,
}

super::simd_kernel! {
    /// Shades water samples: rays, slopes, slope variance, range; the shore in their azimuth
    /// (range, top, mean colour). Out: colour, reflection, Fresnel weight after haze, reflected
    /// ray. (Every slice its own argument: the compiler then knows the outputs alias nothing.)
    fn shade_water(
        light: &WaterLight,
        dxs: &[f32],
        dys: &[f32],
        dzs: &[f32],
        sxs: &[f32],
        sys: &[f32],
        s2s: &[f32],
        ts: &[f32],
        wr: &[f32],
        wt: &[f32],
        wm0: &[f32],
        wm1: &[f32],
        wm2: &[f32],
        w0: &mut [f32],
        w1: &mut [f32],
        w2: &mut [f32],
        f0: &mut [f32],
        f1: &mut [f32],
        f2: &mut [f32],
        fress: &mut [f32],
        r0: &mut [f32],
        r1: &mut [f32],
        r2: &mut [f32],
    ) {
        let n = w0.len();
        let (dxs, dys, dzs, sxs, sys, s2s, ts) = (&dxs[..n], &dys[..n], &dzs[..n], &sxs[..n], &sys[..n], &s2s[..n], &ts[..n]);
        let (wr, wt, wm0, wm1, wm2) = (&wr[..n], &wt[..n], &wm0[..n], &wm1[..n], &wm2[..n]);
        let (w1, w2, f0, f1, f2) = (&mut w1[..n], &mut w2[..n], &mut f0[..n], &mut f1[..n], &mut f2[..n]);
        let (fress, r0, r1, r2) = (&mut fress[..n], &mut r0[..n], &mut r1[..n], &mut r2[..n]);
        let WaterLight { sun, sun_rgb, body, glint, haze_k } = *light;
        for k in 0..n {
            let (dx, dy, dz) = (dxs[k], dys[k], dzs[k]);
            let (sx, sy) = (sxs[k], sys[k]);
            let ss = sx * sx + sy * sy;
            let ninv = 1.0 - 0.5 * ss + 0.375 * ss * ss;
            let nv = [-sx * ninv, -sy * ninv, ninv];
            let dn = dx * nv[0] + dy * nv[1] + dz * nv[2];
            let cos_i = (-dn).clamp(0.0, 1.0);
            let r = [dx - 2.0 * dn * nv[0], dy - 2.0 * dn * nv[1], (dz - 2.0 * dn * nv[2]).max(0.002)];
            let m = 1.0 - cos_i;
            let mm = m * m;
            let fres = 0.02 + 0.98 * mm * mm * m;
            // The wall in the reflection: r_z (R - t_xy) < top |r_xy|, squared (both sides >= 0).
            let t = ts[k];
            let txy = t * (dx * dx + dy * dy).sqrt();
            let reach = (wr[k] - txy).max(0.0);
            let lhs = r[2] * reach;
            let top = wt[k];
            let wall = (lhs * lhs < top * top * (r[0] * r[0] + r[1] * r[1])) & (reach > 0.0);
            let wgt = r[2] / (r[2] + 0.29);
            let sky = |c: usize| HORIZON[c] + (ZENITH[c] - HORIZON[c]) * wgt;
            let refl = if wall { [wm0[k], wm1[k], wm2[k]] } else { [sky(0), sky(1), sky(2)] };
            // Glint (Beckmann lobe, see the module doc), with q = |h|^2 / (h.n)^2 = 1 / cos^2.
            let h = [sun[0] - dx, sun[1] - dy, sun[2] - dz];
            let hh = h[0] * h[0] + h[1] * h[1] + h[2] * h[2];
            let hn = (h[0] * nv[0] + h[1] * nv[1] + h[2] * nv[2]).max(1e-6);
            let q = hh / (hn * hn);
            let sv = s2s[k];
            let e = (q - 1.0) / sv;
            let lobe = glint * fres * exp_neg(e) * q * q / (4.0 * sv * cos_i.max(0.05));
            let hx = haze_k * t;
            let tr = 1.0 / (1.0 + hx + 0.5 * hx * hx);
            let haze = 1.0 - tr;
            w0[k] = (fres * refl[0] + (1.0 - fres) * body[0] + lobe * sun_rgb[0]) * tr + HAZE[0] * haze;
            w1[k] = (fres * refl[1] + (1.0 - fres) * body[1] + lobe * sun_rgb[1]) * tr + HAZE[1] * haze;
            w2[k] = (fres * refl[2] + (1.0 - fres) * body[2] + lobe * sun_rgb[2]) * tr + HAZE[2] * haze;
            f0[k] = refl[0];
            f1[k] = refl[1];
            f2[k] = refl[2];
            fress[k] = fres * tr;
            r0[k] = r[0];
            r1[k] = r[1];
            r2[k] = r[2];
        }
    }
}

/// Makes sure the water sample rows around image row `y` are shaded (sample rows are the even
/// image rows; row `y` needs `y` itself if even, else `y - 1` and `y + 1`).
#[inline(always)]
pub(crate) fn ensure_water(ctx: &FrameCtx, y: usize, a: &mut RowSoa, fresh: &mut [bool; 2]) {
    let need: &[usize] = if y.is_multiple_of(2) { &[y, y] } else { &[y - 1, y + 1] };
    for &ys in need {
        let have = (0..2).any(|i| fresh[i] && a.water[i].y == ys);
        if !have {
            // Replace the row that is not needed.
            let keep = need;
            let slot = (0..2).find(|&i| !fresh[i] || !keep.contains(&a.water[i].y)).unwrap_or(0);
            water_row(ctx, ys, a, slot);
            fresh[slot] = true;
        }
    }
}

/// Renders the background of row `y` into `rows` (colour, depth, ray; water from the sample
/// rows, which `fresh` tracks within a chunk).
#[inline(always)]
pub(crate) fn render_row(ctx: &FrameCtx, y: usize, rows: &mut RowBuffers, fresh: &mut [bool; 2]) {
    let w = ctx.width;
    let bg = ctx.background;
    let sky = &ctx.sky;
    let shore = ctx.shore;
    let eye = [ctx.eye[0] as f32, ctx.eye[1] as f32];
    let ez = shore.eye_z;
    let bins_per_unit = SHORE_BINS as f32 / 4.0;
    let sun = sky.sun;
    let a = &mut rows.soa;
    rays(ctx, y, 1, &mut a.d, w);
    {
        let [dxs, dys, dzs] = &a.d;
        let [s0, s1, s2] = &mut a.sky;
        sky_row(
            ctx.avx2,
            sun,
            sky.sun_rgb,
            &dxs[..w],
            &dys[..w],
            &dzs[..w],
            &mut a.tan_el[..w],
            &mut a.pa[..w],
            &mut s0[..w],
            &mut s1[..w],
            &mut s2[..w],
        );
    }
    let mut any_water = false;
    for x in 0..w {
        let bin = ((a.pa[x] * bins_per_unit) as usize).min(SHORE_BINS - 1);
        a.bin[x] = bin as u32;
        let (te, r) = (a.tan_el[x], shore.range[bin]);
        let class = if !r.is_finite() {
            if a.d[2][x] >= 0.0 { SKY } else { WATER }
        } else if te > shore.tan_hi[bin] {
            SKY
        } else if te >= shore.tan_lo[bin] {
            WALL
        } else {
            WATER
        };
        a.class[x] = class;
        any_water |= class == WATER;
    }
    if any_water {
        ensure_water(ctx, y, a, fresh);
        // The row's water colour from the sample rows: bilinear, weights 0 or 1/2.
        let base = y - y % 2;
        let ia = if a.water[0].y == base { 0 } else { 1 };
        let fy = if y % 2 == 1 { 0.5 } else { 0.0 };
        let (lo, hi) = (&a.water[ia], &a.water[1 - ia]);
        let n = w / 2 + 1;
        for c in 0..3 {
            let (l, h) = (&lo.rgb[c][..n], &hi.rgb[c][..n]);
            let col = &mut a.sky_or_water[c][..n];
            for k in 0..n {
                col[k] = l[k] + (h[k] - l[k]) * fy;
            }
        }
    }
    // Compose: sky or water by selects (vectorised), then the sky's clouds and sun and the
    // shore's texture pixel by pixel.
    {
        let (class, dz) = (&a.class[..w], &a.d[2][..w]);
        let rgb = &mut rows.rgb[..3 * w];
        let depth = &mut rows.depth[..w];
        for c in 0..3 {
            let (sk, wa) = (&a.sky[c][..w], &a.sky_or_water[c][..w / 2 + 1]);
            for x in 0..w {
                let k = x / 2;
                let water = if x % 2 == 1 { 0.5 * (wa[k] + wa[(k + 1).min(w / 2)]) } else { wa[k] };
                rgb[3 * x + c] = if class[x] == WATER { water } else { sk[x] };
            }
        }
        for x in 0..w {
            depth[x] = if class[x] == WATER { ez / (-dz[x]).max(1e-4) } else { f32::INFINITY };
        }
    }
    for x in 0..w {
        match a.class[x] {
            SKY => {
                let d = [a.d[0][x], a.d[1][x], a.d[2][x]];
                let px = &mut rows.rgb[3 * x..3 * x + 3];
                let mut c = [px[0], px[1], px[2]];
                sky.clouds(&mut c, d, a.tan_el[x], eye, bg);
                if d[0] * sun[0] + d[1] * sun[1] + d[2] * sun[2] > SUN_DISK_COS {
                    c = [SUN_DISK; 3];
                }
                px.copy_from_slice(&c);
            }
            WALL => {
                let bin = a.bin[x] as usize;
                let r = shore.range[bin];
                let te = a.tan_el[x];
                rows.rgb[3 * x..3 * x + 3].copy_from_slice(&shore.colour(bin, ez + te * r));
                rows.depth[x] = r * (1.0 + te * te).sqrt();
            }
            _ => {}
        }
    }
}
