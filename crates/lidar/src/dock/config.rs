//! Every parameter of the dock fitter in one place, with its unit, range and default.
//!
//! The defaults (also in `data/lidar/dock.toml`) are the RobotX dock's public design (the
//! catalogue kind `dock`), Algorithm 1's cull with a height gate for the dock, and the fit's
//! thresholds, tuned on the simulator's VLP-16 (random courses, seeds 1-12).

use crate::config::{ConfigError, LidarConfig, check};
use crate::cull::CullParams;
use serde::Deserialize;
use std::path::Path;

/// The defaults as a file, embedded.
pub const DOCK_TOML: &str = include_str!("../../../../data/lidar/dock.toml");

/// A box standing on the water, in the dock frame.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    /// Footprint centre (x, y), m (each within +-100).
    pub centre_m: [f64; 2],
    /// Size along x and y, m (0.01..100).
    pub size_m: [f64; 2],
    /// Height above the water, m (0.05..10).
    pub height_m: f64,
}

/// A placard board, facing -x of the dock frame.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlacardSpec {
    /// Centre of the board's footprint (x, y), m (each within +-100).
    pub centre_m: [f64; 2],
    /// Width along y, m (0.1..20).
    pub width_m: f64,
    /// Thickness along x, m (0.005..2).
    pub thickness_m: f64,
    /// Bottom edge above the water, m (0..10).
    pub bottom_m: f64,
    /// Top edge above the water, m (bottom_m+0.05..20).
    pub top_m: f64,
}

/// The dock's shape in its own frame: origin at the middle bay's mouth, +x into the bays.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ModelConfig {
    /// The boxes (fingers, back wall), 1..32 of them. Default: four fingers 6 x 2 x 0.4 m at
    /// (3, -9), (3, -3), (3, 3), (3, 9) and the wall 2 x 20 x 0.4 m at (7, 0).
    pub boxes: Vec<BoxSpec>,
    /// The placard boards, 0..4. Default: 2 m wide, 0.05 m thick, 0..3 m, at (6, -6), (6, 0),
    /// (6, 6).
    pub placards: Vec<PlacardSpec>,
    /// Bay centres, m, numbered from -y, 0..4. Default (3, -6), (3, 0), (3, 6).
    pub bays_m: Vec<[f64; 2]>,
}

/// Algorithm 1's cull ([`crate::cull`]) before the fit, with the dock's height gate.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CullConfig {
    /// Slant range below which points are the boat itself, m (0..50; default 3.0).
    pub range_min_m: f32,
    /// Slant range beyond which points are dropped, m (range_min_m..300; default 80: past the
    /// 70 m at which the node starts fitting).
    pub range_max_m: f32,
    /// Points at or below this intensity are culled (0..255; default 12: water).
    pub intensity_min: f32,
    /// Lowest height above the water kept, m (-5..10; default 0.15).
    pub z_min_m: f32,
    /// Highest height above the water kept, m (z_min_m..50; default 3.5: the boards' tops are
    /// at 3 m).
    pub z_max_m: f32,
    /// Tilt the gate allows for, deg (0..10; default 2.5): the gate widens by `r tan(tilt)`.
    pub tilt_margin_deg: f32,
}

/// The fit's parameters.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FitConfig {
    /// Points farther than this outside the docking area are dropped, m (0..100; default 5).
    pub area_margin_m: f64,
    /// A valid fit's dock centre is at most this far outside the docking area, m (0..100;
    /// default 2).
    pub inside_area_m: f64,
    /// Points are thinned to one centroid per square cell this wide, m (0.01..1; default 0.1):
    /// a board's rings stack up on one line, and would outweigh the low faces.
    pub thin_m: f64,
    /// Most thinned points used; more are strided down, (50..100000; default 1200).
    pub max_points: u32,
    /// A point is surely no lower than its height less this and the tilt's share, m (0..5;
    /// default 0.1, for the heave and the waves); a point surely above a face's top is not on
    /// it, so a board's upper rings cannot slide along the wall 2.5 cm behind it.
    pub height_margin_m: f64,
    /// The boat's unknown tilt the height test allows for, deg (0..10; default 2.5): a point at
    /// range `r` may be `r tan(tilt)` off its height.
    pub tilt_margin_deg: f64,
    /// Huber scale of the residuals, m (0.005..1; default 0.1).
    pub huber_m: f64,
    /// Gate of the last Gauss-Newton stage: points farther from the outline are outliers, m
    /// (0.05..2; default 0.3).
    pub gate_m: f64,
    /// A point deeper than this inside a box is a hit on its top (the beam passed over the
    /// face) and explains nothing, m (0.02..2; default 0.15).
    pub interior_m: f64,
    /// Points within this of the outline are inliers, for the checks and the score, m
    /// (0.02..gate_m; default 0.2).
    pub inlier_m: f64,
    /// Fewest inliers (thinned points) of a valid fit (3..100000; default 40).
    pub min_points: u32,
    /// Largest rms distance of the inliers to the outline, m (0.005..1; default 0.1).
    pub max_rms_m: f64,
    /// Least length of the outline with inliers on it, m (0..1000; default 6).
    pub min_explained_m: f64,
    /// A fit from no previous one is valid only if the best distinct other pose scores below
    /// this fraction of it (0.1..1; default 0.75): from afar only the boards show, and the dock
    /// turned about them fits as well.
    pub unique_ratio: f64,
    /// Largest share of the points close round the dock that fit nothing, 0..1 (default 0.2).
    pub max_stray_share: f64,
    /// Scans without a valid fit before the track is dropped (0..10000; default 20, 2 s).
    pub max_misses: u32,
}

