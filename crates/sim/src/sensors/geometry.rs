//! Ray casting against the 3D shapes the sensors see: spheres, vertical cylinders, boxes turned
//! about z. Rays are `o + t d` with `d` a unit vector, so `t` is the range in metres.

/// A 3D shape in the world frame (ENU, z up from the mean water level), m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape3 {
    /// A sphere.
    Sphere {
        /// Centre.
        centre: [f64; 3],
        /// Radius.
        radius: f64,
    },
    /// A vertical cylinder with flat ends.
    Cylinder {
        /// Centre of the bottom face.
        base: [f64; 3],
        /// Radius.
        radius: f64,
        /// Height.
        height: f64,
    },
    /// A box turned by `yaw` about z.
    Box {
        /// Centre of the box.
        centre: [f64; 3],
        /// Half sizes along the box's own x, y, z.
        half: [f64; 3],
        /// Yaw, rad.
        yaw: f64,
    },
}

/// Where a ray meets a shape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayHit {
    /// Range along the ray, m.
    pub t: f64,
    /// Outward unit normal at the hit, world frame.
    pub normal: [f64; 3],
    /// The hit point in the shape's own frame (boxes: from the centre along the box axes; others:
    /// from the centre or base, world axes).
    pub local: [f64; 3],
}

/// Where the 2D ray `from + t d` meets the line through `a` and `b`: `(t, s)` with the point at
/// `a + s (b - a)` (`s` in 0..=1 on the segment), or `None` when they are parallel. Solves
/// `from + t d = a + s e`, `e = b - a`, by 2D cross products: `t = (w x e) / (d x e)`,
/// `s = (w x d) / (d x e)`, `w = a - from`.
#[inline]
pub fn ray_segment_2d(from: [f64; 2], d: [f64; 2], a: [f64; 2], b: [f64; 2]) -> Option<(f64, f64)> {
    let e = [b[0] - a[0], b[1] - a[1]];
    let den = d[0] * e[1] - d[1] * e[0];
    if den.abs() < 1e-12 {
        return None;
    }
    let w = [a[0] - from[0], a[1] - from[1]];
    Some(((w[0] * e[1] - w[1] * e[0]) / den, (w[0] * d[1] - w[1] * d[0]) / den))
}

#[inline]
fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline]
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl Shape3 {
    /// Centre and radius of a sphere holding the shape.
    pub fn bounding_sphere(&self) -> ([f64; 3], f64) {
        match *self {
            Shape3::Sphere { centre, radius } => (centre, radius),
            Shape3::Cylinder { base, radius, height } => {
                ([base[0], base[1], base[2] + 0.5 * height], radius.hypot(0.5 * height))
            }
            Shape3::Box { centre, half, .. } => {
                (centre, (half[0] * half[0] + half[1] * half[1] + half[2] * half[2]).sqrt())
            }
        }
    }

    /// Lowest and highest z of the shape.
    pub fn z_range(&self) -> (f64, f64) {
        match *self {
            Shape3::Sphere { centre, radius } => (centre[2] - radius, centre[2] + radius),
            Shape3::Cylinder { base, height, .. } => (base[2], base[2] + height),
            Shape3::Box { centre, half, .. } => (centre[2] - half[2], centre[2] + half[2]),
        }
    }

    /// The nearest hit of the ray `o + t d` with `t_min < t < t_max`, entering from outside.
    #[inline]
    pub fn intersect(&self, o: [f64; 3], d: [f64; 3], t_min: f64, t_max: f64) -> Option<RayHit> {
        self.intersect_turned(o, d, t_min, t_max, self.yaw_sin_cos())
    }

    /// `(sin, cos)` of a box's yaw (`(0, 1)` for the round shapes): what
    /// [`Shape3::intersect_turned`] takes, so casting many rays at one box turns it once.
    pub fn yaw_sin_cos(&self) -> (f64, f64) {
        match *self {
            Shape3::Box { yaw, .. } => yaw.sin_cos(),
            _ => (0.0, 1.0),
        }
    }

    /// [`Shape3::intersect`] with the box's yaw given as `sc = self.yaw_sin_cos()`.
    #[inline]
    pub fn intersect_turned(&self, o: [f64; 3], d: [f64; 3], t_min: f64, t_max: f64, sc: (f64, f64)) -> Option<RayHit> {
        OriginCast::new(self, o, sc).hit(d, t_min, t_max)
    }
}

