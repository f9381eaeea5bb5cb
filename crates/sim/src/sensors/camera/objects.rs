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
use super::light::HAZE;
use super::samples::SampleRow;
use crate::sensors::geometry::{self, OriginCast, Shape3};
use crate::sensors::scene::{Prim, Scene, Surface};
use robotx_calib::{CameraCalib, Iso3};
use robotx_msgs::Shape;

/// One row's working buffers: the background is drawn into them, then the parts over it.
#[derive(Default)]
pub(crate) struct RowBuffers {
    /// Linear RGB at the reference exposure, one plane per channel.
    pub rgb: [Vec<f32>; 3],
    /// Range to what the pixel shows, m.
    pub depth: Vec<f32>,
    /// Unit world ray of every pixel (where the parts' rectangles cover the row).
    pub d: [Vec<f32>; 3],
    /// The nearest part each pixel's ray meets (`u32::MAX`: none).
    hit_prim: Vec<u32>,
    /// The hit's outward normal (world) and point in the part's frame.
    n: [Vec<f32>; 3],
    l: [Vec<f32>; 3],
    /// The hits' surfaces.
    materials: Materials,
}

impl RowBuffers {
    /// The part each pixel of the row's part span shows (`u32::MAX`: none).
    pub(crate) fn hit_prim(&self) -> &[u32] {
        &self.hit_prim
    }

    /// [`RowBuffers::hit_prim`] beside the colour planes, to change them where parts show.
    pub(crate) fn hits_and_rgb(&mut self) -> (&[u32], &mut [Vec<f32>; 3]) {
        (&self.hit_prim, &mut self.rgb)
    }

