//! Step 2: voxel-grid downsampling, one centroid per occupied voxel.
//!
//! A point `p` falls in voxel `k = floor(p / v)` (per axis); each occupied voxel becomes the
//! centroid `mu = (1/n) sum p_i` of its `n` points, with their mean intensity and firing time.
//! Points are sorted by packed voxel key ([`crate::grid`], a radix sort) rather than hashed: the
//! buffers are kept from scan to scan, so after the first scans no memory is allocated, and the
//! output order is deterministic (by x, then y, then z cell).

use crate::grid::{Bounds, KeyPacker, SortedKeys};
use crate::math::{LevelPoint, Point3, Real};

/// One occupied voxel.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Voxel {
    /// Centroid of its points, level frame, m.
    pub p: Point3,
    /// Mean intensity.
    pub intensity: Real,
    /// Mean firing time after the scan's stamp, s.
    pub time: Real,
    /// Points in it.
    pub count: u32,
}

/// A voxel grid with buffers reused across scans.
#[derive(Debug, Default)]
pub struct VoxelGrid {
    inv_edge: Real,
    keyed: SortedKeys,
}

impl VoxelGrid {
    /// A grid of edge `edge_m` (> 0).
    pub fn new(edge_m: Real) -> Self {
        Self { inv_edge: 1.0 / edge_m, keyed: SortedKeys::default() }
    }

    /// Replaces `out` with the centroids of the occupied voxels of `points`, ordered by key.
    pub fn downsample(&mut self, points: &[LevelPoint], out: &mut Vec<Voxel>) {
        self.downsample_within(points, &Bounds::of(points.iter().map(|p| p.p)), out);
    }

    /// [`Self::downsample`] of points known to lie in `bounds` (the cull finds them as it goes).
    pub fn downsample_within(&mut self, points: &[LevelPoint], bounds: &Bounds, out: &mut Vec<Voxel>) {
        out.clear();
        let packer = KeyPacker::new(bounds, [self.inv_edge; 3], 0);
        self.keyed.sort(&packer, points.iter().map(|p| p.p));
        let mut i = 0;
        while i < self.keyed.len() {
            let key = self.keyed.get(i).0;
            let (mut s, mut si, mut st, mut n) = ([0f64; 3], 0f64, 0f64, 0u32);
            while i < self.keyed.len() {
                let (k, j) = self.keyed.get(i);
                if k != key {
                    break;
                }
                let p = &points[j as usize];
                for (a, x) in s.iter_mut().zip(p.p) {
                    *a += x as f64;
                }
                si += p.intensity as f64;
                st += p.time as f64;
                n += 1;
                i += 1;
            }
            let f = 1.0 / n as f64;
            out.push(Voxel {
                p: [(s[0] * f) as Real, (s[1] * f) as Real, (s[2] * f) as Real],
                intensity: (si * f) as Real,
                time: (st * f) as Real,
                count: n,
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lp(x: f32, y: f32, z: f32, intensity: f32) -> LevelPoint {
        LevelPoint { p: [x, y, z], intensity, time: 0.01 }
    }

    #[test]
    fn each_voxel_is_the_exact_centroid_of_its_points() {
        let pts = [
            lp(0.05, 0.05, 0.05, 10.0),
            lp(0.15, 0.10, 0.05, 30.0),
            lp(0.10, 0.15, 0.20 - 0.01, 50.0),
            lp(-0.05, 0.05, 0.05, 100.0), // the next voxel down in x
            lp(10.01, -3.99, 1.01, 7.0),
        ];
        let mut g = VoxelGrid::new(0.2);
        let mut out = Vec::new();
        g.downsample(&pts, &mut out);
        assert_eq!(out.len(), 3);
        assert_eq!(out.iter().map(|v| v.count).sum::<u32>(), 5);
        let three = out.iter().find(|v| v.count == 3).unwrap();
        let want = [(0.05 + 0.15 + 0.10) / 3.0, (0.05 + 0.10 + 0.15) / 3.0, (0.05 + 0.05 + 0.19) / 3.0];
        for (a, b) in three.p.iter().zip(want) {
            assert!((a - b).abs() < 1e-6, "{:?} vs {want:?}", three.p);
        }
        assert!((three.intensity - 30.0).abs() < 1e-5 && (three.time - 0.01).abs() < 1e-7);
        assert!(out.iter().any(|v| v.count == 1 && v.p == [-0.05, 0.05, 0.05] && v.intensity == 100.0));
        assert!(out.iter().any(|v| v.p == [10.01, -3.99, 1.01]));
        // Reusing the grid gives the same answer.
        let mut again = Vec::new();
        g.downsample(&pts, &mut again);
        assert_eq!(out, again);
    }
}