/// A shape set up for rays from one origin `o`: what does not depend on the direction (the
/// origin relative to the shape, `|oc|^2 - r^2`, the origin in a box's frame) is computed once,
/// so many rays from one eye (a camera frame) cost a handful of multiplies each.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum OriginCast {
    /// `oc = o - centre`, `c = |oc|^2 - r^2`.
    Sphere { oc: [f64; 3], c: f64, r: f64 },
    /// `ob = o - base`, `c = |ob_xy|^2 - r^2`.
    Cylinder { ob: [f64; 3], c: f64, r: f64, h: f64 },
    /// The origin in the box frame, the turn `(sin, cos)`, the half sizes.
    Box { lo: [f64; 3], sc: (f64, f64), half: [f64; 3] },
}

impl OriginCast {
    /// `shape` for rays from `o`; `sc = shape.yaw_sin_cos()`.
    pub fn new(shape: &Shape3, o: [f64; 3], sc: (f64, f64)) -> Self {
        match *shape {
            Shape3::Sphere { centre, radius } => {
                let oc = sub(o, centre);
                OriginCast::Sphere { oc, c: dot(oc, oc) - radius * radius, r: radius }
            }
            Shape3::Cylinder { base, radius, height } => {
                let ob = sub(o, base);
                OriginCast::Cylinder { ob, c: ob[0] * ob[0] + ob[1] * ob[1] - radius * radius, r: radius, h: height }
            }
            Shape3::Box { centre, half, .. } => {
                let (s, c) = sc;
                let w = sub(o, centre);
                OriginCast::Box { lo: [c * w[0] + s * w[1], -s * w[0] + c * w[1], w[2]], sc, half }
            }
        }
    }

    /// The nearest hit along unit `d` with `t_min < t < t_max`, entering from outside.
    #[inline]
    pub fn hit(&self, d: [f64; 3], t_min: f64, t_max: f64) -> Option<RayHit> {
        let t = self.t(d, t_min, t_max);
        (t < f64::INFINITY).then(|| self.hit_at(d, t))
    }

    /// The range of [`OriginCast::hit`] alone (`INFINITY`: none). Free of branches, so a loop of
    /// it over many rays vectorises.
    #[inline(always)]
    pub fn t(&self, d: [f64; 3], t_min: f64, t_max: f64) -> f64 {
        match *self {
            OriginCast::Sphere { oc, c, .. } => sphere_t(oc, c, d, t_min, t_max),
            OriginCast::Cylinder { ob, c, r, h } => cylinder_t(ob, c, r, h, d, t_min, t_max),
            OriginCast::Box { lo, sc, half } => box_t(lo, sc, half, d, t_min, t_max),
        }
    }