    pub(crate) fn resize(&mut self, w: usize) {
        for c in &mut self.rgb {
            c.resize(w, 0.0);
        }
        self.depth.resize(w, 0.0);
        self.hit_prim.resize(w, u32::MAX);
        for v in self.d.iter_mut().chain(self.n.iter_mut()).chain(self.l.iter_mut()) {
            v.resize(w, 0.0);
        }
        self.materials.resize(w);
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
/// Returns the span of pixels the parts' rectangles cover on the row (empty: none), where
/// [`RowBuffers::hit_prim`] says which part each pixel shows.
#[inline(always)]
pub(crate) fn render_row(ctx: &FrameCtx, y: usize, rows: &mut RowBuffers) -> std::ops::Range<usize> {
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
        let [dx, dy, dz] = &rows.d;
        let [n0, n1, n2] = &mut rows.n;
        let [l0, l1, l2] = &mut rows.l;
        let out = SpanHits {
            depth: &mut rows.depth[x0..x1],
            prim: &mut rows.hit_prim[x0..x1],
            n: [&mut n0[x0..x1], &mut n1[x0..x1], &mut n2[x0..x1]],
            l: [&mut l0[x0..x1], &mut l1[x0..x1], &mut l2[x0..x1]],
        };
        cast_span(ctx.simd, &ctx.casts[r.prim], r.prim as u32, &dx[x0..x1], &dy[x0..x1], &dz[x0..x1], out);
    }
    if lo == usize::MAX {
        return 0..0;
    }
    let span = lo..hi;
    let hits = HitView { prim: &rows.hit_prim, t: &rows.depth, n: rows.n.each_ref(), l: rows.l.each_ref() };
    let [c0, c1, c2] = &mut rows.rgb;
    shade_span(ctx, span.clone(), hits, rows.d.each_ref(), &mut rows.materials, [c0, c1, c2]);
    span
}

/// Where the rays of a span met their nearest part: which (`u32::MAX`: none), range, outward
/// normal (world) and point in the part's frame.
struct HitView<'a> {
    prim: &'a [u32],
    t: &'a [f32],
    n: [&'a Vec<f32>; 3],
    l: [&'a Vec<f32>; 3],
}

/// The surfaces of a span's hits, planar.
#[derive(Default)]
pub(crate) struct Materials {
    albedo: [Vec<f32>; 3],
    gloss: Vec<f32>,
    emit: [Vec<f32>; 3],
}

impl Materials {
    fn resize(&mut self, n: usize) {
        for v in self.albedo.iter_mut().chain(self.emit.iter_mut()) {
            v.resize(n, 0.0);
        }
        self.gloss.resize(n, 0.0);
    }
}

/// Shades the hits of `span` (rays `d`, unit) into `out` where a part shows: each hit's surface
/// (paint is a copy; placards and LED panels are worked out), then the light in a vector pass.
fn shade_span(
    ctx: &FrameCtx,
    span: std::ops::Range<usize>,
    hits: HitView,
    d: [&Vec<f32>; 3],
    mat: &mut Materials,
    out: [&mut Vec<f32>; 3],
) {
    for x in span.clone() {
        let p = hits.prim[x];
        if p == u32::MAX {
            continue;
        }
        let prim = &ctx.scene.prims[p as usize];
        let m = if let Surface::Paint = prim.surface {
            Material { albedo: prim.rgb, gloss: PAINT_GLOSS, emit: [0.0; 3] }
        } else {
            let at = |v: [&Vec<f32>; 3]| [v[0][x], v[1][x], v[2][x]];
            surface(ctx, prim, hits.t[x], at(hits.n), at(hits.l), at(d))
        };
        for k in 0..3 {
            mat.albedo[k][x] = m.albedo[k];
            mat.emit[k][x] = m.emit[k];
        }
        mat.gloss[x] = m.gloss;
    }
    let s = span;
    fn part(v: [&Vec<f32>; 3], s: std::ops::Range<usize>) -> [&[f32]; 3] {
        [&v[0][s.clone()], &v[1][s.clone()], &v[2][s]]
    }
    let [c0, c1, c2] = out;
    light_span(
        ctx.simd,
        &Light::new(ctx),
        &hits.prim[s.clone()],
        &hits.t[s.clone()],
        part(d, s.clone()),
        part(hits.n, s.clone()),
        part(mat.albedo.each_ref(), s.clone()),
        &mat.gloss[s.clone()],
        part(mat.emit.each_ref(), s.clone()),
        [&mut c0[s.clone()], &mut c1[s.clone()], &mut c2[s.clone()]],
    );
}

/// The light of one frame as the parts' shading needs it, by value.
#[derive(Clone, Copy)]
struct Light {
    sun: [f32; 3],
    sun_rgb: [f32; 3],
    sky_ambient: [f32; 3],
    water_ambient: [f32; 3],
    haze: [f32; 3],
    haze_k: f32,
}

impl Light {
    fn new(ctx: &FrameCtx) -> Self {
        let sky = &ctx.sky;
        Self {
            sun: sky.sun,
            sun_rgb: sky.sun_rgb,
            sky_ambient: sky.sky_ambient,
            water_ambient: sky.water_ambient,
            haze: HAZE,
            haze_k: sky.haze_k,
        }
    }

    /// Radiance after haze of a surface `m` at range `t` with outward normal `n`, seen along `d`
    /// (see the module doc). Free of branches and calls, so a loop of it vectorises.
    #[inline(always)]
    fn radiance(&self, t: f32, n: [f32; 3], d: [f32; 3], m: &Material) -> [f32; 3] {
        let (s, v) = (self.sun, [-d[0], -d[1], -d[2]]);
        let ns = n[0] * s[0] + n[1] * s[1] + n[2] * s[2];
        let up = 0.5 + 0.5 * n[2];
        let sun_k = ns.max(0.0);
        let h = [s[0] + v[0], s[1] + v[1], s[2] + v[2]];
        let hl = (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]).sqrt().max(1e-6);
        let nh = ((n[0] * h[0] + n[1] * h[1] + n[2] * h[2]) / hl).max(0.0);
        let mut p = nh;
        for _ in 0..6 {
            p *= p; // nh^64
        }
        let spec = if ns > 0.0 { m.gloss * p } else { 0.0 };
        let x = self.haze_k * t;
        let tr = 1.0 / (1.0 + x + 0.5 * x * x);
        std::array::from_fn(|k| {
            let c = m.albedo[k]
                * (self.sun_rgb[k] * sun_k + self.sky_ambient[k] * up + self.water_ambient[k] * (1.0 - up))
                + spec * self.sun_rgb[k]
                + m.emit[k];
            c * tr + self.haze[k] * (1.0 - tr)
        })
    }
}

super::simd_kernel! {
    /// The parts' light over a span: where `prim` names a part, `rgb` becomes [`Light::radiance`]
    /// of the pixel's hit (range `t`, normal `n`, ray `d`) and surface (`albedo`, `gloss`, `emit`).
    fn light_span(
        light: &Light,
        prim: &[u32],
        t: &[f32],
        d: [&[f32]; 3],
        n: [&[f32]; 3],
        albedo: [&[f32]; 3],
        gloss: &[f32],
        emit: [&[f32]; 3],
        rgb: [&mut [f32]; 3],
    ) {
        let len = prim.len();
        let (t, gloss) = (&t[..len], &gloss[..len]);
        let [d0, d1, d2] = d.map(|v| &v[..len]);
        let [n0, n1, n2] = n.map(|v| &v[..len]);
        let [a0, a1, a2] = albedo.map(|v| &v[..len]);
        let [e0, e1, e2] = emit.map(|v| &v[..len]);
        let [c0, c1, c2] = rgb;
        let (c0, c1, c2) = (&mut c0[..len], &mut c1[..len], &mut c2[..len]);
        let light = *light;
        for x in 0..len {
            let m = Material { albedo: [a0[x], a1[x], a2[x]], gloss: gloss[x], emit: [e0[x], e1[x], e2[x]] };
            let c = light.radiance(t[x], [n0[x], n1[x], n2[x]], [d0[x], d1[x], d2[x]], &m);
            let hit = prim[x] != u32::MAX;
            c0[x] = if hit { c[0] } else { c0[x] };
            c1[x] = if hit { c[1] } else { c1[x] };
            c2[x] = if hit { c[2] } else { c2[x] };
        }
    }
}

/// Where a span's rays meet their nearest part: range (f32 is plenty for the shading), index, and the hit's outward normal
/// (world) and point in the part's frame, for the shading.
pub(crate) struct SpanHits<'a> {
    pub depth: &'a mut [f32],
    pub prim: &'a mut [u32],
    pub n: [&'a mut [f32]; 3],
    pub l: [&'a mut [f32]; 3],
}

impl SpanHits<'_> {
    /// The first `n` of every plane, so a loop over `0..n` sees one length and no bounds checks.
    #[inline(always)]
    fn trim(self, n: usize) -> Self {
        let SpanHits { depth, prim, n: [n0, n1, n2], l: [l0, l1, l2] } = self;
        SpanHits {
            depth: &mut depth[..n],
            prim: &mut prim[..n],
            n: [&mut n0[..n], &mut n1[..n], &mut n2[..n]],
            l: [&mut l0[..n], &mut l1[..n], &mut l2[..n]],
        }
    }

    /// Keeps part `id`'s hit `(t, normal, local)` at `k` where it is nearer than `depth` (in
    /// selects, so the caller's loop vectorises).
    #[inline(always)]
    fn keep(&mut self, k: usize, id: u32, (t, nv, lv): (f64, [f64; 3], [f64; 3])) {
        let hit = t < self.depth[k] as f64;
        self.depth[k] = if hit { t as f32 } else { self.depth[k] };
        self.prim[k] = if hit { id } else { self.prim[k] };
        for c in 0..3 {
            self.n[c][k] = if hit { nv[c] as f32 } else { self.n[c][k] };
            self.l[c][k] = if hit { lv[c] as f32 } else { self.l[c][k] };
        }
    }
}

super::simd_kernel! {
    /// Casts the rays `(dx, dy, dz)` of a span (unit, f32) at one part, `cast`, numbered `id`:
    /// where it is hit nearer than `depth`, the hit goes into `out` (the same arithmetic as
    /// [`OriginCast::hit`]). One shape per call, so the loop is free of branches and vectorises.
    fn cast_span(cast: &OriginCast, id: u32, dx: &[f32], dy: &[f32], dz: &[f32], out: SpanHits) {
        #[inline(always)]
        fn each(
            dx: &[f32],
            dy: &[f32],
            dz: &[f32],
            out: SpanHits,
            id: u32,
            shape: impl SpanCast,
        ) {
            let n = dx.len();
            let (dy, dz, mut out) = (&dy[..n], &dz[..n], out.trim(n));
            for x in 0..n {
                let d = [dx[x] as f64, dy[x] as f64, dz[x] as f64];
                let far = out.depth[x] as f64;
                out.keep(x, id, shape.hit(d, NEAR_M, far));
            }
        }
        match *cast {
            OriginCast::Sphere { oc, c, r } => each(dx, dy, dz, out, id, SphereSpan { oc, c, r }),
            OriginCast::Cylinder { ob, c, r, h } => each(dx, dy, dz, out, id, CylinderSpan { ob, c, r, h }),
            OriginCast::Box { lo, sc, half } => each(dx, dy, dz, out, id, BoxSpan { lo, sc, half }),
        }
    }
}

/// One shape's ray test for [`cast_span`]: range, normal, local point (a trait rather than a
/// closure so it inlines into the vector loop).
trait SpanCast {
    fn hit(&self, d: [f64; 3], t_min: f64, far: f64) -> (f64, [f64; 3], [f64; 3]);
}

struct SphereSpan {
    oc: [f64; 3],
    c: f64,
    r: f64,
}

impl SpanCast for SphereSpan {
    #[inline(always)]
    fn hit(&self, d: [f64; 3], t_min: f64, far: f64) -> (f64, [f64; 3], [f64; 3]) {
        let Self { oc, c, r } = *self;
        let t = geometry::sphere_t(oc, c, d, t_min, far);
        let l = [oc[0] + t * d[0], oc[1] + t * d[1], oc[2] + t * d[2]];
        let inv = 1.0 / r;
        (t, [l[0] * inv, l[1] * inv, l[2] * inv], l)
    }
}

struct CylinderSpan {
    ob: [f64; 3],
    c: f64,
    r: f64,
    h: f64,
}

impl SpanCast for CylinderSpan {
    #[inline(always)]
    fn hit(&self, d: [f64; 3], t_min: f64, far: f64) -> (f64, [f64; 3], [f64; 3]) {
        let Self { ob, c, r, h } = *self;
        let (t, end) = geometry::cylinder_hit(ob, c, r, h, d, t_min, far);
        let (lx, ly) = (ob[0] + t * d[0], ob[1] + t * d[1]);
        let (zc, nz) = if d[2] < 0.0 { (h, 1.0) } else { (0.0, -1.0) };
        let inv = 1.0 / r;
        let n = if end { [0.0, 0.0, nz] } else { [lx * inv, ly * inv, 0.0] };
        (t, n, [lx, ly, if end { zc } else { ob[2] + t * d[2] }])
    }
}

struct BoxSpan {
    lo: [f64; 3],
    sc: (f64, f64),
    half: [f64; 3],
}

impl SpanCast for BoxSpan {
    #[inline(always)]
    fn hit(&self, d: [f64; 3], t_min: f64, far: f64) -> (f64, [f64; 3], [f64; 3]) {
        let Self { lo, sc, half } = *self;
        let t = geometry::box_t(lo, sc, half, d, t_min, far);
        let (s, c) = sc;
        let ld = [c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]];
        let l = [lo[0] + t * ld[0], lo[1] + t * ld[1], lo[2] + t * ld[2]];
        // The face as `OriginCast::hit_at` picks it, in selects.
        let g = [l[0].abs() - half[0], l[1].abs() - half[1], l[2].abs() - half[2]];
        let a0 = g[0] >= g[1] && g[0] >= g[2];
        let a1 = !a0 && g[1] >= g[2];
        let a2 = !a0 && !a1;
        let sg = |v: f64| if v < 0.0 { -1.0 } else { 1.0 };
        let ln = [if a0 { sg(l[0]) } else { 0.0 }, if a1 { sg(l[1]) } else { 0.0 }, if a2 { sg(l[2]) } else { 0.0 }];
        let l = [
            if a0 { ln[0] * half[0] } else { l[0] },
            if a1 { ln[1] * half[1] } else { l[1] },
            if a2 { ln[2] * half[2] } else { l[2] },
        ];
        (t, [c * ln[0] - s * ln[1], s * ln[0] + c * ln[1], ln[2]], l)
    }
}

