//! Algorithm 1, steps 1-5, on one scan: cull, voxel grid, clustering, world frame and boundary,
//! persistent list. Buffers live here and are reused, so after the first scans a scan
//! allocates nothing.

use crate::cluster::{Cluster, ClusterParams, Clusterer};
use crate::config::{ConfigError, LidarConfig};
use crate::cull::{CullParams, cull_into};
use crate::grid::Bounds;
use crate::math::{LevelPoint, Real, Transform};
use crate::persist::{Observation, PersistParams, PersistentList};
use crate::voxel::{Voxel, VoxelGrid};
use crate::world::{LEVEL, extent_to_world, inside_boundary, to_world};
use robotx_config::Config as _;
use robotx_msgs::{Feature, FeatureList, LidarPoint, Mount, Point2, Stamp};
use robotx_nav::NavPose;

/// What one scan came to, step by step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ScanStats {
    /// Points in the scan.
    pub points: u32,
    /// Points past the cull.
    pub culled: u32,
    /// Occupied voxels.
    pub voxels: u32,
    /// Clusters of allowed size.
    pub clusters: u32,
    /// Clusters outside the course boundary.
    pub outside: u32,
    /// Features (active persistent clusters) after the scan.
    pub features: u32,
}

/// Algorithm 1's state: the configuration, the work buffers, the persistent cluster list.
#[derive(Debug)]
pub struct Detector {
    config: LidarConfig,
    cull: CullParams,
    grid: VoxelGrid,
    clusterer: Clusterer,
    list: PersistentList,
    /// Culled points at the front, scratch behind (kept at the largest scan's size).
    culled: Vec<LevelPoint>,
    voxels: Vec<Voxel>,
    clusters: Vec<Cluster>,
    observations: Vec<Observation>,
}