    /// The hit at range `t` along `d`, which [`OriginCast::t`] returned for this ray: the point in
    /// the shape's frame and the outward normal (world).
    pub fn hit_at(&self, d: [f64; 3], t: f64) -> RayHit {
        match *self {
            OriginCast::Sphere { oc, r, .. } => {
                let local = [oc[0] + t * d[0], oc[1] + t * d[1], oc[2] + t * d[2]];
                let inv = 1.0 / r;
                RayHit { t, normal: [local[0] * inv, local[1] * inv, local[2] * inv], local }
            }
            OriginCast::Cylinder { ob, r, h, .. } => {
                let (lx, ly) = (ob[0] + t * d[0], ob[1] + t * d[1]);
                // An end if the end's plane gave this range (the same arithmetic as `cylinder_t`).
                let zc = if d[2] < 0.0 { h } else { 0.0 };
                if d[2].abs() > 1e-12 && (zc - ob[2]) / d[2] == t {
                    let nz = if d[2] < 0.0 { 1.0 } else { -1.0 };
                    return RayHit { t, normal: [0.0, 0.0, nz], local: [lx, ly, zc] };
                }
                let inv = 1.0 / r;
                RayHit { t, normal: [lx * inv, ly * inv, 0.0], local: [lx, ly, ob[2] + t * d[2]] }
            }
            OriginCast::Box { lo, sc: (s, c), half } => {
                let ld = [c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]];
                let mut local = [lo[0] + t * ld[0], lo[1] + t * ld[1], lo[2] + t * ld[2]];
                // The face: the entry point lies on it and inside the other slabs, so it is the
                // coordinate nearest its face (the first on a tie, an edge).
                let (mut axis, mut best) = (0usize, f64::NEG_INFINITY);
                for k in 0..3 {
                    let gap = local[k].abs() - half[k];
                    if gap > best {
                        (axis, best) = (k, gap);
                    }
                }
                let sign = if local[axis] < 0.0 { -1.0 } else { 1.0 };
                // On the face exactly: shading tells the faces apart by this coordinate.
                local[axis] = sign * half[axis];
                let mut ln = [0.0; 3];
                ln[axis] = sign;
                let normal = [c * ln[0] - s * ln[1], s * ln[0] + c * ln[1], ln[2]];
                RayHit { t, normal, local }
            }
        }
    }
}

/// A sphere's entry range: `|oc + t d|^2 = r^2` gives `t = -b - sqrt(b^2 - c)`, `b = d.oc`,
/// `c = |oc|^2 - r^2` (`INFINITY`: none in `(t_min, t_max)`).
#[inline(always)]
pub fn sphere_t(oc: [f64; 3], c: f64, d: [f64; 3], t_min: f64, t_max: f64) -> f64 {
    let b = dot(d, oc);
    let disc = b * b - c;
    let t = -b - disc.max(0.0).sqrt();
    if disc >= 0.0 && t > t_min && t < t_max { t } else { f64::INFINITY }
}

/// A vertical cylinder's entry range from `ob = o - base` (`c = |ob_xy|^2 - r^2`): the side
/// `|ob_xy + t d_xy| = r` with `0 <= z <= h`, or the end the ray faces (the top from above,
/// the bottom from below) where it comes first and inside the rim.
#[inline(always)]
pub fn cylinder_t(ob: [f64; 3], c: f64, r: f64, h: f64, d: [f64; 3], t_min: f64, t_max: f64) -> f64 {
    cylinder_hit(ob, c, r, h, d, t_min, t_max).0
}

/// [`cylinder_t`] and whether the hit is on an end.
#[inline(always)]
pub fn cylinder_hit(ob: [f64; 3], c: f64, r: f64, h: f64, d: [f64; 3], t_min: f64, t_max: f64) -> (f64, bool) {
    let a = d[0] * d[0] + d[1] * d[1];
    let b = ob[0] * d[0] + ob[1] * d[1];
    let disc = b * b - a * c;
    let ts = (-b - disc.max(0.0).sqrt()) / a;
    let z = ob[2] + ts * d[2];
    let side = a > 1e-12 && disc >= 0.0 && ts > t_min && ts < t_max && z >= 0.0 && z <= h;
    let t_side = if side { ts } else { f64::INFINITY };
    let zc = if d[2] < 0.0 { h } else { 0.0 };
    let te = (zc - ob[2]) / d[2];
    let (lx, ly) = (ob[0] + te * d[0], ob[1] + te * d[1]);
    let end = d[2].abs() > 1e-12 && te > t_min && te < t_side.min(t_max) && lx * lx + ly * ly <= r * r;
    (if end { te } else { t_side }, end)
}

