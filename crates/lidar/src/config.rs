//! Every parameter of Algorithm 1 in one place, with its unit, range and default.
//!
//! The defaults (also in `data/lidar/algorithm1.toml`) work on the simulator's VLP-16 and on a
//! real one: the water's weak returns (intensity <= 12) and anything within 0.15 m of the water
//! surface are culled, and a buoy needs three consecutive sightings to become a feature.

pub use robotx_config::ConfigError;
use robotx_config::{Checks, Config, Range};
use serde::Deserialize;

/// The defaults as a file, embedded.
pub const ALGORITHM1_TOML: &str = include_str!("../../../data/lidar/algorithm1.toml");

/// Parameters of Algorithm 1 (steps 1-5).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LidarConfig {
    /// Eq. 1 `r_min`: slant range from the sensor below which points are the boat itself, m
    /// (range [`Self::RANGE_MIN_M`]; default 3.0: the WAM-V is 4.9 m long with the lidar near
    /// its centre).
    pub range_min_m: f32,
    /// Eq. 1 `r_max`, m (range [`Self::RANGE_MAX_M`], at least `range_min_m`; default 100, the
    /// VLP-16's rated range).
    pub range_max_m: f32,
    /// Eq. 1 `phi_min`: sector start, sensor azimuth from +x counter-clockwise, degrees
    /// (range [`Self::AZIMUTH_DEG`]; default -180, the whole turn).
    pub azimuth_min_deg: f32,
    /// Eq. 1 `phi_max`, degrees (range [`Self::AZIMUTH_DEG`]; default 180). With `azimuth_min_deg` >
    /// `azimuth_max_deg` the sector wraps through 180 (behind the sensor).
    pub azimuth_max_deg: f32,
    /// Eq. 1 `I_min`: points at or below this intensity are culled (range
    /// [`Self::INTENSITY_MIN`]; default 12: water returns are weaker).
    pub intensity_min: f32,
    /// Lowest height above the water in the level frame kept, m (range [`Self::Z_MIN_M`];
    /// default 0.15: water returns lie within a few cm of z = 0, waves included).
    pub z_min_m: f32,
    /// Highest height above the water kept, m (range [`Self::Z_MAX_M`], at least `z_min_m`;
    /// default 5.0: above the tallest course object).
    pub z_max_m: f32,
    /// Tilt of the sensor the height gate allows for, deg (range [`Self::TILT_MARGIN_DEG`];
    /// default 2.5): waves pitch and
    /// roll the boat by a few degrees, and without an attitude source a return at range `r`
    /// lands `r tan(tilt)` off its true height, so the gate widens by that (1.8 m at 40 m).
    /// The water's returns are still culled by their intensity.
    pub tilt_margin_deg: f32,
    /// Voxel edge, m (range [`Self::VOXEL_M`]; default 0.2).
    pub voxel_m: f32,
    /// Clustering tolerance in the horizontal plane: voxels closer than this join, m (range
    /// [`Self::CLUSTER_TOLERANCE_M`]; default 0.5, which keeps two buoys 1.5 m apart apart).
    pub cluster_tolerance_m: f32,
    /// Clustering tolerance in height, m (range [`Self::CLUSTER_TOLERANCE_Z_M`]; default 1.5).
    /// Larger than the horizontal
    /// one because a 16-beam lidar's rings are 2 deg apart: 1 m apart on a buoy 30 m away.
    pub cluster_tolerance_z_m: f32,
    /// Fewest voxels in a cluster (range [`Self::MIN_CLUSTER_SIZE`]; default 1: far buoys give
    /// one or two returns, and the persistence filter removes what is spurious).
    pub min_cluster_size: u32,
    /// Most voxels in a cluster; larger ones (shore, walls) are dropped (range
    /// [`Self::MAX_CLUSTER_SIZE`], at least `min_cluster_size`; default 20000).
    pub max_cluster_size: u32,
    /// Clusters at most this wide are taken for round objects (buoys): the lidar sees only
    /// their near face, so the centroid of the points lies `(2/pi) r` short of the centre
    /// (the mean of a half circle's arc), and is moved that far away from the sensor, m
    /// (range [`Self::ROUND_MAX_M`]; default 1.5; 0: no correction).
    pub round_max_m: f32,
    /// Persistence epsilon: a new centroid within this horizontal distance of a persistent
    /// one is the same object, m (range [`Self::EPSILON_M`]; default 1.5).
    pub epsilon_m: f32,
    /// `K_min`: persistent clusters with lifetime K > k_min are features (range
    /// [`Self::K_MIN`]; default 2).
    pub k_min: u32,
    /// Lifetime cap, so a long-seen cluster decays away in bounded time (range
    /// [`Self::K_MAX`], above `k_min`; default 20).
    pub k_max: u32,
    /// Lifetime lost per scan in which a persistent cluster is not seen (range
    /// [`Self::DECAY`]; default 1).
    pub decay: u32,
    /// A persistent cluster unseen this long is dropped whatever its lifetime, s (range
    /// [`Self::EXPIRY_S`]; default 10). A feature decays out within `k_max` scans; this is how long it is then
    /// remembered (dormant) so that it comes back with its id: a buoy hidden behind another,
    /// or out of the beams for a few seconds of roll, keeps one id.
    pub expiry_s: f64,
    /// Most persistent clusters (range [`Self::MAX_PERSISTENT`]; default 1024); new ones
    /// beyond are ignored.
    pub max_persistent: u32,
    /// Course boundary, ENU m, a simple polygon (either orientation); features outside are
    /// rejected (at least 3 vertices, or none). Empty: no boundary (default).
    pub boundary_enu_m: Vec<[f64; 2]>,
}

