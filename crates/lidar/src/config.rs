//! Every parameter of Algorithm 1 in one place, with its unit, range and default.
//!
//! The defaults (also in `data/lidar/algorithm1.toml`) work on the simulator's VLP-16 and on a
//! real one: the water's weak returns (intensity <= 12) and anything within 0.15 m of the water
//! surface are culled, and a buoy needs three consecutive sightings to become a feature.

use serde::Deserialize;
use std::path::Path;

/// The defaults as a file, embedded.
pub const ALGORITHM1_TOML: &str = include_str!("../../../data/lidar/algorithm1.toml");

/// Why a configuration was refused.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// A value outside its range; `field` names it.
    #[error("lidar config: {field}: {reason}")]
    Invalid {
        /// The field's name.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// Not TOML, or unknown or mistyped keys.
    #[error("lidar config: {0}")]
    Parse(#[from] toml::de::Error),
    /// The file could not be read.
    #[error("lidar config: {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The error.
        source: std::io::Error,
    },
}

/// Parameters of Algorithm 1 (steps 1-5).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LidarConfig {
    /// Eq. 1 `r_min`: slant range from the sensor below which points are the boat itself, m
    /// (0..50; default 3.0: the WAM-V is 4.9 m long with the lidar near its centre).
    pub range_min_m: f32,
    /// Eq. 1 `r_max`, m (range_min_m..300; default 100, the VLP-16's rated range).
    pub range_max_m: f32,
    /// Eq. 1 `phi_min`: sector start, sensor azimuth from +x counter-clockwise, degrees
    /// (-180..180; default -180, the whole turn).
    pub azimuth_min_deg: f32,
    /// Eq. 1 `phi_max`, degrees (-180..180; default 180). With `azimuth_min_deg` >
    /// `azimuth_max_deg` the sector wraps through 180 (behind the sensor).
    pub azimuth_max_deg: f32,
    /// Eq. 1 `I_min`: points at or below this intensity are culled (0..255; default 12: water
    /// returns are weaker).
    pub intensity_min: f32,
    /// Lowest height above the water in the level frame kept, m (-5..10; default 0.15: water
    /// returns lie within a few cm of z = 0, waves included).
    pub z_min_m: f32,
    /// Highest height above the water kept, m (z_min_m..50; default 5.0: above the tallest
    /// course object).
    pub z_max_m: f32,
    /// Tilt of the sensor the height gate allows for, deg (0..10; default 2.5): waves pitch and
    /// roll the boat by a few degrees, and without an attitude source a return at range `r`
    /// lands `r tan(tilt)` off its true height, so the gate widens by that (1.8 m at 40 m).
    /// The water's returns are still culled by their intensity.
    pub tilt_margin_deg: f32,
    /// Voxel edge, m (0.01..5; default 0.2).
    pub voxel_m: f32,
    /// Clustering tolerance in the horizontal plane: voxels closer than this join, m (0.05..10;
    /// default 0.5, which keeps two buoys 1.5 m apart apart).
    pub cluster_tolerance_m: f32,
    /// Clustering tolerance in height, m (0.05..20; default 1.5). Larger than the horizontal
    /// one because a 16-beam lidar's rings are 2 deg apart: 1 m apart on a buoy 30 m away.
    pub cluster_tolerance_z_m: f32,
    /// Fewest voxels in a cluster (1..100000; default 1: far buoys give one or two returns,
    /// and the persistence filter removes what is spurious).
    pub min_cluster_size: u32,
    /// Most voxels in a cluster; larger ones (shore, walls) are dropped (min..1000000; default
    /// 20000).
    pub max_cluster_size: u32,
    /// Clusters at most this wide are taken for round objects (buoys): the lidar sees only
    /// their near face, so the centroid of the points lies `(2/pi) r` short of the centre
    /// (the mean of a half circle's arc), and is moved that far away from the sensor, m
    /// (0..5; default 1.5; 0: no correction).
    pub round_max_m: f32,
    /// Persistence epsilon: a new centroid within this horizontal distance of a persistent
    /// one is the same object, m (0.05..20; default 1.5).
    pub epsilon_m: f32,
    /// `K_min`: persistent clusters with lifetime K > k_min are features (0..1000; default 2).
    pub k_min: u32,
    /// Lifetime cap, so a long-seen cluster decays away in bounded time (k_min+1..10000;
    /// default 20).
    pub k_max: u32,
    /// Lifetime lost per scan in which a persistent cluster is not seen (1..10000; default 1).
    pub decay: u32,
    /// A persistent cluster unseen this long is dropped whatever its lifetime, s (0.05..600;
    /// default 10). A feature decays out within `k_max` scans; this is how long it is then
    /// remembered (dormant) so that it comes back with its id: a buoy hidden behind another,
    /// or out of the beams for a few seconds of roll, keeps one id.
    pub expiry_s: f64,
    /// Most persistent clusters (1..100000; default 1024); new ones beyond are ignored.
    pub max_persistent: u32,
    /// Course boundary, ENU m, a simple polygon (either orientation); features outside are
    /// rejected. Empty: no boundary (default).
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

