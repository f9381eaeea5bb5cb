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
//! All of it is shaded at every other pixel of every other row and interpolated ([`SampleRow`]);
//! tiles of the ray grid that can only show water or only sky skip the per-sample classification
//! ([`TileKind`]); the row passes are written as structure-of-arrays loops without calls so they
//! vectorise, float-to-index conversions go through the float adder ([`floor_u22`]) because
//! saturating casts do not vectorise, and the gathers (shore bins, texels) sit in their own loops.

use super::objects::RowBuffers;
use super::{CameraParams, FrameCtx, GRID};
use crate::sensors::geometry::ray_segment_2d;
use crate::sensors::noise::FastRng;
use crate::sensors::scene::{Scene, Shore};

/// Texels per side of the wave and cloud tiles (a power of two).
const TILE: usize = 256;
/// Mip levels of a wave tile (256 down to 1).
const LEVELS: usize = 9;
/// Room for a tile's mip chain (`4/3 TILE^2` texels), rounded up to a power of two.
const TEXELS: usize = 1 << 17;
/// Pseudo-angle bins of the shore over a full turn.
pub(crate) const SHORE_BINS: usize = 8192;
/// Shore bins per block of [`ShoreColumns`]'s coarse bounds (divides [`SHORE_BINS`]).
const BLOCK: usize = 32;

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
    /// Slopes of every level, level `l` (`(TILE >> l)^2` texels) from [`level_offset`],
    /// quantised by `scale`. A power-of-two array, so a masked index needs no bounds check.
    texels: Box<[[i8; 2]; TEXELS]>,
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
    fn xf(&self) -> TileXf {
        TileXf { inv_texel: 1.0 / self.texel_m, drift: self.drift, rot: self.rot, scale: self.scale }
    }
}

/// The textures the background samples: waves and clouds. Built once per camera.
pub(crate) struct Background {
    tiles: [WaveTile; 2],
    /// Cloud density 0..1.
    clouds: Box<[f32; TILE * TILE]>,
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
            clouds: cloud_tile(&mut rng).into_boxed_slice().try_into().unwrap_or_else(|_| unreachable!("TILE^2")),
            cover: p.clouds,
            ripple_var: p.ripple_slope * p.ripple_slope,
            glint: p.glint,
            haze_k: -(1.0 - p.haze).ln() / 1000.0,
        }
    }

    /// Extinction of the haze per metre: `d` metres of air pass `T = exp(-k d)`, which the
    /// shading takes as `1 / (1 + x + x^2 / 2)`, `x = k d` (within 2 % for `x < 0.5`, and still
    /// monotonic beyond).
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

/// The shoreline seen from the camera, per pseudo-angle bin ([`pseudo_angle`]): recomputed when
/// the camera moves.
#[derive(Default)]
pub(crate) struct ShoreColumns {
    eye: Option<[f64; 3]>,
    key: (usize, [u64; 2]),
    /// The bins last computed.
    window: BinWindow,
    /// Range to the wall, m (`INFINITY`: none).
    pub range: Vec<f32>,
    /// Position along the shoreline, m (world-anchored: the texture stays put as the boat moves).
    arc: Vec<f32>,
    /// Height of the shore polygon's top at the hit, m (the wall's own top is in `reach`).
    top: Vec<f32>,
    /// Per bin `(lo, hi)`: sky above `hi`, wall from `lo` up, water below (tan elevation). A bin
    /// without shore holds `(inf, -1e-30)`: sky from the horizon up, water below. One gather.
    lohi: Vec<[f32; 2]>,
    /// The lowest `lo` and highest `hi` of each block of [`BLOCK`] bins: conservative bounds
    /// for a span of bins in two or three reads.
    block_lohi: Vec<[f32; 2]>,
    /// Per bin what a water sample's reflection needs first: range and top (one gather).
    reach: Vec<[f32; 2]>,
    /// Per bin the wall's mean colour, for the water samples whose reflection shows it.
    mean: Vec<[f32; 3]>,
    /// Per bin what the wall's texture needs ([`wall_rows`]). One gather.
    wall: Vec<WallBin>,
    eye_z: f32,
}

/// The shore in one bin as its wall's texture needs it.
#[derive(Clone, Copy, Debug, Default)]
struct WallBin {
    /// Position along the shoreline, m.
    arc: f32,
    /// Height of the top, m (at least 0.1).
    top: f32,
    /// 0 trees, 1 building, 2 sea wall and scrub.
    kind: f32,
    /// Haze transmittance of the column.
    trans: f32,
    /// Colour before shading and haze.
    base: [f32; 3],
}

/// A run of shore bins, `count` of them from `start`, wrapping; whole [`BLOCK`]s.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct BinWindow {
    start: usize,
    count: usize,
}

impl BinWindow {
    /// Every bin.
    pub(crate) const ALL: Self = Self { start: 0, count: SHORE_BINS };

    fn has(&self, bin: usize) -> bool {
        (bin + SHORE_BINS - self.start) % SHORE_BINS < self.count
    }

    fn contains(&self, other: &Self) -> bool {
        self.count == SHORE_BINS
            || (other.count <= self.count
                && self.has(other.start)
                && (other.start + SHORE_BINS - self.start) % SHORE_BINS + other.count <= self.count)
    }

    fn bins(&self) -> impl Iterator<Item = usize> + use<> {
        let (start, count) = (self.start, self.count);
        (0..count).map(move |i| (start + i) % SHORE_BINS)
    }
}

