//! Inputs for the tracking benches and the comparison with parry (shared with
//! `tests/parry.rs`): lidar feature lists, the tracks' histories the tracker builds from them,
//! and the gap queries the obstacle manager makes on those histories. Beside them, the same
//! hulls, support values and gaps computed with `parry2d-f64`, as the tracker would with it.
#![allow(dead_code)]

use parry2d_f64::math::{Pose, Vector};
use parry2d_f64::query::gjk::VoronoiSimplex;
use parry2d_f64::query::{self, details::distance_support_map_support_map_with_params};
use parry2d_f64::shape::{SharedShape, SupportMap};
use robotx_msgs::{Feature, FeatureList, Point2, Stamp};
use robotx_tracking::obstacle::{SIDES, directions, gap_from, support_values};
use robotx_tracking::{ObstacleManager, ObstacleParams, Tracker, TrackerParams};

/// The tracking bench's field, cycle `k`: 200 buoys on a jittered 5 m grid, drifting.
pub fn grid_cycle(k: u64) -> FeatureList {
    let mut l = FeatureList { stamp: Stamp((k as i64) * 100_000_000), ..Default::default() };
    for i in 0..200u32 {
        let (gx, gy) = ((i % 20) as f64 * 5.0, (i / 20) as f64 * 5.0);
        let j = ((i as u64 * 7919 + k * 104_729) % 1000) as f64 / 1000.0 - 0.5;
        let drift = 0.3 * ((k as f64) * 0.01 + i as f64).sin();
        let f = Feature {
            id: i + 1,
            position: Point2 { x: gx + drift + 0.1 * j, y: gy + 0.1 * j },
            extent: [0.6, 0.6, 1.1],
            ..Default::default()
        };
        let _ = l.features.push(f);
    }
    l
}

/// A small deterministic generator (PCG-style LCG), uniform in `[0, 1)`.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A moored buoy: anchor, swing amplitude (m) and angular rate (rad/s), phases, half-size.
struct Mooring {
    anchor: [f64; 2],
    amp: f64,
    rate: f64,
    phase: [f64; 2],
    size: f32,
}

/// An obstacle field as the lidar reports it: 8 gates of two buoys with 4 m of water between
/// them, 40 buoys at least 2.5 m apart over 60 x 40 m, and 4 pairs 2.2 m apart. Each swings on
/// its mooring (0.3-0.8 m, 10-20 s), its centroid jitters by up to 0.15 m a scan, and one scan
/// in ten misses it.
pub struct Moored {
    buoys: Vec<Mooring>,
    rng: Lcg,
}

impl Moored {
    /// The field from `seed`.
    pub fn new(seed: u64) -> Self {
        let mut rng = Lcg(seed);
        let mut anchors: Vec<([f64; 2], f32)> = Vec::new();
        for g in 0..8 {
            let (x, y) = (10.0 + 12.0 * (g % 4) as f64, -30.0 + 60.0 * (g / 4) as f64);
            anchors.push(([x, y], 0.65));
            anchors.push(([x, y + 4.65], 0.65));
        }
        while anchors.len() < 16 + 40 {
            let p = [rng.next() * 60.0, -20.0 + rng.next() * 40.0];
            if anchors.iter().all(|(q, _)| (q[0] - p[0]).hypot(q[1] - p[1]) >= 2.5) {
                anchors.push((p, if rng.next() < 0.2 { 1.0 } else { 0.65 }));
            }
        }
        for k in 0..4 {
            let (x, y) = (70.0 + 8.0 * k as f64, 0.0);
            anchors.push(([x, y], 0.65));
            anchors.push(([x + 2.2, y], 0.65));
        }
        let buoys = anchors
            .into_iter()
            .map(|(anchor, size)| Mooring {
                anchor,
                amp: 0.3 + 0.5 * rng.next(),
                rate: std::f64::consts::TAU / (10.0 + 10.0 * rng.next()),
                phase: [rng.next() * 6.3, rng.next() * 6.3],
                size,
            })
            .collect();
        Self { buoys, rng }
    }

    /// The features of scan `k` (0.1 s apart); lidar ids are the buoys' own.
    pub fn cycle(&mut self, k: u64) -> FeatureList {
        let t = k as f64 * 0.1;
        let mut l = FeatureList { stamp: Stamp((k as i64) * 100_000_000), ..Default::default() };
        for (i, b) in self.buoys.iter().enumerate() {
            let (jx, jy, miss) = (self.rng.next() - 0.5, self.rng.next() - 0.5, self.rng.next() < 0.1);
            if miss {
                continue;
            }
            let x = b.anchor[0] + b.amp * (b.rate * t + b.phase[0]).sin() + 0.3 * jx;
            let y = b.anchor[1] + b.amp * (0.7 * b.rate * t + b.phase[1]).cos() + 0.3 * jy;
            let f = Feature {
                id: i as u32 + 1,
                position: Point2 { x, y },
                extent: [b.size, b.size, 1.1],
                ..Default::default()
            };
            let _ = l.features.push(f);
        }
        l
    }
}

/// One cycle's inputs: every track's history, and the gap queries `(i, j, v0)` on them.
pub struct Snapshot {
    pub clouds: Vec<Vec<[f64; 2]>>,
    pub queries: Vec<(usize, usize, [f64; 2])>,
}

