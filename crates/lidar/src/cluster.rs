//! Step 3: Euclidean clustering of the voxel centroids.
//!
//! Two voxels are neighbours when `sqrt(dx^2 + dy^2) <= d_xy` and `|dz| <= d_z`; a cluster is a
//! connected component of that relation, kept when its voxel count is in `[n_min, n_max]`. The
//! height tolerance is separate because a 16-beam lidar's rings are far apart vertically on a
//! distant buoy while buoys stand close together horizontally.
//!
//! The search runs on a grid of cells `s x s x d_z` with `s = d_xy / sqrt(2)`: any two voxels
//! in one cell are neighbours (the cell's diagonal is `d_xy`), so a cell is one element of a
//! union-find, and only cells of neighbouring columns (`|di|, |dj| <= 2`, minus the four
//! corners, whose nearest points are `d_xy` apart) and adjacent layers can join. Cells are
//! sorted by packed key, so the neighbour columns of each column are found by merge-joins that
//! only move forward (no hashing, no binary search), and a pair of cells is tested voxel by
//! voxel only when they are not already joined and their boxes are within the tolerances; the
//! first close pair joins them. The work is linear in the voxels for sparse scenes and stays
//! near that for dense walls, where most cell pairs are joined before they are tested.

use crate::grid::{Bounds, KeyPacker, SortedKeys};
use crate::math::{Point3, Real};
use crate::voxel::Voxel;

const NONE: u32 = u32::MAX;

/// Column offsets `(di, dj)` after `(0, 0)` in key order, within 2 cells, corners excluded.
const FORWARD: [(i64, i64); 10] = [(0, 1), (0, 2), (1, -2), (1, -1), (1, 0), (1, 1), (1, 2), (2, -1), (2, 0), (2, 1)];

/// One cluster of voxels, level frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Cluster {
    /// Centroid `mu`, the point-weighted mean of its voxels' centroids, m.
    pub centroid: Point3,
    /// Bounding box corner with the smallest coordinates, m.
    pub min: Point3,
    /// Bounding box corner with the largest coordinates, m.
    pub max: Point3,
    /// Voxels in it.
    pub voxels: u32,
    /// Raw points in it.
    pub points: u32,
    /// Mean intensity of its points.
    pub mean_intensity: Real,
    /// Mean firing time of its points after the scan's stamp, s.
    pub time: Real,
}

impl Cluster {
    /// Height of its highest point above the water, m.
    pub fn height(&self) -> Real {
        self.max[2]
    }
}

/// Clustering parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClusterParams {
    /// Horizontal tolerance `d_xy`, m.
    pub tolerance_xy: Real,
    /// Vertical tolerance `d_z`, m.
    pub tolerance_z: Real,
    /// Fewest voxels `n_min`.
    pub min_size: u32,
    /// Most voxels `n_max`.
    pub max_size: u32,
}

/// A cell's voxels (a range of the sorted order) and their bounding box.
#[derive(Clone, Copy, Debug, Default)]
struct Cell {
    start: u32,
    end: u32,
    z: i64,
    min: Point3,
    max: Point3,
}

/// Sums over a cluster's voxels, f64 so long walls lose nothing.
#[derive(Clone, Copy, Debug)]
struct Sums {
    root: u32,
    first: u32,
    s: [f64; 3],
    si: f64,
    st: f64,
    points: u64,
    voxels: u32,
    min: Point3,
    max: Point3,
}

/// A Euclidean clusterer with buffers reused across scans.
#[derive(Debug)]
pub struct Clusterer {
    params: ClusterParams,
    inv_xy: Real,
    inv_z: Real,
    /// (cell key, voxel index), sorted.
    keyed: SortedKeys,
    /// Bits of a key's y and z fields.
    y_bits: u32,
    z_bits: u32,
    /// The voxels in sorted order, and their positions one array per axis.
    sorted: Vec<Voxel>,
    xs: Vec<Real>,
    ys: Vec<Real>,
    zs: Vec<Real>,
    cells: Vec<Cell>,
    /// Column keys (cell key without its layer), sorted, and each column's first cell.
    columns: Vec<u64>,
    column_start: Vec<u32>,
    parent: Vec<u32>,
    slot: Vec<u32>,
    sums: Vec<Sums>,
    /// The output cluster of each union-find root (`NONE`: sized out).
    cluster_of_root: Vec<u32>,
}

