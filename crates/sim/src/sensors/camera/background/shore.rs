//! The shoreline as the camera sees it: per pseudo-angle bin the wall's range, top and texture,
//! recomputed only when the camera moves, so a frame's samples classify and colour the shore by
//! one gather per bin; and the wall's texture (trees, buildings, sea wall) as a row kernel.

use super::index::floor_u22;
use super::textures::Background;
use crate::sensors::camera::light::HAZE;
use crate::sensors::geometry::ray_segment_2d;
use crate::sensors::scene::Shore;

/// Pseudo-angle bins of the shore over a full turn.
pub(super) const SHORE_BINS: usize = 8192;
/// Shore bins per block of [`ShoreColumns`]'s coarse bounds (divides [`SHORE_BINS`]).
pub(super) const BLOCK: usize = 32;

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
    pub(super) lohi: Vec<[f32; 2]>,
    /// The lowest `lo` and highest `hi` of each block of [`BLOCK`] bins: conservative bounds
    /// for a span of bins in two or three reads.
    pub(super) block_lohi: Vec<[f32; 2]>,
    /// Per bin what a water sample's reflection needs first: range and top (one gather).
    pub(super) reach: Vec<[f32; 2]>,
    /// Per bin the wall's mean colour, for the water samples whose reflection shows it.
    pub(super) mean: Vec<[f32; 3]>,
    /// Per bin what the wall's texture needs ([`wall_rows`]). One gather.
    pub(super) wall: Vec<WallBin>,
    /// Camera height, m (at least 5 cm).
    pub(super) eye_z: f32,
}

/// The shore in one bin as its wall's texture needs it.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct WallBin {
    /// Position along the shoreline, m.
    pub(super) arc: f32,
    /// Height of the top, m (at least 0.1).
    pub(super) top: f32,
    /// 0 trees, 1 building, 2 sea wall and scrub.
    pub(super) kind: f32,
    /// Haze transmittance of the column.
    pub(super) trans: f32,
    /// Colour before shading and haze.
    pub(super) base: [f32; 3],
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
pub(super) fn pseudo_angle(x: f32, y: f32) -> f32 {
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
fn hash2(a: i32, b: i32) -> u32 {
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

crate::sensors::camera::simd_kernel! {
    /// The wall's colour at heights `z` (m) on it, for the bins' textures gathered into planes:
    /// trees darker below the crowns, buildings with dark windows on a 2.3 x 3.1 m grid, sea
    /// walls and scrub; all with fine grain (a hash on 0.36 m cells), wet and shaded at the
    /// waterline, hazed with distance.
    pub(super) fn wall_rows(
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

/// Pseudo-angle (see [`pseudo_angle`]) as selects, so it vectorises.
#[inline(always)]
pub(super) fn pseudo_sel(dx: f32, dy: f32) -> f32 {
    let s = dx.abs() + dy.abs() + 1e-20;
    let q = dy / s;
    let right = if dy >= 0.0 { q } else { 4.0 + q };
    if dx >= 0.0 { right } else { 2.0 - q }
}