impl Detector {
    /// A detector for a validated `config`.
    pub fn new(config: LidarConfig) -> Result<Self, ConfigError> {
        config.validate()?;
        let clusterer = Clusterer::new(ClusterParams {
            tolerance_xy: config.cluster_tolerance_m,
            tolerance_z: config.cluster_tolerance_z_m,
            min_size: config.min_cluster_size,
            max_size: config.max_cluster_size,
        });
        let list = PersistentList::new(PersistParams {
            epsilon_m: config.epsilon_m as f64,
            k_min: config.k_min,
            k_max: config.k_max,
            decay: config.decay,
            expiry_s: config.expiry_s,
            max_entries: config.max_persistent as usize,
        });
        Ok(Self {
            cull: CullParams::new(&config),
            grid: VoxelGrid::new(config.voxel_m),
            clusterer,
            list,
            culled: Vec::new(),
            voxels: Vec::new(),
            clusters: Vec::new(),
            observations: Vec::new(),
            config,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &LidarConfig {
        &self.config
    }

    /// Runs steps 1-5 on the scan `points` (sensor frame, first firing at `stamp`) taken by a
    /// sensor on `mount`, with the vehicle at `pose` (extrapolated to each cluster's time).
    pub fn process(&mut self, stamp: Stamp, points: &[LidarPoint], mount: &Mount, pose: &NavPose) -> ScanStats {
        let level = Transform::level_from_sensor(mount, LEVEL.0, LEVEL.1);
        if self.culled.len() < points.len() {
            self.culled.resize(points.len(), LevelPoint::default());
        }
        let mut bounds = Bounds::EMPTY;
        let culled = cull_into(points, &self.cull, &level, &mut self.culled, &mut bounds);
        self.grid.downsample_within(&self.culled[..culled], &bounds, &mut self.voxels);
        self.clusterer.cluster_within(&self.voxels, &bounds, &mut self.clusters);
        self.observations.clear();
        let mut outside = 0;
        for c in &self.clusters {
            let t = Stamp(stamp.0 + (c.time as f64 * 1e9) as i64);
            let at = pose.at(t);
            let d = [c.max[0] - c.min[0], c.max[1] - c.min[1], c.max[2] - c.min[2]];
            let position = to_world(&at, round_centre(c.centroid, d, self.config.round_max_m));
            if !inside_boundary(&self.config.boundary_enu_m, position) {
                outside += 1;
                continue;
            }
            self.observations.push(Observation {
                position,
                z: c.centroid[2],
                extent: extent_to_world(at.yaw, d),
                height: c.height(),
                points: c.points,
                mean_intensity: c.mean_intensity,
                stamp: t,
            });
        }
        let scan_end = self.observations.iter().map(|o| o.stamp).max().unwrap_or(stamp).max(stamp);
        self.list.update(&self.observations, scan_end);
        ScanStats {
            points: points.len() as u32,
            culled: culled as u32,
            voxels: self.voxels.len() as u32,
            clusters: self.clusters.len() as u32,
            outside,
            features: self.list.features().count() as u32,
        }
    }

    /// This scan's clusters, level frame.
    pub fn clusters(&self) -> &[Cluster] {
        &self.clusters
    }

    /// This scan's occupied voxels, level frame.
    pub fn voxels(&self) -> &[Voxel] {
        &self.voxels
    }

    /// Writes into `out` each of this scan's voxels' cluster (an index into [`Self::clusters`],
    /// or `u32::MAX` for a voxel in no cluster of allowed size).
    pub fn voxel_labels(&self, out: &mut Vec<u32>) {
        self.clusterer.labels(out);
    }

    /// The persistent cluster list.
    pub fn persistent(&self) -> &PersistentList {
        &self.list
    }

    /// Writes the features (persistent clusters past `K_min`, inside the boundary) into `out`,
    /// stamped `stamp`; at most [`robotx_msgs::MAX_FEATURES`], oldest ids first.
    pub fn features(&self, stamp: Stamp, out: &mut FeatureList) {
        out.stamp = stamp;
        out.features.clear();
        let k_max = self.config.k_max.max(1) as f32;
        for e in self.list.features() {
            let o = &e.last;
            let f = Feature {
                id: e.id,
                stamp: o.stamp,
                position: Point2 { x: o.position[0], y: o.position[1] },
                z: o.z,
                extent: o.extent,
                height: o.height,
                point_count: o.points,
                mean_intensity: o.mean_intensity,
                hits: e.lifetime,
                confidence: (e.lifetime as f32 / k_max).min(1.0),
                ..Default::default()
            };
            if out.features.push(f).is_err() {
                break;
            }
        }
    }
}

/// The centre of a round object from the centroid of the points on its near face, in the
/// level frame (the sensor at the origin): a cluster at most `round_max` wide, of width `w`
/// across, moves `(2/pi)(w/2)` further from the sensor. The points of a cylinder of radius
/// `r` seen from afar lie on its near half circle, whose arc's mean is `(2/pi) r` from the
/// centre.
fn round_centre(c: [Real; 3], extent: [Real; 3], round_max: f32) -> [Real; 3] {
    let w = extent[0].max(extent[1]);
    let range = c[0].hypot(c[1]);
    if round_max <= 0.0 || w > round_max as Real || range < 1e-3 {
        return c;
    }
    let shift = std::f32::consts::FRAC_2_PI * 0.5 * w / range;
    [c[0] * (1.0 + shift), c[1] * (1.0 + shift), c[2]]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A buoy at sensor-frame (x, y): a few strong points from 0.2 m to 1 m above the water.
    fn scan_with_buoys(buoys: &[[f32; 2]], mount_z: f32) -> Vec<LidarPoint> {
        let mut pts = Vec::new();
        for b in buoys {
            for k in 0..5 {
                let z = 0.2 + 0.2 * k as f32 - mount_z;
                pts.push(LidarPoint { x: b[0], y: b[1] + 0.05 * k as f32, z, intensity: 80.0, ..Default::default() });
            }
        }
        // Water all around, weak, at z = 0.
        for i in 0..200 {
            let a = i as f32 * 0.031;
            let r = 5.0 + (i % 37) as f32;
            pts.push(LidarPoint { x: r * a.cos(), y: r * a.sin(), z: -mount_z, intensity: 6.0, ..Default::default() });
        }
        pts
    }

    #[test]
    fn buoys_become_features_on_the_third_scan_in_world_coordinates_and_the_boundary_rejects() {
        let mount = Mount { z: 1.8, ..Default::default() };
        let boundary = vec![[0.0, 0.0], [100.0, 0.0], [100.0, 100.0], [0.0, 100.0]];
        let mut d = Detector::new(LidarConfig { boundary_enu_m: boundary, ..Default::default() }).unwrap();
        // Facing north from (50, 10): buoys 20 m ahead (inside) and 45 m to starboard (outside).
        let pose = NavPose { x: 50.0, y: 10.0, yaw: std::f64::consts::FRAC_PI_2, ..Default::default() };
        let scan = scan_with_buoys(&[[20.0, 0.0], [0.0, -55.0], [20.0, 1.5]], 1.8);
        let mut list = FeatureList::default();
        for k in 0..3 {
            let stats = d.process(Stamp(k * 100_000_000), &scan, &mount, &pose);
            assert_eq!((stats.culled, stats.clusters, stats.outside), (15, 3, 1));
            d.features(Stamp(k * 100_000_000), &mut list);
            assert_eq!(list.features.len(), if k == 2 { 2 } else { 0 });
        }
        for f in list.features.iter() {
            // The points' centroid is 20 m ahead; a round object's centre lies (2/pi) r
            // further, r half the width across (east here).
            let shift = std::f64::consts::FRAC_2_PI * 0.5 * f.extent[0] as f64;
            assert!(shift > 0.04 && (f.position.y - 30.0 - shift).abs() < 1e-3, "{f:?}");
            assert!((f.position.x - 50.0).abs() < 0.2 || (f.position.x - 48.4).abs() < 0.2, "{f:?}");
            assert!((f.height - 1.0).abs() < 1e-5 && f.hits == 3 && f.point_count == 5);
        }
    }
}