/// The bins the rays `dirs` (world, any length) span, with a margin of 8 blocks (about 6
/// degrees) so a camera that turns a little does not recompute, and the tiles' bounds never
/// read a bin outside.
pub(crate) fn view_window(dirs: &[[f32; 3]]) -> BinWindow {
    let Some(first) = dirs.first() else { return BinWindow::ALL };
    let centre = pseudo_angle(first[0], first[1]);
    let (mut lo, mut hi) = (0.0f32, 0.0f32);
    for d in dirs {
        let mut delta = pseudo_angle(d[0], d[1]) - centre;
        if delta >= 2.0 {
            delta -= 4.0;
        } else if delta < -2.0 {
            delta += 4.0;
        }
        (lo, hi) = (lo.min(delta), hi.max(delta));
    }
    let bins = SHORE_BINS as f32 / 4.0;
    let margin = 8 * BLOCK as i64;
    let first_bin = ((centre + lo) * bins).floor() as i64 - margin;
    let last_bin = ((centre + hi) * bins).ceil() as i64 + margin;
    let start = first_bin.div_euclid(BLOCK as i64) * BLOCK as i64;
    let count = ((last_bin - start + 1) as usize).div_ceil(BLOCK) * BLOCK;
    if count >= SHORE_BINS {
        return BinWindow::ALL;
    }
    BinWindow { start: start.rem_euclid(SHORE_BINS as i64) as usize, count }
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
    let n = (x * x + y * y).sqrt();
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
    /// Only the bins of `window` ([`view_window`]) are computed: the camera reads no others.
    pub(crate) fn update(&mut self, shore: &Shore, eye: [f64; 2], eye_z: f64, bg: &Background, window: BinWindow) {
        let key = (shore.vertices.len(), shore.vertices.first().map_or([0; 2], |v| [v[0].to_bits(), v[1].to_bits()]));
        if let Some(e) = self.eye
            && key == self.key
            && (e[0] - eye[0]).hypot(e[1] - eye[1]) < 0.02
            && (e[2] - eye_z).abs() < 0.02
            && self.window.contains(&window)
        {
            return;
        }
        self.eye = Some([eye[0], eye[1], eye_z]);
        self.key = key;
        self.window = window;
        self.eye_z = eye_z.max(0.05) as f32;
        let n = SHORE_BINS;
        // The window's bins back to "no shore" (the frame reads no others: resetting all
        // bins of every table was most of the cost of a moving camera's update).
        self.arc.resize(n, 0.0);
        self.top.resize(n, 0.0);
        self.range.resize(n, f32::INFINITY);
        self.lohi.resize(n, [f32::INFINITY, -1e-30]);
        self.reach.resize(n, [f32::INFINITY, 0.0]);
        self.mean.resize(n, HAZE);
        self.wall.resize(n, WallBin::default());
        self.block_lohi.resize(n / BLOCK, [f32::INFINITY, 0.0]);
        for b in window.bins() {
            (self.arc[b], self.top[b], self.range[b]) = (0.0, 0.0, f32::INFINITY);
            (self.lohi[b], self.reach[b], self.mean[b]) = ([f32::INFINITY, -1e-30], [f32::INFINITY, 0.0], HAZE);
            self.wall[b] = WallBin::default();
        }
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
                    if !window.has(bin) {
                        continue;
                    }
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
        for b in window.bins() {
            let r = self.range[b];
            if !r.is_finite() {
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
                (0.0, self.top[b].clamp(4.0, 14.0) * (0.85 + 0.3 * bump), green)
            } else if pick < 0.85 {
                let g = 0.25 + 0.3 * unit(hash2(seg, 23));
                let warm = 0.06 * unit(hash2(seg, 29));
                let h = 5.0 + 17.0 * unit(hash2(seg, 31));
                (1.0, h, [g + warm, g + 0.5 * warm, g - 0.02])
            } else {
                (2.0, 1.5 + 2.0 * smooth1(arc / 4.0, 7), [0.16, 0.15, 0.12])
            };
            let trans = (-bg.haze_k * r).exp();
            let shade = 0.8;
            let mean = std::array::from_fn(|c| base[c] * shade * trans + HAZE[c] * (1.0 - trans));
            self.lohi[b] = [-z / r, (top - z) / r];
            (self.reach[b], self.mean[b]) = ([r, top], mean);
            self.wall[b] = WallBin { arc, top: top.max(0.1), kind, trans, base };
        }
        for b in window.bins().step_by(BLOCK) {
            let block = &self.lohi[b..b + BLOCK];
            self.block_lohi[b / BLOCK] =
                block.iter().fold([f32::INFINITY, 0.0f32], |a, b| [a[0].min(b[0]), a[1].max(b[1])]);
        }
    }
}