impl Clusterer {
    /// A clusterer for `params` (tolerances > 0).
    pub fn new(params: ClusterParams) -> Self {
        Self {
            params,
            inv_xy: std::f32::consts::SQRT_2 / params.tolerance_xy,
            inv_z: 1.0 / params.tolerance_z,
            keyed: SortedKeys::default(),
            y_bits: 0,
            z_bits: 0,
            sorted: Vec::new(),
            xs: Vec::new(),
            ys: Vec::new(),
            zs: Vec::new(),
            cells: Vec::new(),
            columns: Vec::new(),
            column_start: Vec::new(),
            parent: Vec::new(),
            slot: Vec::new(),
            sums: Vec::new(),
            cluster_of_root: Vec::new(),
        }
    }

    /// Replaces `out` with the clusters of `voxels`, in order of their first voxel.
    pub fn cluster(&mut self, voxels: &[Voxel], out: &mut Vec<Cluster>) {
        self.cluster_within(voxels, &Bounds::of(voxels.iter().map(|v| v.p)), out);
    }

    /// [`Self::cluster`] of voxels known to lie in `bounds` (centroids lie within the box of
    /// their points, so the cull's box serves).
    pub fn cluster_within(&mut self, voxels: &[Voxel], bounds: &Bounds, out: &mut Vec<Cluster>) {
        out.clear();
        self.sort_into_cells(voxels, bounds);
        self.join_cells();
        self.summarise(out);
    }

    /// Writes into `out` (resized to the voxel count of the last [`Self::cluster`] call) each
    /// voxel's cluster: its index in that call's output, or `u32::MAX` for a voxel whose
    /// component was outside the size limits.
    pub fn labels(&self, out: &mut Vec<u32>) {
        out.clear();
        out.resize(self.keyed.len(), NONE);
        for (c, cell) in self.cells.iter().enumerate() {
            let mut root = c;
            while self.parent[root] as usize != root {
                root = self.parent[root] as usize;
            }
            let label = self.cluster_of_root.get(root).copied().unwrap_or(NONE);
            for k in cell.start..cell.end {
                out[self.keyed.get(k as usize).1 as usize] = label;
            }
        }
    }

    /// Sorts the voxels by cell and builds the cell and column lists.
    fn sort_into_cells(&mut self, voxels: &[Voxel], bounds: &Bounds) {
        // Two spare cells each side: a neighbour column's key is a column key plus an offset.
        let packer = KeyPacker::new(bounds, [self.inv_xy, self.inv_xy, self.inv_z], 2);
        [_, self.y_bits, self.z_bits] = packer.field_bits();
        self.keyed.sort(&packer, voxels.iter().map(|v| v.p));
        self.sorted.clear();
        self.xs.clear();
        self.ys.clear();
        self.zs.clear();
        self.cells.clear();
        self.columns.clear();
        self.column_start.clear();
        let mut last = None;
        for k in 0..self.keyed.len() {
            let (key, i) = self.keyed.get(k);
            let v = voxels[i as usize];
            let p = v.p;
            self.sorted.push(v);
            self.xs.push(p[0]);
            self.ys.push(p[1]);
            self.zs.push(p[2]);
            if last == Some(key) {
                if let Some(c) = self.cells.last_mut() {
                    c.end = k as u32 + 1;
                    c.min = [c.min[0].min(p[0]), c.min[1].min(p[1]), c.min[2].min(p[2])];
                    c.max = [c.max[0].max(p[0]), c.max[1].max(p[1]), c.max[2].max(p[2])];
                }
                continue;
            }
            let column = key >> self.z_bits;
            if self.columns.last() != Some(&column) {
                self.columns.push(column);
                self.column_start.push(self.cells.len() as u32);
            }
            let z = (key & ((1 << self.z_bits) - 1)) as i64;
            self.cells.push(Cell { start: k as u32, end: k as u32 + 1, z, min: p, max: p });
            last = Some(key);
        }
        self.column_start.push(self.cells.len() as u32);
        self.parent.clear();
        self.parent.extend(0..self.cells.len() as u32);
    }