/// The node's parameters.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NodeConfig {
    /// The node idles (publishes nothing) while the boat is farther than this from the docking
    /// area, m (0..1000; default 70: the boards are a few points a ring beyond).
    pub idle_range_m: f64,
}

impl Default for NodeConfig {
    fn default() -> Self {
        Self { idle_range_m: 70.0 }
    }
}

/// The dock fitter's configuration: the model, the cull, the fit and the node.
#[derive(Clone, Debug, PartialEq, Default, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DockConfig {
    /// The dock's design.
    pub model: ModelConfig,
    /// The cull of a scan.
    pub cull: CullConfig,
    /// The fit.
    pub fit: FitConfig,
    /// The node.
    pub node: NodeConfig,
}

impl Default for ModelConfig {
    fn default() -> Self {
        let finger = |y: f64| BoxSpec { centre_m: [3.0, y], size_m: [6.0, 2.0], height_m: 0.4 };
        let placard =
            |y: f64| PlacardSpec { centre_m: [6.0, y], width_m: 2.0, thickness_m: 0.05, bottom_m: 0.0, top_m: 3.0 };
        Self {
            boxes: vec![
                finger(-9.0),
                finger(-3.0),
                finger(3.0),
                finger(9.0),
                BoxSpec { centre_m: [7.0, 0.0], size_m: [2.0, 20.0], height_m: 0.4 },
            ],
            placards: vec![placard(-6.0), placard(0.0), placard(6.0)],
            bays_m: vec![[3.0, -6.0], [3.0, 0.0], [3.0, 6.0]],
        }
    }
}

impl Default for CullConfig {
    fn default() -> Self {
        Self {
            range_min_m: 3.0,
            range_max_m: 80.0,
            intensity_min: 12.0,
            z_min_m: 0.15,
            z_max_m: 3.5,
            tilt_margin_deg: 2.5,
        }
    }
}

impl Default for FitConfig {
    fn default() -> Self {
        Self {
            area_margin_m: 5.0,
            inside_area_m: 2.0,
            thin_m: 0.1,
            max_points: 1200,
            height_margin_m: 0.1,
            tilt_margin_deg: 2.5,
            huber_m: 0.1,
            gate_m: 0.3,
            interior_m: 0.15,
            inlier_m: 0.2,
            min_points: 40,
            max_rms_m: 0.1,
            min_explained_m: 6.0,
            unique_ratio: 0.75,
            max_stray_share: 0.2,
            max_misses: 20,
        }
    }
}

fn invalid(field: &'static str, reason: String) -> ConfigError {
    ConfigError::Invalid { field, reason }
}

fn check_point(field: &'static str, i: usize, p: [f64; 2], lim: f64) -> Result<(), ConfigError> {
    if p.iter().all(|v| v.is_finite() && v.abs() <= lim) {
        Ok(())
    } else {
        Err(invalid(field, format!("[{i}]: {p:?} is not within +-{lim}")))
    }
}

fn check_item(field: &'static str, i: usize, what: &str, v: f64, lo: f64, hi: f64) -> Result<(), ConfigError> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(invalid(field, format!("[{i}].{what}: {v} is outside {lo}..={hi}")))
    }
}

impl ModelConfig {
    /// Checks every value against its range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if !(1..=32).contains(&self.boxes.len()) {
            return Err(invalid("model.boxes", format!("{} boxes; 1..=32 allowed", self.boxes.len())));
        }
        for (i, b) in self.boxes.iter().enumerate() {
            check_point("model.boxes", i, b.centre_m, 100.0)?;
            check_item("model.boxes", i, "size_m[0]", b.size_m[0], 0.01, 100.0)?;
            check_item("model.boxes", i, "size_m[1]", b.size_m[1], 0.01, 100.0)?;
            check_item("model.boxes", i, "height_m", b.height_m, 0.05, 10.0)?;
        }
        if self.placards.len() > 4 {
            return Err(invalid("model.placards", format!("{} placards; at most 4", self.placards.len())));
        }
        for (i, p) in self.placards.iter().enumerate() {
            check_point("model.placards", i, p.centre_m, 100.0)?;
            check_item("model.placards", i, "width_m", p.width_m, 0.1, 20.0)?;
            check_item("model.placards", i, "thickness_m", p.thickness_m, 0.005, 2.0)?;
            check_item("model.placards", i, "bottom_m", p.bottom_m, 0.0, 10.0)?;
            check_item("model.placards", i, "top_m", p.top_m, p.bottom_m + 0.05, 20.0)?;
        }
        if self.bays_m.len() > 4 {
            return Err(invalid("model.bays_m", format!("{} bays; at most 4", self.bays_m.len())));
        }
        for (i, &c) in self.bays_m.iter().enumerate() {
            check_point("model.bays_m", i, c, 100.0)?;
        }
        Ok(())
    }
}