super::simd_kernel! {
    /// The wall's colour at heights `z` (m) on it, for the bins' textures gathered into planes:
    /// trees darker below the crowns, buildings with dark windows on a 2.3 x 3.1 m grid, sea
    /// walls and scrub; all with fine grain (a hash on 0.36 m cells), wet and shaded at the
    /// waterline, hazed with distance.
    fn wall_rows(
        z: &[f32],
        arc: &[f32],
        top: &[f32],
        kind: &[f32],
        trans: &[f32],
        b0: &[f32],
        b1: &[f32],
        b2: &[f32],
        o0: &mut [f32],
        o1: &mut [f32],
        o2: &mut [f32],
    ) {
        let n = z.len();
        let (arc, top, kind, trans) = (&arc[..n], &top[..n], &kind[..n], &trans[..n]);
        let (b0, b1, b2, o0, o1, o2) = (&b0[..n], &b1[..n], &b2[..n], &mut o0[..n], &mut o1[..n], &mut o2[..n]);
        for i in 0..n {
            let zi = z[i].clamp(0.0, 1e5);
            let (a, tp) = (arc[i].clamp(0.0, 1e6), top[i]);
            let fine = unit(hash2(floor_u22(a * 2.8) as i32, floor_u22(zi * 2.8) as i32));
            let trees = (0.5 + 0.8 * fine) * (0.55 + 0.45 * (zi / tp).min(1.0));
            let (fx, fy) = (a / 2.3, zi / 3.1);
            let (wx, wy) = (fx - floor_u22(fx) as i32 as f32, fy - floor_u22(fy) as i32 as f32);
            let window = zi > 1.2 && zi < tp - 0.8 && (0.3..0.72).contains(&wx) && (0.35..0.78).contains(&wy);
            let building = if window { 0.25 + 0.2 * fine } else { 0.85 + 0.3 * fine };
            let low = 0.6 + 0.8 * fine;
            let k = if kind[i] < 0.5 { trees } else if kind[i] < 1.5 { building } else { low };
            let k = if zi < 0.5 { k * 0.45 } else { k };
            let t = trans[i];
            let k = k * 0.8 * t;
            o0[i] = b0[i] * k + HAZE[0] * (1.0 - t);
            o1[i] = b1[i] * k + HAZE[1] * (1.0 - t);
            o2[i] = b2[i] * k + HAZE[2] * (1.0 - t);
        }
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
}

/// The background (sky, shore and water) shaded at every other pixel of every other row, a
/// quarter of the pixels, and interpolated in between; the objects are drawn over it at every
/// pixel. Sky and water vary smoothly from sample to sample; the skyline and the waterline soften
/// over two pixels, about what the lens does anyway; in the near field one texel of the ripple
/// map spans several pixels. One sample row: `w / 2 + 1` samples at `x = 0, 2, .., w`.
#[derive(Default)]
pub(crate) struct SampleRow {
    /// Image row of the samples.
    pub y: usize,
    /// Linear colour after haze; in display counts once the row is done in a frame without
    /// blur ([`FrameCtx::display`]).
    pub rgb: [Vec<f32>; 3],
    /// The linear colour, kept for the meter in such a frame.
    pub lin: [Vec<f32>; 3],
    /// What each sample shows: [`SKY`], [`WALL`] or [`WATER`].
    pub class: Vec<u8>,
    /// Range to the wall where a sample shows it, m.
    pub wall_t: Vec<f32>,
    /// Water: range to the ground point, m.
    pub t: Vec<f32>,
    /// Water: Fresnel weight of the reflection after haze.
    pub fres: Vec<f32>,
    /// Water: ground point, m.
    pub g: [Vec<f32>; 2],
    /// Water: reflected ray.
    pub r: [Vec<f32>; 3],
    /// Water: what the reflection shows.
    pub refl: [Vec<f32>; 3],
}

impl SampleRow {
    fn resize(&mut self, n: usize) {
        let planes = self.rgb.iter_mut().chain(self.lin.iter_mut()).chain(self.g.iter_mut()).chain(self.r.iter_mut());
        for v in planes.chain(self.refl.iter_mut()) {
            v.resize(n, 0.0);
        }
        self.class.resize(n, SKY);
        self.wall_t.resize(n, f32::INFINITY);
        self.t.resize(n, 0.0);
        self.fres.resize(n, 0.0);
    }
}

/// Working arrays of one row (structure of arrays, so the passes vectorise): the sample rows and
/// their scratch at `w / 2 + 1` samples, the rays at every pixel where objects are drawn.
#[derive(Default)]
pub(crate) struct RowSoa {
    /// Unit world ray of every pixel (rows that objects may cover).
    pub d: [Vec<f32>; 3],
    /// The sample rows at and around this one: the even image rows.
    pub samples: [SampleRow; 2],
    /// Unit world ray of each sample.
    wd: [Vec<f32>; 3],
    /// Elevation tangent, shore bin, cloud texel and density, sky colour of each sample.
    tan_el: Vec<f32>,
    bin: Vec<u32>,
    cloud_idx: Vec<u32>,
    dens: Vec<f32>,
    sky: [Vec<f32>; 3],
    /// The wall under a run of samples: height, range, the bins' textures, the colour.
    wz: Vec<f32>,
    wdepth: Vec<f32>,
    warc: Vec<f32>,
    wtop: Vec<f32>,
    wkind: Vec<f32>,
    wtrans: Vec<f32>,
    wb: [Vec<f32>; 3],
    wout: [Vec<f32>; 3],
    /// The parts seen in the samples' reflections.
    mirror: super::objects::MirrorScratch,
    /// Water: the shore bin of each sample, slopes, footprint.
    wbin: Vec<u32>,
    slope: [Vec<f32>; 3],
    fp2: Vec<f32>,
    /// Per wave tile: texel index, mip level, texel.
    texel: [Vec<u32>; 2],
    level: [Vec<u32>; 2],
    q: [Vec<[i8; 2]>; 2],
    /// The shore in each sample's azimuth: range, top; whether its reflection shows it.
    wshore: [Vec<f32>; 3],
    /// This row's colour at the sample columns.
    wcol: [Vec<f32>; 3],
}

impl RowSoa {
    pub(crate) fn resize(&mut self, w: usize) {
        for v in &mut self.d {
            v.resize(w, 0.0);
        }
        let n = w / 2 + 1;
        for s in &mut self.samples {
            s.resize(n);
        }
        for v in self
            .wd
            .iter_mut()
            .chain(self.sky.iter_mut())
            .chain(self.wb.iter_mut())
            .chain(self.wout.iter_mut())
            .chain(self.slope.iter_mut())
            .chain(self.wcol.iter_mut())
            .chain(self.wshore.iter_mut())
        {
            v.resize(n, 0.0);
        }
        for v in [
            &mut self.tan_el,
            &mut self.dens,
            &mut self.wz,
            &mut self.wdepth,
            &mut self.warc,
            &mut self.wtop,
            &mut self.wkind,
            &mut self.wtrans,
            &mut self.fp2,
        ] {
            v.resize(n, 0.0);
        }
        for v in [&mut self.bin, &mut self.cloud_idx, &mut self.wbin] {
            v.resize(n, 0);
        }
        for v in self.texel.iter_mut().chain(self.level.iter_mut()) {
            v.resize(n, 0);
        }
        for v in &mut self.q {
            v.resize(n, [0; 2]);
        }
    }
}

/// What a sample shows.
const SKY: u8 = 0;
const WALL: u8 = 1;
const WATER: u8 = 2;

/// Offset that keeps texel coordinates positive (a multiple of every tile side): coordinates
/// clamped to `+-LIMIT` then lie in `[0, 2^22)`, where [`floor_u22`] works.
const POSITIVE: f32 = 2_097_152.0;
/// Texel coordinates are clamped to this (far beyond any tile's repeat).
const LIMIT: f32 = 2_000_000.0;

/// `floor(x)` (ties at `.5` may go either way) for `0 <= x < 2^22`, by the float adder:
/// `x - 1/2 + 1.5 2^23` rounds to an integer whose low bits are the result. Unlike `as u32`,
/// which must saturate and catch NaN, it vectorises.
#[inline(always)]
pub(crate) fn floor_u22(x: f32) -> u32 {
    (x - 0.5 + 12_582_912.0).to_bits() & 0x3F_FFFF
}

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
/// `from <= k < n` (`from` a multiple of `GRID / step`), bilinear in the grid (`step` divides
/// [`GRID`]).
#[inline(always)]
fn rays(ctx: &FrameCtx, y: usize, step: usize, out: &mut [Vec<f32>; 3], from: usize, n: usize) {
    match step {
        1 => rays_by::<GRID>(ctx, y, out, from, n),
        2 => rays_by::<{ GRID / 2 }>(ctx, y, out, from, n),
        _ => unreachable!("rays are cast every pixel or every other one"),
    }
}

/// [`rays`] with `P = GRID / step` samples a grid cell: fixed-length inner loops vectorise.
#[inline(always)]
fn rays_by<const P: usize>(ctx: &FrameCtx, y: usize, out: &mut [Vec<f32>; 3], from: usize, n: usize) {
    let gw = ctx.gw;
    let gh = ctx.grid_world.len() / gw;
    let j = (y / GRID).min(gh - 2);
    let fy = (y - j * GRID) as f32 / GRID as f32;
    let g0 = &ctx.grid_world[j * gw..(j + 1) * gw];
    let g1 = &ctx.grid_world[(j + 1) * gw..(j + 2) * gw];
    // The grid row at y, then along each cell the ray is affine in x.
    debug_assert!(from.is_multiple_of(P));
    let c0 = from / P;
    let [ox, oy, oz] = out;
    let (ox, oy, oz) = (&mut ox[from..n], &mut oy[from..n], &mut oz[from..n]);
    #[inline(always)]
    fn ends(g0: &[[f32; 3]], g1: &[[f32; 3]], fy: f32, c: usize, k: usize) -> (f32, f32) {
        let c = c.min(g0.len() - 2);
        let a = g0[c][k] + (g1[c][k] - g0[c][k]) * fy;
        let b = g0[c + 1][k] + (g1[c + 1][k] - g0[c + 1][k]) * fy;
        (a, b)
    }
    let ramp: [f32; P] = std::array::from_fn(|i| i as f32 / P as f32);
    let full = (n - from) / P;
    for (k, o) in [&mut *ox, &mut *oy, &mut *oz].into_iter().enumerate() {
        for (c, chunk) in o.chunks_exact_mut(P).enumerate() {
            let (a, b) = ends(g0, g1, fy, c0 + c, k);
            let chunk: &mut [f32; P] = chunk.try_into().unwrap_or_else(|_| unreachable!("chunks of P"));
            for (v, r) in chunk.iter_mut().zip(ramp) {
                *v = a + (b - a) * r;
            }
        }
        let (a, b) = ends(g0, g1, fy, c0 + full, k);
        for (v, r) in o[full * P..].iter_mut().zip(ramp) {
            *v = a + (b - a) * r;
        }
    }
    for ((x, y), z) in ox.iter_mut().zip(oy.iter_mut()).zip(oz.iter_mut()) {
        let inv = 1.0 / (*x * *x + *y * *y + *z * *z).sqrt();
        *x *= inv;
        *y *= inv;
        *z *= inv;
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

/// Shades the background samples of image row `y` (see [`SampleRow`]) into slot `which`: the
/// water over the row unless it is all sky, the sky over the runs of tiles that are not all
/// water, the wall over the runs of mixed tiles, each kept where the sample shows it.
#[inline(always)]
pub(crate) fn sample_row(ctx: &FrameCtx, y: usize, a: &mut RowSoa, which: usize) {
    let n = ctx.width / 2 + 1;
    let cells = ctx.gw - 1;
    let band = (y / GRID).min(ctx.tiles.len() / cells - 1);
    let tiles = &ctx.tiles[band * cells..(band + 1) * cells];
    rays(ctx, y, 2, &mut a.wd, 0, n);
    a.samples[which].y = y;
    if !tiles.iter().all(|&k| k == TileKind::Sky) {
        water_samples(ctx, y, a, which);
    }
    if tiles.iter().all(|&k| k == TileKind::Water) {
        a.samples[which].class[..n].fill(WATER);
        finish_samples(ctx, y, &mut a.samples[which]);
        return;
    }
    // The samples of tile `c` (the last also takes the sample at `x = w`).
    const S: usize = GRID / 2;
    let span = |c: usize| c * S..if c + 1 == cells { n } else { (c + 1) * S };
    // Runs of tiles `first..end` where `pick` holds.
    let runs = |pick: fn(TileKind) -> bool| {
        let mut c = 0;
        std::iter::from_fn(move || {
            while c < cells && !pick(tiles[c]) {
                c += 1;
            }
            let start = c;
            while c < cells && pick(tiles[c]) {
                c += 1;
            }
            (c > start).then(|| span(start).start..span(c - 1).end)
        })
    };
    for xs in runs(|k| k != TileKind::Water) {
        sky_samples(ctx, a, xs);
    }
    // Classify: whole tiles by kind, mixed ones per sample (the shore bin's bounds in one gather).
    let shore = ctx.shore;
    let ez = shore.eye_z;
    let bins_per_unit = SHORE_BINS as f32 / 4.0;
    let RowSoa { samples, wd, tan_el, bin, sky, wz, wdepth, warc, wtop, wkind, wtrans, wb, wout, .. } = a;
    let out = &mut samples[which];
    for (c, &kind) in tiles.iter().enumerate() {
        let xs = span(c);
        match kind {
            TileKind::Water => out.class[xs].fill(WATER),
            TileKind::Sky => out.class[xs].fill(SKY),
            TileKind::Mixed => {
                for k in xs {
                    let b = (floor_u22(pseudo_sel(wd[0][k], wd[1][k]) * bins_per_unit) as usize).min(SHORE_BINS - 1);
                    bin[k] = b as u32;
                    let te = tan_el[k];
                    let [lo, hi] = shore.lohi[b];
                    out.class[k] = if te > hi {
                        SKY
                    } else if te >= lo {
                        WALL
                    } else {
                        WATER
                    };
                }
            }
        }
    }
    // The wall over each run of mixed tiles: its bins' textures gathered, shaded as planes.
    for xs in runs(|k| k == TileKind::Mixed) {
        if !out.class[xs.clone()].contains(&WALL) {
            continue;
        }
        let (x0, m) = (xs.start, xs.len());
        for (i, k) in xs.clone().enumerate() {
            let b = bin[k] as usize;
            let wall = &shore.wall[b];
            let r = shore.range[b];
            let te = tan_el[k];
            wz[i] = if r.is_finite() { ez + te * r } else { 0.0 };
            wdepth[i] = r * (1.0 + te * te).sqrt();
            (warc[i], wtop[i], wkind[i], wtrans[i]) = (wall.arc, wall.top, wall.kind, wall.trans);
            (wb[0][i], wb[1][i], wb[2][i]) = (wall.base[0], wall.base[1], wall.base[2]);
        }
        let [o0, o1, o2] = wout;
        wall_rows(
            ctx.simd,
            &wz[..m],
            &warc[..m],
            &wtop[..m],
            &wkind[..m],
            &wtrans[..m],
            &wb[0][..m],
            &wb[1][..m],
            &wb[2][..m],
            &mut o0[..m],
            &mut o1[..m],
            &mut o2[..m],
        );
        let class = &out.class[xs.clone()];
        for (plane, o) in out.rgb.iter_mut().zip(wout.iter()) {
            for ((p, &v), &c) in plane[xs.clone()].iter_mut().zip(&o[..m]).zip(class) {
                *p = if c == WALL { v } else { *p };
            }
        }
        for ((t, &v), &c) in out.wall_t[xs].iter_mut().zip(&wdepth[..m]).zip(class) {
            *t = if c == WALL { v } else { f32::INFINITY };
        }
        debug_assert!(x0 + m <= n);
    }
    // The sky where it shows.
    let class = &out.class[..n];
    for (plane, s) in out.rgb.iter_mut().zip(sky.iter()) {
        for ((p, &v), &c) in plane[..n].iter_mut().zip(&s[..n]).zip(class) {
            *p = if c == SKY { v } else { *p };
        }
    }
    finish_samples(ctx, y, out);
}

/// Ends a sample row: without motion blur, keeps its linear colour for the meter (which reads
/// every fourth row) and encodes it to display counts ([`FrameCtx::display`]).
#[inline(always)]
fn finish_samples(ctx: &FrameCtx, y: usize, out: &mut SampleRow) {
    if ctx.display {
        if y.is_multiple_of(4) {
            for (lin, c) in out.lin.iter_mut().zip(&out.rgb) {
                lin.copy_from_slice(c);
            }
        }
        ctx.post.encode_samples(ctx, y, &mut out.rgb);
    }
}

/// The meter's sum over row `y` (even) in a display-space frame: luminance at every fourth
/// pixel in linear light (clipped at 2, as the meter sees saturated pixels), the parts' where
/// they show in `parts`, else the background's sample there; and the count.
pub(crate) fn meter_row(rows: &RowBuffers, y: usize, parts: std::ops::Range<usize>, w: usize) -> (f64, u64) {
    let a = &rows.soa;
    let s = if a.samples[0].y == y { &a.samples[0] } else { &a.samples[1] };
    let hit = rows.hit_prim();
    let (mut sum, mut n) = (0.0f64, 0u64);
    for x in (0..w).step_by(4) {
        let c = if parts.contains(&x) && hit[x] != u32::MAX {
            [rows.rgb[0][x], rows.rgb[1][x], rows.rgb[2][x]]
        } else {
            [s.lin[0][x / 2], s.lin[1][x / 2], s.lin[2][x / 2]]
        };
        sum += (0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]).min(2.0) as f64;
        n += 1;
    }
    (sum, n)
}

/// Shades row `y`'s samples as water (see the module doc) into slot `which`, the rays in `a.wd`.
#[inline(always)]
fn water_samples(ctx: &FrameCtx, y: usize, a: &mut RowSoa, which: usize) {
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
    let out = &mut a.samples[which];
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
            wbin[k] = floor_u22(pseudo_sel(dxs[k], dys[k]) * bins_per_unit).min(SHORE_BINS as u32 - 1);
        }
    }
    // Wave slopes: texel indices by vector arithmetic, then the loads, then the slopes.
    let t_now = sky.time;
    {
        let (ts, gx, gy) = (&out.t[..n], &out.g[0][..n], &out.g[1][..n]);
        for (fp2, &t) in a.fp2[..n].iter_mut().zip(ts) {
            // Biased towards the footprint along the view (t / (f sin dep)), which is what aliases
            // at grazing angles: t^2 / (f^2 sin^1.5 dep), sin dep = h / t.
            *fp2 = t * t * t * fp_k * (t / ez).sqrt();
        }
        for (tile, (idx, lvl)) in bg.tiles.iter().zip(a.texel.iter_mut().zip(a.level.iter_mut())) {
            texel_index(ctx.simd, tile.xf(), t_now, gx, gy, &a.fp2[..n], &mut idx[..n], &mut lvl[..n]);
        }
        let [sxs, sys, s2s] = &mut a.slope;
        let [wr, wt, _] = &mut a.wshore;
        let [q0, q1] = &mut a.q;
        let [i0, i1] = &a.texel;
        let [l0, l1] = &a.level;
        let [tile0, tile1] = &bg.tiles;
        // As a fixed-size table, so the clamped index needs no bounds check in the gather.
        let reach: &[[f32; 2]; SHORE_BINS] = shore.reach[..].try_into().unwrap_or_else(|_| unreachable!("bins"));
        for ((r, t), &b) in wr[..n].iter_mut().zip(&mut wt[..n]).zip(&a.wbin[..n]) {
            [*r, *t] = reach[(b as usize).min(SHORE_BINS - 1)];
        }
        let (q0, q1, s2s) = (&mut q0[..n], &mut q1[..n], &mut s2s[..n]);
        let (i0, i1, l0, l1) = (&i0[..n], &i1[..n], &l0[..n], &l1[..n]);
        for k in 0..n {
            q0[k] = tile0.texels[i0[k] as usize & (TEXELS - 1)];
            q1[k] = tile1.texels[i1[k] as usize & (TEXELS - 1)];
            s2s[k] = bg.ripple_var
                + tile0.lost_var[(l0[k] as usize).min(LEVELS - 1)]
                + tile1.lost_var[(l1[k] as usize).min(LEVELS - 1)];
        }
        slopes(ctx.simd, tile0.xf(), tile1.xf(), &q0[..n], &q1[..n], &mut sxs[..n], &mut sys[..n]);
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
    let [wr, wt, walls] = &mut a.wshore;
    let [w0, w1, w2] = &mut out.rgb;
    let [r0, r1, r2] = &mut out.r;
    let [f0, f1, f2] = &mut out.refl;
    shade_water(
        ctx.simd,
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
        &mut walls[..n],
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
    // The shore in the reflection where it shows: its mean colour for the sky's. Most blocks
    // of samples show none, which one vector compare per block finds.
    const B: usize = 16;
    for (j, block) in walls[..n].chunks(B).enumerate() {
        if !block.iter().fold(false, |any, &wall| any | (wall != 0.0)) {
            continue;
        }
        for (i, &wall) in block.iter().enumerate() {
            let k = j * B + i;
            if wall != 0.0 {
                let m = shore.mean[(a.wbin[k] as usize).min(SHORE_BINS - 1)];
                for (c, &mc) in m.iter().enumerate() {
                    out.rgb[c][k] += out.fres[k] * (mc - out.refl[c][k]);
                    out.refl[c][k] = mc;
                }
            }
        }
    }
    super::objects::reflect_samples(ctx, y, out, &mut a.mirror);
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
struct TileXf {
    inv_texel: f32,
    drift: [f32; 2],
    rot: [f32; 2],
    scale: f32,
}

super::simd_kernel! {
    /// Texel index (into [`WaveTile::texels`]) and mip level of each ground point `(gx, gy)` at
    /// time `t`, for footprints `fp2` (see [`WaveTile::sample`], whose arithmetic this is).
    fn texel_index(xf: TileXf, t: f32, gx: &[f32], gy: &[f32], fp2: &[f32], idx: &mut [u32], lvl: &mut [u32]) {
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

super::simd_kernel! {
    /// World slopes, summed over both tiles, from their quantised texels.
    fn slopes(a: TileXf, b: TileXf, qa: &[[i8; 2]], qb: &[[i8; 2]], sx: &mut [f32], sy: &mut [f32]) {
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

super::simd_kernel! {
    /// Per pixel of a row of unit rays: elevation tangent, and the sky's gradient and halo (see
    /// the module doc).
    fn sky_row(
        sun: [f32; 3],
        sun_rgb: [f32; 3],
        dxs: &[f32],
        dys: &[f32],
        dzs: &[f32],
        tan_el: &mut [f32],
        s0: &mut [f32],
        s1: &mut [f32],
        s2: &mut [f32],
    ) {
        let w = dxs.len();
        let (dys, dzs, tan_el) = (&dys[..w], &dzs[..w], &mut tan_el[..w]);
        let (s0, s1, s2) = (&mut s0[..w], &mut s1[..w], &mut s2[..w]);
        for x in 0..w {
            let (dx, dy, dz) = (dxs[x], dys[x], dzs[x]);
            let hl = (dx * dx + dy * dy).max(1e-20).sqrt();
            let te = dz / hl;
            tan_el[x] = te;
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

super::simd_kernel! {
    /// Cloud texel of each ray of a row: where it meets the layer [`CLOUD_Z_M`] up, drifting
    /// 5 m/s east (rays at or below the horizon get some texel; their cloud weight is 0).
    fn cloud_texels(dxs: &[f32], dys: &[f32], dzs: &[f32], eye: [f32; 2], drift_m: f32, idx: &mut [u32]) {
        let w = dxs.len();
        let (dys, dzs, idx) = (&dys[..w], &dzs[..w], &mut idx[..w]);
        let inv = 1.0 / CLOUD_TEXEL_M;
        for x in 0..w {
            let k = CLOUD_Z_M / dzs[x].max(1e-3);
            let u = ((eye[0] + dxs[x] * k + drift_m) * inv).clamp(-LIMIT, LIMIT);
            let v = ((eye[1] + dys[x] * k) * inv).clamp(-LIMIT, LIMIT);
            let i = floor_u22(u + POSITIVE) & (TILE as u32 - 1);
            let j = floor_u22(v + POSITIVE) & (TILE as u32 - 1);
            idx[x] = j * TILE as u32 + i;
        }
    }
}

super::simd_kernel! {
    /// Lays the clouds of density `dens` over the sky colours and draws the sun's disk: a cloud
    /// thins towards the horizon (where it would alias) and is lit more towards the sun.
    fn cloud_sky(
        sun: [f32; 3],
        sun_rgb: [f32; 3],
        cover: f32,
        dxs: &[f32],
        dys: &[f32],
        dzs: &[f32],
        tan_el: &[f32],
        dens: &[f32],
        s0: &mut [f32],
        s1: &mut [f32],
        s2: &mut [f32],
    ) {
        let w = dxs.len();
        let (dys, dzs, tan_el, dens) = (&dys[..w], &dzs[..w], &tan_el[..w], &dens[..w]);
        let (s0, s1, s2) = (&mut s0[..w], &mut s1[..w], &mut s2[..w]);
        for x in 0..w {
            let te = tan_el[x];
            let dn = dens[x];
            let a = ((dn - (1.0 - cover)) * 5.0).clamp(0.0, 1.0) * (te * 6.0).min(1.0);
            let a = if te > 0.01 && cover > 0.0 { a } else { 0.0 };
            let cs = dxs[x] * sun[0] + dys[x] * sun[1] + dzs[x] * sun[2];
            let mut p = cs.max(0.0);
            p *= p;
            p *= p;
            p *= p;
            let lit = 0.62 + 0.25 * dn + 0.5 * p;
            let disk = cs > SUN_DISK_COS;
            let c0 = s0[x] + (lit * sun_rgb[0] - s0[x]) * a;
            let c1 = s1[x] + (lit * sun_rgb[1] - s1[x]) * a;
            let c2 = s2[x] + (lit * sun_rgb[2] - s2[x]) * a;
            s0[x] = if disk { SUN_DISK } else { c0 };
            s1[x] = if disk { SUN_DISK } else { c1 };
            s2[x] = if disk { SUN_DISK } else { c2 };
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
    /// (range, top). Out: colour and reflection with the sky reflected, whether the shore shows
    /// in the reflection instead (1 or 0), Fresnel weight after haze, reflected ray. (Every slice its own argument: the compiler then knows the outputs alias nothing.)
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
        walls: &mut [f32],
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
        let (wr, wt, walls) = (&wr[..n], &wt[..n], &mut walls[..n]);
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
            // The wall's colour, where it shows, is put in afterwards ([`water_samples`]).
            let refl = [sky(0), sky(1), sky(2)];
            walls[k] = if wall { 1.0 } else { 0.0 };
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

/// Makes sure the sample rows around image row `y` are shaded (sample rows are the even image
/// rows; row `y` needs `y` itself if even, else `y - 1` and `y + 1`); `fresh` says which slots
/// hold rows of this chunk.
#[inline(always)]
pub(crate) fn ensure_samples(ctx: &FrameCtx, y: usize, a: &mut RowSoa, fresh: &mut [bool; 2]) {
    let need: &[usize] = if y.is_multiple_of(2) { &[y, y] } else { &[y - 1, y + 1] };
    for &ys in need {
        let have = (0..2).any(|i| fresh[i] && a.samples[i].y == ys);
        if !have {
            // Replace the row that is not needed.
            let slot = (0..2).find(|&i| !fresh[i] || !need.contains(&a.samples[i].y)).unwrap_or(0);
            sample_row(ctx, ys, a, slot);
            fresh[slot] = true;
        }
    }
}

/// What a 16 x 16 px tile of the ray grid can show, from the grid's rays at its corners: every
/// ray of the tile is a positive blend of them, so its `tan` elevation lies below the largest
/// corner's where they all point down, above the smallest where they all point up, and its
/// azimuth between the corners'; the shore bins of that azimuth span bound the wall.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum TileKind {
    /// Water only (below the waterline of every bin it spans).
    Water,
    /// Sky only (above every top).
    Sky,
    /// Anything: per-pixel classification.
    Mixed,
}

/// The kind of every tile, row-major (`gh - 1` rows of `gw - 1`), into `out`.
pub(crate) fn tile_kinds(grid_world: &[[f32; 3]], gw: usize, shore: &ShoreColumns, out: &mut Vec<TileKind>) {
    out.clear();
    let gh = grid_world.len() / gw;
    // A margin for the rounding of the bilinear blend, and a bin either side.
    const MARGIN: f32 = 1e-3;
    let bins = SHORE_BINS as f32 / 4.0;
    for j in 0..gh.saturating_sub(1) {
        for c in 0..gw.saturating_sub(1) {
            let corners = [(j, c), (j, c + 1), (j + 1, c), (j + 1, c + 1)].map(|(r, k)| grid_world[r * gw + k]);
            let (mut down, mut up) = (true, true);
            let (mut te_max, mut te_min) = (f32::MIN, f32::MAX);
            let mut pa = [0.0f32; 4];
            for (d, p) in corners.iter().zip(pa.iter_mut()) {
                let te = d[2] / (d[0] * d[0] + d[1] * d[1]).sqrt().max(1e-20);
                down &= d[2] < 0.0;
                up &= d[2] > 0.0;
                te_max = te_max.max(te);
                te_min = te_min.min(te);
                *p = pseudo_angle(d[0], d[1]);
            }
            let (lo, hi) = pa.iter().fold((f32::MAX, f32::MIN), |(l, h), &p| (l.min(p), h.max(p)));
            // Across the 0/4 wrap: take the short way round.
            let (lo, hi) = if hi - lo > 2.0 {
                pa.iter()
                    .map(|&p| if p < 2.0 { p + 4.0 } else { p })
                    .fold((f32::MAX, f32::MIN), |(l, h), p| (l.min(p), h.max(p)))
            } else {
                (lo, hi)
            };
            let (b0, b1) = ((lo * bins) as i64 - 1, (hi * bins) as i64 + 1);
            let (mut lo_min, mut hi_max) = (f32::INFINITY, 0.0f32);
            let blocks = (SHORE_BINS / BLOCK) as i64;
            let (k0, k1) = (b0.div_euclid(BLOCK as i64), b1.div_euclid(BLOCK as i64));
            for k in k0..=k1.min(k0 + blocks - 1) {
                let [l, h] = shore.block_lohi[k.rem_euclid(blocks) as usize];
                lo_min = lo_min.min(l);
                hi_max = hi_max.max(h);
            }
            out.push(if down && te_max < lo_min - MARGIN {
                TileKind::Water
            } else if up && te_min > hi_max + MARGIN {
                TileKind::Sky
            } else {
                TileKind::Mixed
            });
        }
    }
}

/// The sky at samples `xs` of the sample rays into `a.sky` (planar): gradient, halo, clouds,
/// sun; `a.tan_el` gets their elevations.
#[inline(always)]
fn sky_samples(ctx: &FrameCtx, a: &mut RowSoa, xs: std::ops::Range<usize>) {
    let sky = &ctx.sky;
    let bg = ctx.background;
    let [dxs, dys, dzs] = &a.wd;
    let (dxs, dys, dzs) = (&dxs[xs.clone()], &dys[xs.clone()], &dzs[xs.clone()]);
    let [s0, s1, s2] = &mut a.sky;
    let (s0, s1, s2) = (&mut s0[xs.clone()], &mut s1[xs.clone()], &mut s2[xs.clone()]);
    let tan_el = &mut a.tan_el[xs.clone()];
    sky_row(ctx.simd, sky.sun, sky.sun_rgb, dxs, dys, dzs, tan_el, s0, s1, s2);
    let dens = &mut a.dens[xs.clone()];
    if bg.cover > 0.0 {
        let eye = [ctx.eye[0] as f32, ctx.eye[1] as f32];
        let idx = &mut a.cloud_idx[xs];
        cloud_texels(ctx.simd, dxs, dys, dzs, eye, 5.0 * sky.time, idx);
        for (d, &i) in dens.iter_mut().zip(idx.iter()) {
            *d = bg.clouds[i as usize & (TILE * TILE - 1)];
        }
    } else {
        dens.iter_mut().for_each(|d| *d = 0.0);
    }
    cloud_sky(ctx.simd, sky.sun, sky.sun_rgb, bg.cover, dxs, dys, dzs, tan_el, dens, s0, s1, s2);
}

/// Renders the background of row `y` into `rows`: its colour (planar) from the sample rows
/// around it, bilinear with weights 0 or 1/2; where objects may cover the row, also the rays
/// and the background's range at every pixel for their depth test. `fresh` tracks the sample
/// rows within a chunk ([`ensure_samples`]).
#[inline(always)]
pub(crate) fn render_row(ctx: &FrameCtx, y: usize, rows: &mut RowBuffers, fresh: &mut [bool; 2]) {
    let w = ctx.width;
    let a = &mut rows.soa;
    ensure_samples(ctx, y, a, fresh);
    let base = y - y % 2;
    let ia = if a.samples[0].y == base { 0 } else { 1 };
    let fy = if y % 2 == 1 { 0.5 } else { 0.0 };
    let (lo, hi) = (&a.samples[ia], &a.samples[1 - ia]);
    let n = w / 2 + 1;
    for (c, out) in rows.rgb.iter_mut().enumerate() {
        let (l, h) = (&lo.rgb[c][..n], &hi.rgb[c][..n]);
        let col = &mut a.wcol[c][..n];
        for k in 0..n {
            col[k] = l[k] + (h[k] - l[k]) * fy;
        }
        let out = &mut out[..w];
        for (k, pair) in out.chunks_exact_mut(2).enumerate() {
            pair[0] = col[k];
            pair[1] = 0.5 * (col[k] + col[k + 1]);
        }
        if w % 2 == 1 {
            out[w - 1] = col[w / 2];
        }
    }
    // The parts' span on this row, from the start of its grid cell.
    let yy = y as u32;
    let (lo, hi) = ctx
        .rects
        .iter()
        .filter(|r| !r.mirror && r.y0 <= yy && yy < r.y1)
        .fold((usize::MAX, 0), |(lo, hi), r| (lo.min(r.x0 as usize), hi.max(r.x1 as usize)));
    if lo >= hi {
        return;
    }
    let (lo, hi) = (lo - lo % GRID, hi.min(w));
    rays(ctx, y, 1, &mut a.d, lo, hi);
    // The water plane along the pixel's own ray (a crisp waterline on the buoys); the wall's
    // range or open sky from the sample row at or above.
    let ez = ctx.shore.eye_z;
    let s = &a.samples[ia];
    let (class, wall_t) = (&s.class[..n], &s.wall_t[..n]);
    for (x, (t, &dz)) in rows.depth[lo..hi].iter_mut().zip(&a.d[2][lo..hi]).enumerate() {
        let k = (lo + x) / 2;
        *t = match class[k] {
            SKY => f32::INFINITY,
            WALL => wall_t[k],
            _ => ez / (-dz).max(1e-4),
        };
    }
}