    /// Joins every pair of neighbouring cells that holds a pair of neighbouring voxels.
    fn join_cells(&mut self) {
        let mut cursor = [0usize; FORWARD.len()];
        for col in 0..self.columns.len() {
            let (a0, a1) = (self.column_start[col] as usize, self.column_start[col + 1] as usize);
            // Adjacent layers of the same column.
            for c in a0..a1.saturating_sub(1) {
                if self.cells[c + 1].z == self.cells[c].z + 1 {
                    self.try_join(c, c + 1);
                }
            }
            let key = self.columns[col];
            for (o, &(di, dj)) in FORWARD.iter().enumerate() {
                let target = (key as i64 + (di << self.y_bits) + dj) as u64;
                let p = &mut cursor[o];
                while *p < self.columns.len() && self.columns[*p] < target {
                    *p += 1;
                }
                if *p < self.columns.len() && self.columns[*p] == target {
                    let (b0, b1) = (self.column_start[*p] as usize, self.column_start[*p + 1] as usize);
                    self.join_columns(a0..a1, b0..b1);
                }
            }
        }
    }

    /// Joins the cells of two neighbouring columns whose layers differ by at most one.
    fn join_columns(&mut self, a: std::ops::Range<usize>, b: std::ops::Range<usize>) {
        let mut lo = b.start;
        for i in a {
            let z = self.cells[i].z;
            let mut ri = self.find(i);
            while lo < b.end && self.cells[lo].z < z - 1 {
                lo += 1;
            }
            let mut j = lo;
            while j < b.end && self.cells[j].z <= z + 1 {
                ri = self.join_from(ri, i, j);
                j += 1;
            }
        }
    }

    fn find(&mut self, mut c: usize) -> usize {
        while self.parent[c] as usize != c {
            let up = self.parent[self.parent[c] as usize];
            self.parent[c] = up;
            c = up as usize;
        }
        c
    }

    /// Joins cells `a` and `b` if they are not yet one and some voxel pair is close enough.
    fn try_join(&mut self, a: usize, b: usize) {
        let ra = self.find(a);
        self.join_from(ra, a, b);
    }

    /// [`Self::try_join`] with `a`'s root `ra` known; returns `a`'s root after.
    fn join_from(&mut self, ra: usize, a: usize, b: usize) -> usize {
        let rb = self.find(b);
        if ra == rb || !self.close(a, b) {
            return ra;
        }
        // The smaller index stays the root.
        let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
        self.parent[hi] = lo as u32;
        lo
    }

    /// True when some voxel of cell `a` and some voxel of cell `b` are neighbours.
    fn close(&self, a: usize, b: usize) -> bool {
        let (ca, cb) = (&self.cells[a], &self.cells[b]);
        let gap = |k: usize| (cb.min[k] - ca.max[k]).max(ca.min[k] - cb.max[k]).max(0.0);
        let (tol_xy2, tol_z) = (self.params.tolerance_xy * self.params.tolerance_xy, self.params.tolerance_z);
        let (gx, gy) = (gap(0), gap(1));
        if gx * gx + gy * gy > tol_xy2 || gap(2) > tol_z {
            return false;
        }
        let (bs, be) = (cb.start as usize, cb.end as usize);
        let (bx, by, bz) = (&self.xs[bs..be], &self.ys[bs..be], &self.zs[bs..be]);
        for i in ca.start as usize..ca.end as usize {
            let (x, y, z) = (self.xs[i], self.ys[i], self.zs[i]);
            let mut any = false;
            for ((&qx, &qy), &qz) in bx.iter().zip(by).zip(bz) {
                let (ex, ey) = (qx - x, qy - y);
                any |= ex * ex + ey * ey <= tol_xy2 && (qz - z).abs() <= tol_z;
            }
            if any {
                return true;
            }
        }
        false
    }

