//! The task boundary: a simple polygon in ENU metres, the filter's prior support.
//!
//! Inside is the even-odd rule (a point is in when a ray from it crosses the edges an odd number
//! of times). A bearing ray `o + t u, t >= 0` meets edge `a -> b` where
//! `t = (w x e) / (u x e)`, `s = (w x u) / (u x e)`, `w = a - o`, `e = b - a`, `s` in `[0, 1]`.
//! The crossings (and `t = 0`) split the ray into pieces, and a piece is inside when its
//! midpoint is: that stays right for rays through a vertex or along an edge, where counting
//! crossings would not.

use super::FusionError;
use robotx_msgs::{crosses_right_of, edge_inverse_slope, twice_signed_area};

/// A validated polygon: at least three finite vertices enclosing a non-zero area.
#[derive(Clone, Debug, PartialEq)]
pub struct Boundary {
    xs: Vec<f64>,
    ys: Vec<f64>,
    /// `dx / dy` of edge `i -> i - 1` (0 for a horizontal one, which the inside test skips).
    slope: Vec<f64>,
    area: f64,
    lo: [f64; 2],
    hi: [f64; 2],
}

/// Smallest area accepted, m^2.
const MIN_AREA_M2: f64 = 1e-6;

impl Boundary {
    /// The polygon through `points` (ENU m, either winding; closing the ring is optional).
    pub fn new(points: &[[f64; 2]]) -> Result<Self, FusionError> {
        if points.len() < 3 {
            return Err(FusionError::Boundary(format!("{} vertices, at least 3 needed", points.len())));
        }
        if let Some(i) = points.iter().position(|p| !p[0].is_finite() || !p[1].is_finite()) {
            return Err(FusionError::Boundary(format!("vertex {i} is not finite: {:?}", points[i])));
        }
        let xs: Vec<f64> = points.iter().map(|p| p[0]).collect();
        let ys: Vec<f64> = points.iter().map(|p| p[1]).collect();
        let n = xs.len();
        let area = 0.5 * twice_signed_area(points).abs();
        if area.is_nan() || area < MIN_AREA_M2 {
            return Err(FusionError::Boundary(format!("area {area:e} m^2, at least {MIN_AREA_M2:e} needed")));
        }
        let lo = [xs.iter().copied().fold(f64::INFINITY, f64::min), ys.iter().copied().fold(f64::INFINITY, f64::min)];
        let hi = [
            xs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            ys.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        ];
        let slope = (0..n).map(|i| edge_inverse_slope(points[i], points[(i + n - 1) % n])).collect();
        Ok(Self { xs, ys, slope, area, lo, hi })
    }

    /// Enclosed area, m^2 (for a self-intersecting ring, the signed shoelace sum's magnitude).
    pub fn area(&self) -> f64 {
        self.area
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.xs.len()
    }

    /// Never true: a boundary has at least three vertices.
    pub fn is_empty(&self) -> bool {
        self.xs.is_empty()
    }

    /// The bounding box, `(lower-left, upper-right)`.
    pub fn bounds(&self) -> ([f64; 2], [f64; 2]) {
        (self.lo, self.hi)
    }

    /// Whether `(x, y)` is inside (even-odd rule): [`robotx_msgs::polygon_contains`] with each
    /// edge's inverse slope kept and a bounding-box test first, as the filter asks it of every
    /// particle.
    #[inline]
    pub fn contains(&self, x: f64, y: f64) -> bool {
        if x < self.lo[0] || x > self.hi[0] || y < self.lo[1] || y > self.hi[1] {
            return false;
        }
        let n = self.xs.len();
        let mut inside = false;
        let mut yj = self.ys[n - 1];
        for i in 0..n {
            let yi = self.ys[i];
            inside ^= crosses_right_of([self.xs[i], yi], yj, self.slope[i], [x, y]);
            yj = yi;
        }
        inside
    }

