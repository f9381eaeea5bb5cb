//! The row pass: the background shaded at every other pixel of every other row (the sample
//! rows), classified as sky, wall or water, and interpolated into each image row, with the rays
//! and the background's range at every pixel where the parts may cover it.

use super::index::floor_u22;
use super::shore::{SHORE_BINS, pseudo_sel, wall_rows};
use super::sky::sky_samples;
use super::tiles::TileKind;
use super::water::water_samples;
use crate::sensors::camera::objects::{MirrorScratch, RowBuffers};
use crate::sensors::camera::samples::{SKY, SampleRow, WALL, WATER};
use crate::sensors::camera::{FrameCtx, GRID};

/// Working arrays of the background's rows (structure of arrays, so the passes vectorise): the
/// sample rows and their scratch at `w / 2 + 1` samples.
#[derive(Default)]
pub(crate) struct RowSoa {
    /// The sample rows at and around this one: the even image rows.
    pub samples: [SampleRow; 2],
    /// Unit world ray of each sample.
    pub(super) wd: [Vec<f32>; 3],
    /// Elevation tangent, shore bin, cloud texel and density, sky colour of each sample.
    pub(super) tan_el: Vec<f32>,
    bin: Vec<u32>,
    pub(super) cloud_idx: Vec<u32>,
    pub(super) dens: Vec<f32>,
    pub(super) sky: [Vec<f32>; 3],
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
    pub(super) mirror: MirrorScratch,
    /// Water: the shore bin of each sample, slopes, footprint.
    pub(super) wbin: Vec<u32>,
    pub(super) slope: [Vec<f32>; 3],
    pub(super) fp2: Vec<f32>,
    /// Per wave tile: texel index, mip level, texel.
    pub(super) texel: [Vec<u32>; 2],
    pub(super) level: [Vec<u32>; 2],
    pub(super) q: [Vec<[i8; 2]>; 2],
    /// The shore in each sample's azimuth: range, top; whether its reflection shows it.
    pub(super) wshore: [Vec<f32>; 3],
    /// This row's colour at the sample columns.
    wcol: [Vec<f32>; 3],
}

impl RowSoa {
    /// Sized for rows `w` pixels wide.
    pub(crate) fn resize(&mut self, w: usize) {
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

/// Shades the background samples of image row `y` (see [`SampleRow`]) into slot `which`: the
/// water over the row unless it is all sky, the sky over the runs of tiles that are not all
/// water, the wall over the runs of mixed tiles, each kept where the sample shows it.
#[inline(always)]
fn sample_row(ctx: &FrameCtx, y: usize, a: &mut RowSoa, which: usize) {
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

/// Makes sure the sample rows around image row `y` are shaded (sample rows are the even image
/// rows; row `y` needs `y` itself if even, else `y - 1` and `y + 1`); `fresh` says which slots
/// hold rows of this chunk.
#[inline(always)]
fn ensure_samples(ctx: &FrameCtx, y: usize, a: &mut RowSoa, fresh: &mut [bool; 2]) {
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

/// Renders the background of row `y` into `rows`: its colour (planar) from the sample rows in
/// `a` around it, bilinear with weights 0 or 1/2; where objects may cover the row, also the
/// rays and the background's range at every pixel for their depth test. `fresh` tracks the
/// sample rows within a chunk ([`ensure_samples`]).
#[inline(always)]
pub(crate) fn render_row(ctx: &FrameCtx, y: usize, rows: &mut RowBuffers, a: &mut RowSoa, fresh: &mut [bool; 2]) {
    let w = ctx.width;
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
    rays(ctx, y, 1, &mut rows.d, lo, hi);
    // The water plane along the pixel's own ray (a crisp waterline on the buoys); the wall's
    // range or open sky from the sample row at or above.
    let ez = ctx.shore.eye_z;
    let s = &a.samples[ia];
    let (class, wall_t) = (&s.class[..n], &s.wall_t[..n]);
    for (x, (t, &dz)) in rows.depth[lo..hi].iter_mut().zip(&rows.d[2][lo..hi]).enumerate() {
        let k = (lo + x) / 2;
        *t = match class[k] {
            SKY => f32::INFINITY,
            WALL => wall_t[k],
            _ => ez / (-dz).max(1e-4),
        };
    }
}