/// Mirrors the parts in the water samples of sample row `y` (which stands for image rows
/// `y - 1 ..= y + 1`): each sample's reflected ray is cast from its ground point at the parts'
/// mirror rectangles, and the nearest hit replaces the sky or shore in its reflection, weighted
/// by the water's Fresnel term. At the samples' resolution, as the water's shading is; casts and
/// light in vector passes, as for the parts themselves.
pub(crate) fn reflect_samples(ctx: &FrameCtx, y: usize, row: &mut SampleRow, m: &mut MirrorScratch) {
    let yy = y as u32;
    let n = row.t.len();
    let (mut lo, mut hi) = (usize::MAX, 0);
    for r in ctx.rects.iter().filter(|r| r.mirror && r.y0 <= yy + 1 && yy < r.y1 + 1) {
        let (k0, k1) = ((r.x0 / 2) as usize, ((r.x1 as usize).div_ceil(2) + 1).min(n));
        if k0 >= k1 {
            continue;
        }
        if lo == usize::MAX {
            m.resize(n);
            m.clear(k0..k1);
            (lo, hi) = (k0, k1);
        } else {
            // Clear what the union of spans gains.
            m.clear(k0.min(lo)..lo);
            m.clear(hi..k1.max(hi));
            (lo, hi) = (lo.min(k0), hi.max(k1));
        }
        let prim = &ctx.scene.prims[r.prim];
        let [gx, gy] = &row.g;
        let [rx, ry, rz] = &row.r;
        let [n0, n1, n2] = &mut m.n;
        let [l0, l1, l2] = &mut m.l;
        let out = SpanHits {
            depth: &mut m.t[k0..k1],
            prim: &mut m.prim[k0..k1],
            n: [&mut n0[k0..k1], &mut n1[k0..k1], &mut n2[k0..k1]],
            l: [&mut l0[k0..k1], &mut l1[k0..k1], &mut l2[k0..k1]],
        };
        let rays = [&rx[k0..k1], &ry[k0..k1], &rz[k0..k1]];
        mirror_span(ctx.simd, &prim.shape, prim.yaw_sc, r.prim as u32, &gx[k0..k1], &gy[k0..k1], rays, out);
    }
    if lo == usize::MAX {
        return;
    }
    let span = lo..hi;
    {
        let [rx, ry, rz] = &row.r;
        let [dx, dy, dz] = &mut m.d;
        for k in span.clone() {
            let inv = 1.0 / (rx[k] * rx[k] + ry[k] * ry[k] + rz[k] * rz[k]).sqrt();
            (dx[k], dy[k], dz[k]) = (rx[k] * inv, ry[k] * inv, rz[k] * inv);
        }
    }
    let hits = HitView { prim: &m.prim, t: &m.t, n: m.n.each_ref(), l: m.l.each_ref() };
    let [c0, c1, c2] = &mut m.c;
    shade_span(ctx, span.clone(), hits, m.d.each_ref(), &mut m.materials, [c0, c1, c2]);
    // The part replaces the background in the reflection.
    for c in 0..3 {
        let (rgb, refl, col) = (&mut row.rgb[c][span.clone()], &row.refl[c][span.clone()], &m.c[c][span.clone()]);
        let (fres, prim) = (&row.fres[span.clone()], &m.prim[span.clone()]);
        for k in 0..rgb.len() {
            let v = rgb[k] + fres[k] * (col[k] - refl[k]);
            rgb[k] = if prim[k] != u32::MAX { v } else { rgb[k] };
        }
    }
}