impl Default for LidarConfig {
    fn default() -> Self {
        Self {
            range_min_m: 3.0,
            range_max_m: 100.0,
            azimuth_min_deg: -180.0,
            azimuth_max_deg: 180.0,
            intensity_min: 12.0,
            z_min_m: 0.15,
            z_max_m: 5.0,
            tilt_margin_deg: 2.5,
            voxel_m: 0.2,
            cluster_tolerance_m: 0.5,
            cluster_tolerance_z_m: 1.5,
            min_cluster_size: 1,
            max_cluster_size: 20_000,
            round_max_m: 1.5,
            epsilon_m: 1.5,
            k_min: 2,
            k_max: 20,
            decay: 1,
            expiry_s: 10.0,
            max_persistent: 1024,
            boundary_enu_m: Vec::new(),
        }
    }
}

impl LidarConfig {
    /// Range of [`Self::range_min_m`], m.
    pub const RANGE_MIN_M: Range = Range::new(0.0, 50.0);
    /// Range of [`Self::range_max_m`], m.
    pub const RANGE_MAX_M: Range = Range::new(0.0, 300.0);
    /// Range of the sector's azimuths, degrees.
    pub const AZIMUTH_DEG: Range = Range::within(180.0);
    /// Range of [`Self::intensity_min`].
    pub const INTENSITY_MIN: Range = Range::new(0.0, 255.0);
    /// Range of [`Self::z_min_m`], m.
    pub const Z_MIN_M: Range = Range::new(-5.0, 10.0);
    /// Range of [`Self::z_max_m`], m.
    pub const Z_MAX_M: Range = Range::new(-5.0, 50.0);
    /// Range of [`Self::tilt_margin_deg`], degrees.
    pub const TILT_MARGIN_DEG: Range = Range::new(0.0, 10.0);
    /// Range of [`Self::voxel_m`], m.
    pub const VOXEL_M: Range = Range::new(0.01, 5.0);
    /// Range of [`Self::cluster_tolerance_m`], m.
    pub const CLUSTER_TOLERANCE_M: Range = Range::new(0.05, 10.0);
    /// Range of [`Self::cluster_tolerance_z_m`], m.
    pub const CLUSTER_TOLERANCE_Z_M: Range = Range::new(0.05, 20.0);
    /// Range of [`Self::min_cluster_size`].
    pub const MIN_CLUSTER_SIZE: Range = Range::new(1.0, 100_000.0);
    /// Range of [`Self::max_cluster_size`].
    pub const MAX_CLUSTER_SIZE: Range = Range::new(1.0, 1_000_000.0);
    /// Range of [`Self::round_max_m`], m.
    pub const ROUND_MAX_M: Range = Range::new(0.0, 5.0);
    /// Range of [`Self::epsilon_m`], m.
    pub const EPSILON_M: Range = Range::new(0.05, 20.0);
    /// Range of [`Self::k_min`].
    pub const K_MIN: Range = Range::new(0.0, 1000.0);
    /// Range of [`Self::k_max`].
    pub const K_MAX: Range = Range::new(1.0, 10_000.0);
    /// Range of [`Self::decay`].
    pub const DECAY: Range = Range::new(1.0, 10_000.0);
    /// Range of [`Self::expiry_s`], s.
    pub const EXPIRY_S: Range = Range::new(0.05, 600.0);
    /// Range of [`Self::max_persistent`].
    pub const MAX_PERSISTENT: Range = Range::new(1.0, 100_000.0);
}