impl CullConfig {
    /// Checks every value against its range (those of [`LidarConfig`]).
    pub fn validate(&self) -> Result<(), ConfigError> {
        check("cull.range_min_m", self.range_min_m as f64, 0.0, 50.0)?;
        check("cull.range_max_m", self.range_max_m as f64, self.range_min_m as f64, 300.0)?;
        check("cull.intensity_min", self.intensity_min as f64, 0.0, 255.0)?;
        check("cull.z_min_m", self.z_min_m as f64, -5.0, 10.0)?;
        check("cull.z_max_m", self.z_max_m as f64, self.z_min_m as f64, 50.0)?;
        check("cull.tilt_margin_deg", self.tilt_margin_deg as f64, 0.0, 10.0)
    }

    /// The per-point thresholds of Algorithm 1's cull (the whole turn in azimuth).
    pub fn params(&self) -> CullParams {
        CullParams::new(&LidarConfig {
            range_min_m: self.range_min_m,
            range_max_m: self.range_max_m,
            intensity_min: self.intensity_min,
            z_min_m: self.z_min_m,
            z_max_m: self.z_max_m,
            tilt_margin_deg: self.tilt_margin_deg,
            ..LidarConfig::default()
        })
    }
}

impl FitConfig {
    /// Checks every value against its range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check("fit.area_margin_m", self.area_margin_m, 0.0, 100.0)?;
        check("fit.inside_area_m", self.inside_area_m, 0.0, 100.0)?;
        check("fit.thin_m", self.thin_m, 0.01, 1.0)?;
        check("fit.max_points", self.max_points as f64, 50.0, 100_000.0)?;
        check("fit.height_margin_m", self.height_margin_m, 0.0, 5.0)?;
        check("fit.tilt_margin_deg", self.tilt_margin_deg, 0.0, 10.0)?;
        check("fit.huber_m", self.huber_m, 0.005, 1.0)?;
        check("fit.gate_m", self.gate_m, 0.05, 2.0)?;
        check("fit.interior_m", self.interior_m, 0.02, 2.0)?;
        check("fit.inlier_m", self.inlier_m, 0.02, self.gate_m)?;
        check("fit.min_points", self.min_points as f64, 3.0, 100_000.0)?;
        check("fit.max_rms_m", self.max_rms_m, 0.005, 1.0)?;
        check("fit.min_explained_m", self.min_explained_m, 0.0, 1000.0)?;
        check("fit.unique_ratio", self.unique_ratio, 0.1, 1.0)?;
        check("fit.max_stray_share", self.max_stray_share, 0.0, 1.0)?;
        check("fit.max_misses", self.max_misses as f64, 0.0, 10_000.0)
    }
}

impl DockConfig {
    /// Parses and validates TOML.
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        let c: DockConfig = toml::from_str(text)?;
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
        self.model.validate()?;
        self.cull.validate()?;
        self.fit.validate()?;
        check("node.idle_range_m", self.node.idle_range_m, 0.0, 1000.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_file_holds_the_defaults() {
        assert_eq!(DockConfig::from_toml_str(DOCK_TOML).unwrap(), DockConfig::default());
    }

    #[test]
    fn bad_values_and_unknown_keys_are_refused_by_name() {
        for (text, name) in [
            ("[fit]\nthin_m = 0.0", "fit.thin_m"),
            ("[fit]\ninlier_m = 0.5", "fit.inlier_m"),
            ("[cull]\nz_max_m = nan", "cull.z_max_m"),
            ("[model]\nboxes = []", "model.boxes"),
            ("[model]\nboxes = [{ centre_m = [0.0, 0.0], size_m = [0.0, 1.0], height_m = 0.4 }]", "size_m[0]"),
            ("[model]\nbays_m = [[1e9, 0.0]]", "model.bays_m"),
            ("[fit]\ngate = 0.3", "gate"),
            ("[node]\nidle_range_m = -1.0", "node.idle_range_m"),
            ("[model]\nplacards = [{ centre_m = [6.0, 0.0], width_m = 2.0 }]", "thickness_m"),
        ] {
            let e = DockConfig::from_toml_str(text).unwrap_err();
            assert!(e.to_string().contains(name), "{text}: {e}");
        }
    }
}
