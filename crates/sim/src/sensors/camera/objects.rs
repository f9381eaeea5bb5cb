//! The course objects: each part is ray-cast only inside the screen rectangle that its
//! projected box covers, depth-tested against the background (water plane, shore) and the
//! other parts, and shaded.
//!
//! Rectangle: the 26 points of the part's box (corners, edge midpoints, face centres) projected
//! through the calibration *with* distortion, their bounding box grown by 2 px (barrel distortion
//! bows the edges between the points by well under a pixel). A part reaching behind the camera
//! gets the whole image. The part's mirror image in the water (`z -> -z`) gets a rectangle too:
//! there the reflected ray of the water pixel is cast from its ground point, and a hit replaces
//! the sky in the reflection, weighted by the water's Fresnel term.
//!
//! Shading (linear, a white surface facing the sun reads 1):
//! `L = albedo (E_sun max(n.s, 0) + E_sky (1 + n_z)/2 + E_water (1 - n_z)/2) + k_s E_sun (n.h)^64`
//! with `k_s = 0.3` for gloss paint; LED panels add `led_radiance * rgb * (0.5 + 0.5 n.v)` on their
//! lit (`+x`) face. Placard symbols are anti-aliased by their signed distance over the pixel's
//! footprint on the board: `coverage = clamp(1/2 - sd / footprint)`.

use super::FrameCtx;
use super::background::SampleRow;
use crate::sensors::geometry::{self, OriginCast, RayHit, Shape3};
use crate::sensors::scene::{Prim, Scene, Surface};
use robotx_calib::{CameraCalib, Iso3};
use robotx_msgs::Shape;

/// One row's working buffers.
#[derive(Default)]
pub(crate) struct RowBuffers {
    /// Linear RGB at the reference exposure, one plane per channel.
    pub rgb: [Vec<f32>; 3],
    /// Range to what the pixel shows, m.
    pub depth: Vec<f32>,
    /// The nearest part each pixel's ray meets (`u32::MAX`: none) and its range, before shading.
    hit_prim: Vec<u32>,
    ts: Vec<f64>,
    /// The background's working arrays.
    pub soa: super::background::RowSoa,
}

impl RowBuffers {
    pub(crate) fn resize(&mut self, w: usize) {
        for c in &mut self.rgb {
            c.resize(w, 0.0);
        }
        self.depth.resize(w, 0.0);
        self.hit_prim.resize(w, u32::MAX);
        self.ts.resize(w, 0.0);
        self.soa.resize(w);
    }
}

/// The screen rectangle of one part (or of its mirror image), pixel bounds `[x0, x1) x [y0, y1)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ObjectRect {
    pub prim: usize,
    pub x0: u32,
    pub x1: u32,
    pub y0: u32,
    pub y1: u32,
    /// The mirror image in the water.
    pub mirror: bool,
}

/// Centre, half sizes and yaw of a box holding the shape.
fn box_of(s: &Shape3) -> ([f64; 3], [f64; 3], f64) {
    match *s {
        Shape3::Sphere { centre, radius } => (centre, [radius; 3], 0.0),
        Shape3::Cylinder { base, radius, height } => {
            ([base[0], base[1], base[2] + 0.5 * height], [radius, radius, 0.5 * height], 0.0)
        }
        Shape3::Box { centre, half, yaw } => (centre, half, yaw),
    }
}

/// Nearest distance in front of the camera a part may be drawn at, m.
const NEAR_M: f64 = 0.05;

