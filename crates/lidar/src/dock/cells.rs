//! Which faces a point can be matched to: a uniform grid over the dock's bounding box grown by
//! the widest gate, each cell listing the faces within `reach + cell / sqrt(2)` of its centre (so
//! every face within `reach` of any point of the cell). A point then tests a handful of faces,
//! not the whole outline.

use super::outline::Segment;

/// The grid's cell, m.
const CELL_M: f64 = 1.0;

/// Faces by cell, in compressed rows.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FaceGrid {
    origin: [f64; 2],
    dims: [usize; 2],
    /// Cell `k`'s faces are `faces[start[k]..start[k + 1]]`.
    start: Vec<u32>,
    faces: Vec<u16>,
}

impl FaceGrid {
    /// The grid over `min..max` grown by `reach`, for faces within `reach` of a point.
    pub fn new(segments: &[Segment], min: [f64; 2], max: [f64; 2], reach: f64) -> Self {
        let origin = [min[0] - reach, min[1] - reach];
        let dims = [
            ((max[0] - min[0] + 2.0 * reach) / CELL_M).ceil().max(1.0) as usize,
            ((max[1] - min[1] + 2.0 * reach) / CELL_M).ceil().max(1.0) as usize,
        ];
        let within = reach + CELL_M * std::f64::consts::FRAC_1_SQRT_2;
        let mut start = Vec::with_capacity(dims[0] * dims[1] + 1);
        let mut faces = Vec::new();
        for i in 0..dims[0] {
            for j in 0..dims[1] {
                start.push(faces.len() as u32);
                let c = [origin[0] + (i as f64 + 0.5) * CELL_M, origin[1] + (j as f64 + 0.5) * CELL_M];
                for (k, s) in segments.iter().enumerate() {
                    let q = s.at(s.param(c));
                    if (q[0] - c[0]).hypot(q[1] - c[1]) <= within {
                        faces.push(k as u16);
                    }
                }
            }
        }
        start.push(faces.len() as u32);
        Self { origin, dims, start, faces }
    }

    /// The faces that may be within reach of `p` (none outside the grid).
    #[inline]
    pub fn near(&self, p: [f64; 2]) -> &[u16] {
        let (x, y) = ((p[0] - self.origin[0]) / CELL_M, (p[1] - self.origin[1]) / CELL_M);
        // Written so that NaN falls outside.
        if !(x >= 0.0 && y >= 0.0 && x < self.dims[0] as f64 && y < self.dims[1] as f64) {
            return &[];
        }
        let k = x as usize * self.dims[1] + y as usize;
        &self.faces[self.start[k] as usize..self.start[k + 1] as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_face_within_reach_is_listed() {
        let segs = [
            Segment::new([0.0, 0.0], [0.0, 4.0], [-1.0, 0.0], 0.4),
            Segment::new([5.0, 0.0], [5.0, 4.0], [1.0, 0.0], 0.4),
        ];
        let g = FaceGrid::new(&segs, [0.0, 0.0], [5.0, 4.0], 1.0);
        for k in 0..400 {
            let p = [-2.0 + 0.023 * k as f64, 3.9 - 0.0171 * k as f64];
            for (i, s) in segs.iter().enumerate() {
                let q = s.at(s.param(p));
                if (q[0] - p[0]).hypot(q[1] - p[1]) <= 1.0 {
                    assert!(g.near(p).contains(&(i as u16)), "{p:?} face {i}");
                }
            }
        }
        assert!(g.near([f64::NAN, 1.0]).is_empty() && g.near([-10.0, 1.0]).is_empty());
        assert!(g.near([2.5, 2.0]).is_empty(), "the middle is beyond reach of both");
    }
}