impl Config for LidarConfig {
    const NAME: &'static str = "lidar config";

    fn check(&self, c: &mut Checks) {
        c.range("range_min_m", self.range_min_m, Self::RANGE_MIN_M);
        c.range("range_max_m", self.range_max_m, Self::RANGE_MAX_M.at_least(self.range_min_m.into()));
        c.range("azimuth_min_deg", self.azimuth_min_deg, Self::AZIMUTH_DEG);
        c.range("azimuth_max_deg", self.azimuth_max_deg, Self::AZIMUTH_DEG);
        c.range("intensity_min", self.intensity_min, Self::INTENSITY_MIN);
        c.range("z_min_m", self.z_min_m, Self::Z_MIN_M);
        c.range("z_max_m", self.z_max_m, Self::Z_MAX_M.at_least(self.z_min_m.into()));
        c.range("tilt_margin_deg", self.tilt_margin_deg, Self::TILT_MARGIN_DEG);
        c.range("voxel_m", self.voxel_m, Self::VOXEL_M);
        c.range("cluster_tolerance_m", self.cluster_tolerance_m, Self::CLUSTER_TOLERANCE_M);
        c.range("cluster_tolerance_z_m", self.cluster_tolerance_z_m, Self::CLUSTER_TOLERANCE_Z_M);
        c.range("min_cluster_size", self.min_cluster_size, Self::MIN_CLUSTER_SIZE);
        c.range(
            "max_cluster_size",
            self.max_cluster_size,
            Self::MAX_CLUSTER_SIZE.at_least(self.min_cluster_size.into()),
        );
        c.range("round_max_m", self.round_max_m, Self::ROUND_MAX_M);
        c.range("epsilon_m", self.epsilon_m, Self::EPSILON_M);
        c.range("k_min", self.k_min, Self::K_MIN);
        c.range("k_max", self.k_max, Self::K_MAX.at_least(f64::from(self.k_min) + 1.0));
        c.range("decay", self.decay, Self::DECAY);
        c.range("expiry_s", self.expiry_s, Self::EXPIRY_S);
        c.range("max_persistent", self.max_persistent, Self::MAX_PERSISTENT);
        let b = &self.boundary_enu_m;
        if !b.is_empty() && b.len() < 3 {
            c.refuse("boundary_enu_m", format!("{} vertices; a polygon needs at least 3 (or none)", b.len()));
        }
        if let Some(i) = b.iter().position(|v| !(v[0].is_finite() && v[1].is_finite())) {
            c.refuse(&format!("boundary_enu_m[{i}]"), format!("vertex {:?} is not finite", b[i]));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_file_holds_the_defaults() {
        let c = LidarConfig::from_toml_named("data/lidar/algorithm1.toml", ALGORITHM1_TOML).unwrap();
        assert_eq!(c, LidarConfig::default());
        assert_eq!(LidarConfig::from_toml_str("").unwrap(), LidarConfig::default(), "every key has its default");
    }

    #[test]
    fn bad_values_and_unknown_keys_are_refused_by_line_and_field() {
        for (text, line, field) in [
            ("voxel_m = 0.0", 1, "voxel_m"),
            ("k_min = 5\nk_max = 5", 2, "k_max"),
            ("boundary_enu_m = [[0.0, 0.0], [1.0, 0.0]]", 1, "boundary_enu_m"),
            ("boundary_enu_m = [[0.0, 0.0], [1.0, 0.0],\n  [1.0, inf]]", 2, "boundary_enu_m[2]"),
            ("range_min_m = 3.0\nvoxel_size = 0.2", 2, "voxel_size"),
            ("range_max_m = nan", 1, "range_max_m"),
            ("range_min_m = 20.0\nrange_max_m = 10.0", 2, "range_max_m"),
        ] {
            robotx_config::refusal::<LidarConfig>(text, line, field).unwrap();
        }
        let e = LidarConfig::from_toml_str("# Algorithm 1\nvoxel_m = 7").unwrap_err();
        assert_eq!(e.to_string(), "lidar config: line 2, field `voxel_m`: 7 is outside 0.01..=5");
        // A bound in f32 is the bound written.
        assert!(LidarConfig::from_toml_str("voxel_m = 0.01").is_ok());
    }
}