/// A yawed box's entry range by slabs in its frame (`lo` the origin there, `sc` the yaw's
/// `(sin, cos)`): `t_in = max(t_min, near_k)`, `t_out = min(t_max, far_k)`, a hit when
/// `t_in <= t_out` and the ray starts outside. A ray parallel to a slab misses unless inside it.
#[inline(always)]
pub fn box_t(lo: [f64; 3], sc: (f64, f64), half: [f64; 3], d: [f64; 3], t_min: f64, t_max: f64) -> f64 {
    let (s, c) = sc;
    let ld = [c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]];
    // Per slab `(near, far, misses)`; compares rather than `f64::max` (whose NaN rule does not
    // vectorise): a parallel slab's NaN ranges are never selected.
    #[inline(always)]
    fn slab(lo: f64, half: f64, ld: f64, t0: f64, t1: f64) -> (f64, f64, bool) {
        let par = ld.abs() < 1e-12;
        let inv = 1.0 / ld;
        let (ta, tb) = ((-half - lo) * inv, (half - lo) * inv);
        let (near, far) = if ta < tb { (ta, tb) } else { (tb, ta) };
        let t0 = if !par && near > t0 { near } else { t0 };
        let t1 = if !par && far < t1 { far } else { t1 };
        (t0, t1, par && lo.abs() > half)
    }
    let (t0, t1, m0) = slab(lo[0], half[0], ld[0], t_min, t_max);
    let (t0, t1, m1) = slab(lo[1], half[1], ld[1], t0, t1);
    let (t0, t1, m2) = slab(lo[2], half[2], ld[2], t0, t1);
    if !(m0 | m1 | m2) && t0 <= t1 && t0 > t_min { t0 } else { f64::INFINITY }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit(v: [f64; 3]) -> [f64; 3] {
        let n = dot(v, v).sqrt();
        [v[0] / n, v[1] / n, v[2] / n]
    }

    #[test]
    fn sphere_range_is_distance_minus_radius() {
        let s = Shape3::Sphere { centre: [10.0, 0.0, 1.0], radius: 0.5 };
        let h = s.intersect([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], 0.0, 100.0).unwrap();
        assert!((h.t - 9.5).abs() < 1e-12 && (h.normal[0] + 1.0).abs() < 1e-12);
        assert!(s.intersect([0.0, 0.0, 1.0], [0.0, 1.0, 0.0], 0.0, 100.0).is_none());
        assert!(s.intersect([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], 0.0, 9.0).is_none());
    }

    #[test]
    fn cylinder_side_and_top() {
        let c = Shape3::Cylinder { base: [5.0, 0.0, 0.0], radius: 0.3, height: 1.0 };
        let h = c.intersect([0.0, 0.0, 0.5], [1.0, 0.0, 0.0], 0.0, 100.0).unwrap();
        assert!((h.t - 4.7).abs() < 1e-12 && h.normal[2] == 0.0);
        // Over the top: misses; steeply down onto the top: hits the cap.
        assert!(c.intersect([0.0, 0.0, 1.5], [1.0, 0.0, 0.0], 0.0, 100.0).is_none());
        let d = unit([5.0, 0.0, -0.5]);
        let top = c.intersect([0.0, 0.0, 1.5], d, 0.0, 100.0).unwrap();
        assert_eq!(top.normal, [0.0, 0.0, 1.0]);
        assert!((top.local[2] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn turned_box_hit_on_its_face() {
        let b = Shape3::Box { centre: [10.0, 0.0, 0.5], half: [1.0, 2.0, 0.5], yaw: std::f64::consts::FRAC_PI_2 };
        // Turned a quarter: its y half (2 m) now lies along world x.
        let h = b.intersect([0.0, 0.0, 0.5], [1.0, 0.0, 0.0], 0.0, 100.0).unwrap();
        assert!((h.t - 8.0).abs() < 1e-9, "{h:?}");
        assert!((h.normal[0] + 1.0).abs() < 1e-9);
        assert!((h.local[1] - 2.0).abs() < 1e-9); // local +y faces world -x after a quarter turn
        assert!(b.intersect([0.0, 3.0, 0.5], [1.0, 0.0, 0.0], 0.0, 100.0).is_none());
        // From inside: no entering hit.
        assert!(b.intersect([10.0, 0.0, 0.5], [1.0, 0.0, 0.0], 0.0, 100.0).is_none());
    }
}