/// The tracker run over `cycles` feature lists, a snapshot taken after each cycle in `at`.
pub fn snapshots(mut cycle: impl FnMut(u64) -> FeatureList, cycles: u64, at: &[u64]) -> Vec<Snapshot> {
    let mut tracker = Tracker::new(TrackerParams::default());
    let mut om = ObstacleManager::new(ObstacleParams::default());
    let mut out = Vec::new();
    for k in 0..cycles {
        tracker.update(&cycle(k));
        if at.contains(&k) {
            let tracks = tracker.tracks();
            out.push(Snapshot {
                clouds: tracks.iter().map(|t| t.history().to_vec()).collect(),
                queries: om.gap_queries(tracks),
            });
        }
    }
    out
}

/// The two scenes: the bench's grid after 40 cycles, and the moored field at 4, 8, ... 20 s.
pub fn scenes() -> Vec<(&'static str, Vec<Snapshot>)> {
    let grid = snapshots(grid_cycle, 40, &[39]);
    let mut field = Moored::new(7);
    let moored = snapshots(|k| field.cycle(k), 200, &[39, 79, 119, 159, 199]);
    vec![("grid", grid), ("moored", moored)]
}

/// Ours: the support values of every cloud.
pub fn ours_support(clouds: &[Vec<[f64; 2]>]) -> Vec<[f64; SIDES]> {
    clouds.iter().map(|c| support_values(c)).collect()
}

/// Ours: every query's gap (`None`: touching or overlapping).
pub fn ours_gaps(s: &Snapshot) -> Vec<Option<f64>> {
    s.queries.iter().map(|&(i, j, v0)| gap_from(&s.clouds[i], &s.clouds[j], v0)).collect()
}

/// A track's hull as parry holds it: a convex polygon, or a segment or point when the
/// positions are collinear or one. `None` with no position.
pub struct ParryHull {
    pub pose: Pose,
    pub shape: SharedShape,
}

impl ParryHull {
    /// The hull of `pts` (finite positions, as the tracker keeps them).
    pub fn new(pts: &[Vector]) -> Option<Self> {
        let first = *pts.first()?;
        // parry's hull asserts two distinct points.
        let far = pts
            .iter()
            .copied()
            .max_by(|a, b| (*a - first).length_squared().total_cmp(&(*b - first).length_squared()))?;
        if far == first {
            return Some(Self { pose: Pose::from_translation(first), shape: SharedShape::ball(0.0) });
        }
        if let Some(shape) = SharedShape::convex_hull(pts) {
            return Some(Self { pose: Pose::IDENTITY, shape });
        }
        // Collinear: the segment between the extremes along the line.
        let d = far - first;
        let lo = pts.iter().copied().min_by(|a, b| a.dot(d).total_cmp(&b.dot(d)))?;
        let hi = pts.iter().copied().max_by(|a, b| a.dot(d).total_cmp(&b.dot(d)))?;
        Some(Self { pose: Pose::IDENTITY, shape: SharedShape::segment(lo, hi) })
    }

    /// `h(u) = max p . u` over the hull, along each of [`directions`].
    pub fn support(&self) -> [f64; SIDES] {
        let dirs = directions();
        let Some(map) = self.shape.as_support_map() else { return [f64::NAN; SIDES] };
        dirs.map(|u| {
            let u = Vector::new(u[0], u[1]);
            map.support_point(&self.pose, u).dot(u)
        })
    }

    /// The distance to `other` (0 when they touch or overlap; `None` if parry cannot tell).
    pub fn distance(&self, other: &Self) -> Option<f64> {
        query::distance(&self.pose, &*self.shape, &other.pose, &*other.shape).ok().map(|d| d.distance)
    }

    /// Whether the two hulls intersect.
    pub fn intersects(&self, other: &Self) -> Option<bool> {
        query::intersection_test(&self.pose, &*self.shape, &other.pose, &*other.shape).ok().map(|i| i.intersecting)
    }
}

/// The clouds as parry's vectors (a tracker using parry would keep them so).
pub fn to_parry(clouds: &[Vec<[f64; 2]>]) -> Vec<Vec<Vector>> {
    clouds.iter().map(|c| c.iter().map(|p| Vector::new(p[0], p[1])).collect()).collect()
}

/// Parry: every cloud's hull, then its support values.
pub fn parry_hulls(clouds: &[Vec<Vector>]) -> Vec<Option<ParryHull>> {
    clouds.iter().map(|c| ParryHull::new(c)).collect()
}

/// Parry: every query's distance between the hulls.
pub fn parry_gaps(hulls: &[Option<ParryHull>], queries: &[(usize, usize, [f64; 2])]) -> Vec<Option<f64>> {
    queries
        .iter()
        .map(|&(i, j, _)| match (&hulls[i], &hulls[j]) {
            (Some(a), Some(b)) => a.distance(b),
            _ => None,
        })
        .collect()
}

/// A point cloud as a parry support map (its hull, never built).
pub struct Cloud<'a>(pub &'a [Vector]);

impl SupportMap for Cloud<'_> {
    fn local_support_point(&self, dir: Vector) -> Vector {
        parry2d_f64::utils::point_cloud_support_point(dir, self.0)
    }
}

/// Parry's GJK on the clouds themselves, started as ours is (towards `-v0`).
pub fn parry_gjk_gaps(clouds: &[Vec<Vector>], queries: &[(usize, usize, [f64; 2])]) -> Vec<f64> {
    let mut simplex = VoronoiSimplex::new();
    queries
        .iter()
        .map(|&(i, j, v0)| {
            let dir = Some(Vector::new(-v0[0], -v0[1]));
            distance_support_map_support_map_with_params(
                &Pose::IDENTITY,
                &Cloud(&clouds[i]),
                &Cloud(&clouds[j]),
                &mut simplex,
                dir,
            )
        })
        .collect()
}