/// `v` finite and within `lo..=hi`, or an error naming `field`.
pub(crate) fn check(field: &'static str, v: f64, lo: f64, hi: f64) -> Result<(), ConfigError> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(ConfigError::Invalid { field, reason: format!("{v} is outside {lo}..={hi}") })
    }
}

impl LidarConfig {
    /// Parses and validates TOML.
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        let c: LidarConfig = toml::from_str(text)?;
        c.validate()?;
        Ok(c)
    }

    /// Reads, parses and validates a file.
    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| ConfigError::Io { path: path.display().to_string(), source })?;
        Self::from_toml_str(&text)
    }

    /// Checks every value against its range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check("range_min_m", self.range_min_m as f64, 0.0, 50.0)?;
        check("range_max_m", self.range_max_m as f64, self.range_min_m as f64, 300.0)?;
        check("azimuth_min_deg", self.azimuth_min_deg as f64, -180.0, 180.0)?;
        check("azimuth_max_deg", self.azimuth_max_deg as f64, -180.0, 180.0)?;
        check("intensity_min", self.intensity_min as f64, 0.0, 255.0)?;
        check("z_min_m", self.z_min_m as f64, -5.0, 10.0)?;
        check("z_max_m", self.z_max_m as f64, self.z_min_m as f64, 50.0)?;
        check("tilt_margin_deg", self.tilt_margin_deg as f64, 0.0, 10.0)?;
        check("voxel_m", self.voxel_m as f64, 0.01, 5.0)?;
        check("cluster_tolerance_m", self.cluster_tolerance_m as f64, 0.05, 10.0)?;
        check("cluster_tolerance_z_m", self.cluster_tolerance_z_m as f64, 0.05, 20.0)?;
        check("min_cluster_size", self.min_cluster_size as f64, 1.0, 100_000.0)?;
        check("max_cluster_size", self.max_cluster_size as f64, self.min_cluster_size as f64, 1_000_000.0)?;
        check("round_max_m", self.round_max_m as f64, 0.0, 5.0)?;
        check("epsilon_m", self.epsilon_m as f64, 0.05, 20.0)?;
        check("k_min", self.k_min as f64, 0.0, 1000.0)?;
        check("k_max", self.k_max as f64, self.k_min as f64 + 1.0, 10_000.0)?;
        check("decay", self.decay as f64, 1.0, 10_000.0)?;
        check("expiry_s", self.expiry_s, 0.05, 600.0)?;
        check("max_persistent", self.max_persistent as f64, 1.0, 100_000.0)?;
        if !self.boundary_enu_m.is_empty() {
            if self.boundary_enu_m.len() < 3 {
                return Err(ConfigError::Invalid {
                    field: "boundary_enu_m",
                    reason: format!("{} vertices; a polygon needs at least 3 (or none)", self.boundary_enu_m.len()),
                });
            }
            if let Some(v) = self.boundary_enu_m.iter().find(|v| !(v[0].is_finite() && v[1].is_finite())) {
                return Err(ConfigError::Invalid {
                    field: "boundary_enu_m",
                    reason: format!("vertex {v:?} is not finite"),
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_file_holds_the_defaults() {
        assert_eq!(LidarConfig::from_toml_str(ALGORITHM1_TOML).unwrap(), LidarConfig::default());
    }

    #[test]
    fn bad_values_and_unknown_keys_are_refused_by_name() {
        let e = LidarConfig::from_toml_str("voxel_m = 0.0").unwrap_err();
        assert!(e.to_string().contains("voxel_m"), "{e}");
        let e = LidarConfig::from_toml_str("k_min = 5\nk_max = 5").unwrap_err();
        assert!(e.to_string().contains("k_max"), "{e}");
        let e = LidarConfig::from_toml_str("boundary_enu_m = [[0.0, 0.0], [1.0, 0.0]]").unwrap_err();
        assert!(e.to_string().contains("boundary_enu_m"), "{e}");
        let e = LidarConfig::from_toml_str("voxel_size = 0.2").unwrap_err();
        assert!(e.to_string().contains("voxel_size"), "{e}");
        let e = LidarConfig::from_toml_str("range_max_m = nan").unwrap_err();
        assert!(e.to_string().contains("range_max_m"), "{e}");
    }
}