    /// One cluster per union-find root, sized, then ordered by first voxel.
    fn summarise(&mut self, out: &mut Vec<Cluster>) {
        self.slot.clear();
        self.slot.resize(self.cells.len(), NONE);
        self.sums.clear();
        for c in 0..self.cells.len() {
            let root = self.find(c);
            let s = if self.slot[root] == NONE {
                self.slot[root] = self.sums.len() as u32;
                self.sums.push(Sums {
                    root: root as u32,
                    first: NONE,
                    s: [0.0; 3],
                    si: 0.0,
                    st: 0.0,
                    points: 0,
                    voxels: 0,
                    min: [Real::INFINITY; 3],
                    max: [Real::NEG_INFINITY; 3],
                });
                self.sums.len() - 1
            } else {
                self.slot[root] as usize
            };
            let cell = self.cells[c];
            let sum = &mut self.sums[s];
            for k in cell.start..cell.end {
                let i = self.keyed.get(k as usize).1;
                let v = &self.sorted[k as usize];
                let w = v.count as f64;
                for a in 0..3 {
                    sum.s[a] += v.p[a] as f64 * w;
                }
                sum.si += v.intensity as f64 * w;
                sum.st += v.time as f64 * w;
                sum.points += v.count as u64;
                sum.first = sum.first.min(i);
            }
            sum.voxels += cell.end - cell.start;
            for a in 0..3 {
                sum.min[a] = sum.min[a].min(cell.min[a]);
                sum.max[a] = sum.max[a].max(cell.max[a]);
            }
        }
        self.sums.retain(|s| s.voxels >= self.params.min_size && s.voxels <= self.params.max_size);
        self.sums.sort_unstable_by_key(|s| s.first);
        self.cluster_of_root.clear();
        self.cluster_of_root.resize(self.cells.len(), NONE);
        for (k, s) in self.sums.iter().enumerate() {
            self.cluster_of_root[s.root as usize] = k as u32;
        }
        out.extend(self.sums.iter().map(|s| {
            let f = 1.0 / s.points.max(1) as f64;
            Cluster {
                centroid: [(s.s[0] * f) as Real, (s.s[1] * f) as Real, (s.s[2] * f) as Real],
                min: s.min,
                max: s.max,
                voxels: s.voxels,
                points: s.points as u32,
                mean_intensity: (s.si * f) as Real,
                time: (s.st * f) as Real,
            }
        }));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::LidarConfig;

    fn params(c: &LidarConfig) -> ClusterParams {
        ClusterParams {
            tolerance_xy: c.cluster_tolerance_m,
            tolerance_z: c.cluster_tolerance_z_m,
            min_size: c.min_cluster_size,
            max_size: c.max_cluster_size,
        }
    }

    /// A buoy's visible half-shell of voxels: radius `r` around (x, y), 0.1..h high, every 0.2 m.
    fn buoy(x: f32, y: f32, r: f32, h: f32, out: &mut Vec<Voxel>) {
        let mut z = 0.1;
        while z < h {
            for k in -3..=3 {
                let a = std::f32::consts::PI + k as f32 * 0.4; // the side facing the sensor at -x
                out.push(Voxel { p: [x + r * a.cos(), y + r * a.sin(), z], intensity: 60.0, time: 0.05, count: 2 });
            }
            z += 0.2;
        }
    }

    #[test]
    fn two_buoys_one_and_a_half_metres_apart_stay_two_clusters() {
        let mut v = Vec::new();
        buoy(20.0, 0.0, 0.45, 1.0, &mut v);
        buoy(20.0, 1.5, 0.45, 1.0, &mut v);
        let mut c = Clusterer::new(params(&LidarConfig::default()));
        let mut out = Vec::new();
        c.cluster(&v, &mut out);
        assert_eq!(out.len(), 2, "{out:?}");
        for (cl, y) in out.iter().zip([0.0, 1.5]) {
            assert!((cl.centroid[1] - y).abs() < 0.05 && cl.centroid[0] < 20.0, "{cl:?}");
            assert_eq!(cl.points, cl.voxels * 2);
            assert!((cl.height() - 0.9).abs() < 0.01 && cl.mean_intensity == 60.0);
            assert!(cl.min[0] >= 19.5 && cl.max[0] <= 20.0 && cl.max[1] - cl.min[1] > 0.5);
        }
        // With a loose tolerance they merge: the test can tell the difference.
        let loose = LidarConfig { cluster_tolerance_m: 1.2, ..Default::default() };
        Clusterer::new(params(&loose)).cluster(&v, &mut out);
        assert_eq!(out.len(), 1);
    }

    #[test]
    fn rings_a_metre_apart_on_one_buoy_are_one_cluster_and_sizes_filter() {
        let at = |z: f32| Voxel { p: [30.0, 0.0, z], intensity: 40.0, time: 0.0, count: 1 };
        let v = [at(0.3), at(1.35), Voxel { p: [50.0, 5.0, 1.0], ..at(0.0) }];
        let mut c = Clusterer::new(params(&LidarConfig::default()));
        let mut out = Vec::new();
        c.cluster(&v, &mut out);
        assert_eq!(out.len(), 2);
        assert_eq!(out[0].voxels, 2);
        assert!((out[0].centroid[2] - 0.825).abs() < 1e-5);
        let min2 = LidarConfig { min_cluster_size: 2, ..Default::default() };
        Clusterer::new(params(&min2)).cluster(&v, &mut out);
        assert_eq!(out.len(), 1);
        let max1 = LidarConfig { max_cluster_size: 1, ..Default::default() };
        Clusterer::new(params(&max1)).cluster(&v, &mut out);
        assert_eq!((out.len(), out[0].centroid[0]), (1, 50.0));
    }

    /// The components by brute force: every pair tested, labels by smallest member.
    fn brute_force(v: &[Voxel], p: &ClusterParams) -> Vec<usize> {
        let mut label: Vec<usize> = (0..v.len()).collect();
        let near = |a: &Voxel, b: &Voxel| {
            let (dx, dy) = (a.p[0] - b.p[0], a.p[1] - b.p[1]);
            dx * dx + dy * dy <= p.tolerance_xy * p.tolerance_xy && (a.p[2] - b.p[2]).abs() <= p.tolerance_z
        };
        loop {
            let mut changed = false;
            for i in 0..v.len() {
                for j in 0..v.len() {
                    if near(&v[i], &v[j]) && label[j] < label[i] {
                        label[i] = label[j];
                        changed = true;
                    }
                }
            }
            if !changed {
                return label;
            }
        }
    }

    #[test]
    fn the_grid_finds_exactly_the_brute_force_components() {
        // Random blobs and scatter, dense enough that cells join through every neighbour offset.
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut rnd = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 40) as f32 / (1u64 << 24) as f32
        };
        for trial in 0..20 {
            let mut v = Vec::new();
            for _ in 0..40 {
                let c = [rnd() * 30.0 - 15.0, rnd() * 30.0 - 15.0, rnd() * 4.0];
                let n = 1 + (rnd() * 8.0) as usize;
                for _ in 0..n {
                    let p = [c[0] + rnd() * 1.2, c[1] + rnd() * 1.2, c[2] + rnd() * 2.5];
                    v.push(Voxel { p, intensity: 10.0, time: 0.0, count: 1 + (rnd() * 3.0) as u32 });
                }
            }
            let p = ClusterParams {
                tolerance_xy: 0.3 + 0.1 * (trial % 5) as f32,
                tolerance_z: 0.5 + 0.3 * (trial % 3) as f32,
                min_size: 1,
                max_size: 100_000,
            };
            let label = brute_force(&v, &p);
            let mut want: Vec<(usize, u32, u32)> = Vec::new();
            for root in (0..v.len()).filter(|&i| label[i] == i) {
                let members = (0..v.len()).filter(|&i| label[i] == root);
                let (n, pts) = members.fold((0, 0), |(n, s), i| (n + 1, s + v[i].count));
                want.push((root, n, pts));
            }
            let mut out = Vec::new();
            let mut c = Clusterer::new(p);
            c.cluster(&v, &mut out);
            let got: Vec<(u32, u32)> = out.iter().map(|c| (c.voxels, c.points)).collect();
            let want_sizes: Vec<(u32, u32)> = want.iter().map(|w| (w.1, w.2)).collect();
            assert_eq!(got, want_sizes, "trial {trial}: clusters in order of their first voxel");
            let mut labels = Vec::new();
            c.labels(&mut labels);
            for (k, w) in want.iter().enumerate() {
                assert!((0..v.len()).all(|i| (label[i] == w.0) == (labels[i] == k as u32)), "trial {trial}: labels");
            }
            assert!(want.len() > 5 && want.len() < v.len(), "trial {trial}: {} components", want.len());
        }
    }

    #[test]
    fn a_long_chain_is_found_across_many_cells() {
        // 500 voxels 0.4 m apart in a line: one cluster, however the cells fall.
        let v: Vec<Voxel> =
            (0..500).map(|i| Voxel { p: [i as f32 * 0.4 - 100.0, 3.0, 0.5], count: 1, ..Default::default() }).collect();
        let mut out = Vec::new();
        let big = LidarConfig { max_cluster_size: 1000, ..Default::default() };
        Clusterer::new(params(&big)).cluster(&v, &mut out);
        assert_eq!(out.len(), 1);
        assert_eq!(out[0].voxels, 500);
    }
}