    /// The pieces `[t0, t1]` of the ray `o + t u` (`u` a unit vector) inside the polygon, in
    /// order, into `out`. `ts` is scratch. Neither allocates once they hold `len() + 1` items.
    pub fn ray_intervals(&self, o: [f64; 2], u: [f64; 2], ts: &mut Vec<f64>, out: &mut Vec<[f64; 2]>) {
        ts.clear();
        out.clear();
        ts.push(0.0);
        let n = self.xs.len();
        for i in 0..n {
            let j = (i + 1) % n;
            let (ax, ay) = (self.xs[i], self.ys[i]);
            let (ex, ey) = (self.xs[j] - ax, self.ys[j] - ay);
            let den = u[0] * ey - u[1] * ex;
            if den.abs() <= 1e-12 * (ex.abs() + ey.abs()) {
                continue;
            }
            let (wx, wy) = (ax - o[0], ay - o[1]);
            let t = (wx * ey - wy * ex) / den;
            let s = (wx * u[1] - wy * u[0]) / den;
            if t > 0.0 && (0.0..=1.0).contains(&s) {
                ts.push(t);
            }
        }
        ts.sort_unstable_by(f64::total_cmp);
        for k in 1..ts.len() {
            let (t0, t1) = (ts[k - 1], ts[k]);
            if t1 - t0 <= 1e-9 {
                continue;
            }
            let tm = 0.5 * (t0 + t1);
            if self.contains(o[0] + tm * u[0], o[1] + tm * u[1]) {
                match out.last_mut() {
                    Some(last) if last[1] >= t0 - 1e-9 => last[1] = t1,
                    _ => out.push([t0, t1]),
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> Boundary {
        Boundary::new(&[[-20.0, -20.0], [20.0, -20.0], [20.0, 20.0], [-20.0, 20.0]]).unwrap()
    }

    #[test]
    fn bad_polygons_are_refused() {
        assert!(Boundary::new(&[[0.0, 0.0], [1.0, 0.0]]).is_err());
        assert!(Boundary::new(&[[0.0, 0.0], [1.0, 0.0], [f64::NAN, 1.0]]).is_err());
        assert!(Boundary::new(&[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]).is_err());
        assert!(Boundary::new(&[[0.0, 0.0], [1.0, 0.0], [0.0, f64::INFINITY]]).is_err());
        assert_eq!(square().area(), 1600.0);
    }

    #[test]
    fn contains_by_even_odd() {
        let b = square();
        assert!(b.contains(0.0, 0.0) && b.contains(19.9, -19.9));
        assert!(!b.contains(20.1, 0.0) && !b.contains(0.0, -35.0));
        // An L: the notch is out.
        let l = Boundary::new(&[[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 1.0], [1.0, 2.0], [0.0, 2.0]]).unwrap();
        assert!(l.contains(0.5, 1.5) && l.contains(1.5, 0.5) && !l.contains(1.5, 1.5));
        assert_eq!(l.area(), 3.0);
    }

    #[test]
    fn ray_pieces_inside() {
        let b = square();
        let (mut ts, mut out) = (Vec::new(), Vec::new());
        b.ray_intervals([0.0, -35.0], [0.0, 1.0], &mut ts, &mut out);
        assert_eq!(out.len(), 1);
        assert!((out[0][0] - 15.0).abs() < 1e-9 && (out[0][1] - 55.0).abs() < 1e-9, "{out:?}");
        // From inside: starts at the observer.
        b.ray_intervals([0.0, 0.0], [1.0, 0.0], &mut ts, &mut out);
        assert_eq!(out, vec![[0.0, 20.0]]);
        // Pointing away: nothing.
        b.ray_intervals([0.0, -35.0], [0.0, -1.0], &mut ts, &mut out);
        assert!(out.is_empty());
        // Through a corner diagonally, and along an edge.
        let d = std::f64::consts::FRAC_1_SQRT_2;
        b.ray_intervals([-30.0, -30.0], [d, d], &mut ts, &mut out);
        assert_eq!(out.len(), 1);
        assert!((out[0][1] - out[0][0] - 40.0 * 2f64.sqrt()).abs() < 1e-9, "{out:?}");
        // Grazing along the top edge: nothing strictly inside.
        b.ray_intervals([-30.0, 20.0], [1.0, 0.0], &mut ts, &mut out);
        assert!(out.is_empty(), "{out:?}");
        // The L's notch splits a ray in two.
        let u = Boundary::new(&[
            [0.0, 0.0],
            [3.0, 0.0],
            [3.0, 2.0],
            [2.0, 2.0],
            [2.0, 1.0],
            [1.0, 1.0],
            [1.0, 2.0],
            [0.0, 2.0],
        ])
        .unwrap();
        u.ray_intervals([-1.0, 1.5], [1.0, 0.0], &mut ts, &mut out);
        assert_eq!(out.len(), 2, "{out:?}");
        assert!((out[0][0] - 1.0).abs() < 1e-9 && (out[0][1] - 2.0).abs() < 1e-9);
        assert!((out[1][0] - 3.0).abs() < 1e-9 && (out[1][1] - 4.0).abs() < 1e-9);
    }
}