/// Per-thread buffers of the reflections of one sample row: the nearest part each sample's
/// reflected ray meets, its hit, surface and light.
#[derive(Default)]
pub(crate) struct MirrorScratch {
    prim: Vec<u32>,
    t: Vec<f32>,
    n: [Vec<f32>; 3],
    l: [Vec<f32>; 3],
    d: [Vec<f32>; 3],
    materials: Materials,
    c: [Vec<f32>; 3],
}

impl MirrorScratch {
    fn resize(&mut self, n: usize) {
        self.prim.resize(n, u32::MAX);
        self.t.resize(n, f32::INFINITY);
        self.materials.resize(n);
        for v in self.n.iter_mut().chain(&mut self.l).chain(&mut self.d).chain(&mut self.c) {
            v.resize(n, 0.0);
        }
    }

    /// No hit yet at samples `ks`.
    fn clear(&mut self, ks: std::ops::Range<usize>) {
        self.prim[ks.clone()].fill(u32::MAX);
        self.t[ks].fill(f32::INFINITY);
    }
}

/// Nearest distance a reflected ray may meet a part at, m (it starts on the water).
const MIRROR_NEAR_M: f64 = 0.01;

super::simd_kernel! {
    /// [`cast_span`] for reflected rays: from the ground points `(gx, gy, 0)` along `rays`
    /// (any length, f32) at one part, `shape` (its yaw's `sc`), numbered `id`.
    fn mirror_span(
        shape: &Shape3,
        sc: (f64, f64),
        id: u32,
        gx: &[f32],
        gy: &[f32],
        rays: [&[f32]; 3],
        out: SpanHits,
    ) {
        #[inline(always)]
        fn each<A: MirrorAt>(gx: &[f32], gy: &[f32], rays: [&[f32]; 3], out: SpanHits, id: u32, at: A) {
            let n = gx.len();
            let [rx, ry, rz] = rays.map(|v| &v[..n]);
            let (gy, mut out) = (&gy[..n], out.trim(n));
            for k in 0..n {
                let o = [gx[k] as f64, gy[k] as f64, 0.0];
                let d = [rx[k] as f64, ry[k] as f64, rz[k] as f64];
                let inv = 1.0 / (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                let d = [d[0] * inv, d[1] * inv, d[2] * inv];
                let far = out.depth[k] as f64;
                out.keep(k, id, at.at(o).hit(d, MIRROR_NEAR_M, far));
            }
        }
        match *shape {
            Shape3::Sphere { centre, radius } => each(gx, gy, rays, out, id, SphereAt { centre, r: radius }),
            Shape3::Cylinder { base, radius, height } => {
                each(gx, gy, rays, out, id, CylinderAt { base, r: radius, h: height })
            }
            Shape3::Box { centre, half, .. } => each(gx, gy, rays, out, id, BoxAt { centre, sc, half }),
        }
    }
}

/// A shape set up per ray origin ([`OriginCast::new`]'s arithmetic, inlined into the loop).
trait MirrorAt {
    type Cast: SpanCast;
    fn at(&self, o: [f64; 3]) -> Self::Cast;
}

struct SphereAt {
    centre: [f64; 3],
    r: f64,
}

impl MirrorAt for SphereAt {
    type Cast = SphereSpan;
    #[inline(always)]
    fn at(&self, o: [f64; 3]) -> SphereSpan {
        let oc = [o[0] - self.centre[0], o[1] - self.centre[1], o[2] - self.centre[2]];
        SphereSpan { oc, c: oc[0] * oc[0] + oc[1] * oc[1] + oc[2] * oc[2] - self.r * self.r, r: self.r }
    }
}

struct CylinderAt {
    base: [f64; 3],
    r: f64,
    h: f64,
}

impl MirrorAt for CylinderAt {
    type Cast = CylinderSpan;
    #[inline(always)]
    fn at(&self, o: [f64; 3]) -> CylinderSpan {
        let ob = [o[0] - self.base[0], o[1] - self.base[1], o[2] - self.base[2]];
        CylinderSpan { ob, c: ob[0] * ob[0] + ob[1] * ob[1] - self.r * self.r, r: self.r, h: self.h }
    }
}

struct BoxAt {
    centre: [f64; 3],
    sc: (f64, f64),
    half: [f64; 3],
}

impl MirrorAt for BoxAt {
    type Cast = BoxSpan;
    #[inline(always)]
    fn at(&self, o: [f64; 3]) -> BoxSpan {
        let (s, c) = self.sc;
        let w = [o[0] - self.centre[0], o[1] - self.centre[1], o[2] - self.centre[2]];
        BoxSpan { lo: [c * w[0] + s * w[1], -s * w[0] + c * w[1], w[2]], sc: self.sc, half: self.half }
    }
}

/// Specular weight of gloss paint (`k_s` in the module doc).
const PAINT_GLOSS: f32 = 0.3;

/// What a part's surface is at a hit: colour, gloss, emission.
struct Material {
    albedo: [f32; 3],
    gloss: f32,
    emit: [f32; 3],
}

/// The surface of `prim` at a hit of range `t`, outward normal `n` (world), point in the part's
/// frame `local`, seen along `d`: paint, a placard's board with its symbol anti-aliased over the
/// pixel's footprint, or an LED panel's lit face.
#[inline]
fn surface(ctx: &FrameCtx, prim: &Prim, t: f32, n: [f32; 3], local: [f32; 3], d: [f32; 3]) -> Material {
    let nv = (-(n[0] * d[0] + n[1] * d[1] + n[2] * d[2])).max(0.0);
    let mut albedo = prim.rgb;
    let mut emit = [0.0f32; 3];
    let mut gloss = PAINT_GLOSS;
    match prim.surface {
        Surface::Paint => {}
        Surface::Placard { symbol, symbol_rgb, circle_radius_m, cross_bar_m, triangle_side_m } => {
            gloss = 0.05; // matte board
            if let Shape3::Box { half, .. } = prim.shape
                && local[0] <= (-half[0] + 1e-6) as f32
            {
                // Seen from -x: the board's +y is on the viewer's left.
                let (u, w) = (-local[1], local[2]);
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
                let fp = (t / ctx.calib.fx as f32) / nv.max(0.2);
                let cover = (0.5 - sd / fp).clamp(0.0, 1.0);
                albedo = std::array::from_fn(|k| albedo[k] + (symbol_rgb[k] - albedo[k]) * cover);
            }
        }
        Surface::Led { lit, .. } => {
            gloss = 0.5;
            if let (Shape3::Box { half, .. }, Some(rgb)) = (prim.shape, lit)
                && local[0] >= (half[0] - 1e-6) as f32
            {
                let k = ctx.led_radiance * (0.5 + 0.5 * nv);
                emit = rgb.map(|c| c * k);
            }
        }
    }
    Material { albedo, gloss, emit }
}

/// Signed distance from `(u, v)` to a centred box of half sizes `(a, b)`.
#[inline]
fn sd_box(u: f32, v: f32, a: f32, b: f32) -> f32 {
    let (qx, qy) = (u.abs() - a, v.abs() - b);
    let outside = (qx.max(0.0).powi(2) + qy.max(0.0).powi(2)).sqrt();
    outside + qx.max(qy).min(0.0)
}