/// Screen rectangles of every part of `scene` and of its reflection, into `out`.
pub(crate) fn object_rects(
    calib: &CameraCalib,
    world_from_optical: &Iso3,
    scene: &Scene,
    reflections: bool,
    out: &mut Vec<ObjectRect>,
) {
    out.clear();
    let (w, h) = (calib.width as f64, calib.height as f64);
    for (i, p) in scene.prims.iter().enumerate() {
        let (c, half, yaw) = box_of(&p.shape);
        let (s, co) = yaw.sin_cos();
        for mirror in [false, true] {
            if mirror && (!reflections || p.shape.z_range().1 <= 0.0) {
                continue;
            }
            let (mut u0, mut v0, mut u1, mut v1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
            let mut behind = 0;
            let mut total = 0;
            let mut pts = [[0.0f64; 3]; 26];
            for a in -1..=1 {
                for b in -1..=1 {
                    for e in -1..=1 {
                        if a == 0 && b == 0 && e == 0 {
                            continue;
                        }
                        let l = [a as f64 * half[0], b as f64 * half[1], e as f64 * half[2]];
                        let mut q = [c[0] + co * l[0] - s * l[1], c[1] + s * l[0] + co * l[1], c[2] + l[2]];
                        if mirror {
                            q[2] = -q[2].max(0.0);
                        }
                        let o = world_from_optical.apply_inverse(q);
                        pts[total] = o;
                        total += 1;
                        if o[2] <= NEAR_M {
                            behind += 1;
                            continue;
                        }
                        if let Some(px) = calib.project_optical(o) {
                            u0 = u0.min(px[0]);
                            u1 = u1.max(px[0]);
                            v0 = v0.min(px[1]);
                            v1 = v1.max(px[1]);
                        }
                    }
                }
            }
            if behind == total {
                continue;
            }
            let (x0, x1, y0, y1) = if behind > 0 {
                partly_behind(calib, &pts[..total]).unwrap_or((0.0, w, 0.0, h))
            } else {
                const MARGIN: f64 = 2.0;
                (
                    (u0 - MARGIN).floor().clamp(0.0, w),
                    (u1 + MARGIN + 1.0).ceil().clamp(0.0, w),
                    (v0 - MARGIN).floor().clamp(0.0, h),
                    (v1 + MARGIN + 1.0).ceil().clamp(0.0, h),
                )
            };
            if x1 > x0 && y1 > y0 {
                out.push(ObjectRect { prim: i, x0: x0 as u32, x1: x1 as u32, y0: y0 as u32, y1: y1 as u32, mirror });
            }
        }
    }
}

/// The pixel rectangle of a part reaching behind the camera, from the 26 points of its box in
/// the optical frame: in normalised coordinates, the box of the points in front and of every
/// segment between a point behind and one in front cut at the near plane (the projection of the
/// part's front, a convex set, lies inside), clamped to the image's extent there, then distorted
/// along its outline. `None` (take the whole image) where that fails.
fn partly_behind(calib: &CameraCalib, pts: &[[f64; 3]]) -> Option<(f64, f64, f64, f64)> {
    let (w, h) = (calib.width as f64, calib.height as f64);
    let (mut a0, mut b0, mut a1, mut b1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    let mut add = |p: [f64; 3]| {
        let (a, b) = (p[0] / p[2], p[1] / p[2]);
        (a0, a1, b0, b1) = (a0.min(a), a1.max(a), b0.min(b), b1.max(b));
    };
    for f in pts.iter().filter(|p| p[2] > NEAR_M) {
        add(*f);
        for b in pts.iter().filter(|p| p[2] <= NEAR_M) {
            let k = (NEAR_M - b[2]) / (f[2] - b[2]);
            add([b[0] + k * (f[0] - b[0]), b[1] + k * (f[1] - b[1]), NEAR_M]);
        }
    }
    // The image's extent in normalised coordinates, from rays along its border.
    let (mut e0, mut f0, mut e1, mut f1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for i in 0..=16 {
        let t = i as f64 / 16.0;
        for (u, v) in [(t * w, 0.0), (t * w, h), (0.0, t * h), (w, t * h)] {
            let r = calib.ray_optical(u, v);
            (e0, e1, f0, f1) = (e0.min(r[0]), e1.max(r[0]), f0.min(r[1]), f1.max(r[1]));
        }
    }
    let (a0, a1, b0, b1) = (a0.max(e0), a1.min(e1), b0.max(f0), b1.min(f1));
    if !(a0 <= a1 && b0 <= b1) {
        return Some((0.0, 0.0, 0.0, 0.0));
    }
    let (mut u0, mut v0, mut u1, mut v1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for i in 0..=16 {
        let t = i as f64 / 16.0;
        let (a, b) = (a0 + t * (a1 - a0), b0 + t * (b1 - b0));
        for (x, y) in [(a, b0), (a, b1), (a0, b), (a1, b)] {
            let px = calib.project_optical([x, y, 1.0])?;
            (u0, u1, v0, v1) = (u0.min(px[0]), u1.max(px[0]), v0.min(px[1]), v1.max(px[1]));
        }
    }
    // Wide margin: the outline is sampled, and the distortion bows it in between.
    const MARGIN: f64 = 4.0;
    Some((
        (u0 - MARGIN).floor().clamp(0.0, w),
        (u1 + MARGIN + 1.0).ceil().clamp(0.0, w),
        (v0 - MARGIN).floor().clamp(0.0, h),
        (v1 + MARGIN + 1.0).ceil().clamp(0.0, h),
    ))
}

/// Draws the parts over the background of row `y`: the nearest hit of each pixel's ray among
/// the parts whose rectangles cover it (depth-tested against the background), then one shading
/// per pixel, so parts hidden behind others cost a cast but no shading.
#[inline(always)]
pub(crate) fn render_row(ctx: &FrameCtx, y: usize, rows: &mut RowBuffers) {
    let yy = y as u32;
    let (mut lo, mut hi) = (usize::MAX, 0);
    for r in ctx.rects.iter().filter(|r| !r.mirror && r.y0 <= yy && yy < r.y1) {
        let (x0, x1) = (r.x0 as usize, r.x1 as usize);
        if lo == usize::MAX {
            rows.hit_prim[x0..x1].iter_mut().for_each(|p| *p = u32::MAX);
            (lo, hi) = (x0, x1);
        } else {
            // Clear what the union of spans gains.
            if x0 < lo {
                rows.hit_prim[x0..lo].iter_mut().for_each(|p| *p = u32::MAX);
            }
            if x1 > hi {
                rows.hit_prim[hi.max(x0)..x1].iter_mut().for_each(|p| *p = u32::MAX);
            }
            if x0 > hi {
                rows.hit_prim[hi..x0].iter_mut().for_each(|p| *p = u32::MAX);
            }
            (lo, hi) = (lo.min(x0), hi.max(x1));
        }
        let [dx, dy, dz] = &rows.soa.d;
        cast_span(
            ctx.simd,
            &ctx.casts[r.prim],
            r.prim as u32,
            &dx[x0..x1],
            &dy[x0..x1],
            &dz[x0..x1],
            &mut rows.depth[x0..x1],
            &mut rows.ts[x0..x1],
            &mut rows.hit_prim[x0..x1],
        );
    }
    if lo == usize::MAX {
        return;
    }
    let hz = super::background::haze_rgb();
    for x in lo..hi {
        let p = rows.hit_prim[x];
        if p == u32::MAX {
            continue;
        }
        let soa = &rows.soa;
        // Unit already (normalised in f32).
        let d = [soa.d[0][x] as f64, soa.d[1][x] as f64, soa.d[2][x] as f64];
        let hit = ctx.casts[p as usize].hit_at(d, rows.ts[x]);
        let c = shade(ctx, &ctx.scene.prims[p as usize], &hit, d);
        let tr = ctx.background.haze_t(hit.t as f32);
        for k in 0..3 {
            rows.rgb[k][x] = c[k] * tr + hz[k] * (1.0 - tr);
        }
    }
}

super::simd_kernel! {
    /// Casts the rays `(dx, dy, dz)` of a span (unit, f32) at one part, `cast`, numbered `id`:
    /// where it is hit nearer than `depth`, its range goes into `depth` and `ts` and `id` into
    /// `prim`. One shape per call, so the loop is free of branches and vectorises.
    fn cast_span(
        cast: &OriginCast,
        id: u32,
        dx: &[f32],
        dy: &[f32],
        dz: &[f32],
        depth: &mut [f32],
        ts: &mut [f64],
        prim: &mut [u32],
    ) {
        #[inline(always)]
        fn each(
            dx: &[f32],
            dy: &[f32],
            dz: &[f32],
            depth: &mut [f32],
            ts: &mut [f64],
            prim: &mut [u32],
            id: u32,
            t_of: impl Fn([f64; 3], f64) -> f64,
        ) {
            let n = dx.len();
            let (dy, dz, depth, ts, prim) = (&dy[..n], &dz[..n], &mut depth[..n], &mut ts[..n], &mut prim[..n]);
            for x in 0..n {
                let d = [dx[x] as f64, dy[x] as f64, dz[x] as f64];
                let far = depth[x] as f64;
                let t = t_of(d, far);
                let hit = t < far;
                depth[x] = if hit { t as f32 } else { depth[x] };
                ts[x] = if hit { t } else { ts[x] };
                prim[x] = if hit { id } else { prim[x] };
            }
        }
        match *cast {
            OriginCast::Sphere { oc, c, .. } => {
                each(dx, dy, dz, depth, ts, prim, id, |d, far| geometry::sphere_t(oc, c, d, NEAR_M, far))
            }
            OriginCast::Cylinder { ob, c, r, h } => {
                each(dx, dy, dz, depth, ts, prim, id, |d, far| geometry::cylinder_t(ob, c, r, h, d, NEAR_M, far))
            }
            OriginCast::Box { lo, sc, half } => {
                each(dx, dy, dz, depth, ts, prim, id, |d, far| geometry::box_t(lo, sc, half, d, NEAR_M, far))
            }
        }
    }
}

/// Mirrors the parts in the water samples of sample row `y` (which stands for image rows
/// `y - 1 ..= y + 1`): each sample's reflected ray is cast from its ground point at the parts'
/// mirror rectangles, and the nearest hit replaces the sky or shore in its reflection, weighted
/// by the water's Fresnel term. At the samples' resolution, as the water's shading is.
pub(crate) fn reflect_samples(ctx: &FrameCtx, y: usize, row: &mut SampleRow, refl_t: &mut Vec<f32>) {
    let yy = y as u32;
    let n = row.t.len();
    let mut fresh = true;
    for r in ctx.rects.iter().filter(|r| r.mirror && r.y0 <= yy + 1 && yy < r.y1 + 1) {
        if fresh {
            refl_t.clear();
            refl_t.resize(n, f32::INFINITY);
            fresh = false;
        }
        let prim = &ctx.scene.prims[r.prim];
        let (k0, k1) = ((r.x0 / 2) as usize, ((r.x1 as usize).div_ceil(2) + 1).min(n));
        for (k, t_near) in refl_t.iter_mut().enumerate().take(k1).skip(k0) {
            let g = [row.g[0][k] as f64, row.g[1][k] as f64, 0.0];
            let d = unit64([row.r[0][k], row.r[1][k], row.r[2][k]]);
            if let Some(hit) = prim.intersect(g, d, 0.01, *t_near as f64) {
                let c = shade(ctx, prim, &hit, d);
                let f = row.fres[k];
                for ((rgb, refl), c) in row.rgb.iter_mut().zip(row.refl.iter_mut()).zip(c) {
                    rgb[k] += f * (c - refl[k]);
                    refl[k] = c;
                }
                *t_near = hit.t as f32;
            }
        }
    }
}

#[inline]
fn unit64(d: [f32; 3]) -> [f64; 3] {
    let v = [d[0] as f64, d[1] as f64, d[2] as f64];
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    [v[0] / n, v[1] / n, v[2] / n]
}

/// Radiance of a part at `hit` seen along `d` (unit, world).
fn shade(ctx: &FrameCtx, prim: &Prim, hit: &RayHit, d: [f64; 3]) -> [f32; 3] {
    let sky = &ctx.sky;
    let n = [hit.normal[0] as f32, hit.normal[1] as f32, hit.normal[2] as f32];
    let v = [-d[0] as f32, -d[1] as f32, -d[2] as f32];
    let s = sky.sun;
    let ns = n[0] * s[0] + n[1] * s[1] + n[2] * s[2];
    let nv = (n[0] * v[0] + n[1] * v[1] + n[2] * v[2]).max(0.0);
    let mut albedo = prim.rgb;
    let mut emit = [0.0f32; 3];
    let mut gloss = 0.3f32;
    match prim.surface {
        Surface::Paint => {}
        Surface::Placard { symbol, symbol_rgb, circle_radius_m, cross_bar_m, triangle_side_m } => {
            gloss = 0.05; // matte board
            if let Shape3::Box { half, .. } = prim.shape
                && hit.local[0] <= -half[0] + 1e-6
            {
                // Seen from -x: the board's +y is on the viewer's left.
                let (u, w) = (-hit.local[1] as f32, hit.local[2] as f32);
                let sd = match symbol {
                    Shape::Circle => (u * u + w * w).sqrt() - circle_radius_m,
                    Shape::Cross => {
                        let [l, b] = cross_bar_m;
                        sd_box(u, w, 0.5 * l, 0.5 * b).min(sd_box(u, w, 0.5 * b, 0.5 * l))
                    }
                    Shape::Triangle => {
                        // Apex up, centroid at the board's centre: h = a sqrt(3) / 2.
                        let hgt = triangle_side_m * 0.866_025_4;
                        let bottom = -hgt / 3.0 - w;
                        let side = 0.866_025_4 * u.abs() + 0.5 * w - hgt / 3.0;
                        bottom.max(side)
                    }
                    Shape::Unknown => f32::INFINITY,
                };
                // Footprint of the pixel on the board, m.
                let fp = (hit.t as f32 / ctx.calib.fx as f32) / nv.max(0.2);
                let cover = (0.5 - sd / fp).clamp(0.0, 1.0);
                albedo = std::array::from_fn(|k| albedo[k] + (symbol_rgb[k] - albedo[k]) * cover);
            }
        }
        Surface::Led { lit, .. } => {
            gloss = 0.5;
            if let (Shape3::Box { half, .. }, Some(rgb)) = (prim.shape, lit)
                && hit.local[0] >= half[0] - 1e-6
            {
                let k = ctx.led_radiance * (0.5 + 0.5 * nv);
                emit = rgb.map(|c| c * k);
            }
        }
    }
    let up = 0.5 + 0.5 * n[2];
    let sun_k = ns.max(0.0);
    let mut spec = 0.0;
    if ns > 0.0 {
        let h = [s[0] + v[0], s[1] + v[1], s[2] + v[2]];
        let hl = (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]).sqrt().max(1e-6);
        let nh = ((n[0] * h[0] + n[1] * h[1] + n[2] * h[2]) / hl).max(0.0);
        let mut p = nh;
        for _ in 0..6 {
            p *= p; // nh^64
        }
        spec = gloss * p;
    }
    std::array::from_fn(|k| {
        albedo[k] * (sky.sun_rgb[k] * sun_k + sky.sky_ambient[k] * up + sky.water_ambient[k] * (1.0 - up))
            + spec * sky.sun_rgb[k]
            + emit[k]
    })
}

/// Signed distance from `(u, v)` to a centred box of half sizes `(a, b)`.
#[inline]
fn sd_box(u: f32, v: f32, a: f32, b: f32) -> f32 {
    let (qx, qy) = (u.abs() - a, v.abs() - b);
    let outside = (qx.max(0.0).powi(2) + qy.max(0.0).powi(2)).sqrt();
    outside + qx.max(qy).min(0.0)
}
