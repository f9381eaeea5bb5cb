//! Every parameter of the dock fitter in one place, with its unit, range and default.
//!
//! The defaults (also in `data/lidar/dock.toml`) are the RobotX dock's public design (the
//! catalogue kind `dock`), Algorithm 1's cull with a height gate for the dock, and the fit's
//! thresholds, tuned on the simulator's VLP-16 (random courses, seeds 1-12).

use crate::config::LidarConfig;
use crate::cull::CullParams;
use robotx_config::{Checks, Config, Range};
use serde::Deserialize;

/// The defaults as a file, embedded.
pub const DOCK_TOML: &str = include_str!("../../../../data/lidar/dock.toml");

/// A box standing on the water, in the dock frame: every key required (a list's entry).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    /// Footprint centre (x, y), m (each in [`ModelConfig::CENTRE_M`]).
    pub centre_m: [f64; 2],
    /// Size along x and y, m (each in [`Self::SIZE_M`]).
    pub size_m: [f64; 2],
    /// Height above the water, m (range [`Self::HEIGHT_M`]).
    pub height_m: f64,
}

impl BoxSpec {
    /// Range of each of [`Self::size_m`], m.
    pub const SIZE_M: Range = Range::new(0.01, 100.0);
    /// Range of [`Self::height_m`], m.
    pub const HEIGHT_M: Range = Range::new(0.05, 10.0);
}

/// A placard board, facing -x of the dock frame: every key required (a list's entry).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlacardSpec {
    /// Centre of the board's footprint (x, y), m (each in [`ModelConfig::CENTRE_M`]).
    pub centre_m: [f64; 2],
    /// Width along y, m (range [`Self::WIDTH_M`]).
    pub width_m: f64,
    /// Thickness along x, m (range [`Self::THICKNESS_M`]).
    pub thickness_m: f64,
    /// Bottom edge above the water, m (range [`Self::BOTTOM_M`]).
    pub bottom_m: f64,
    /// Top edge above the water, m (range [`Self::TOP_M`], at least 0.05 above `bottom_m`).
    pub top_m: f64,
}

impl PlacardSpec {
    /// Range of [`Self::width_m`], m.
    pub const WIDTH_M: Range = Range::new(0.1, 20.0);
    /// Range of [`Self::thickness_m`], m.
    pub const THICKNESS_M: Range = Range::new(0.005, 2.0);
    /// Range of [`Self::bottom_m`], m.
    pub const BOTTOM_M: Range = Range::new(0.0, 10.0);
    /// Range of [`Self::top_m`], m.
    pub const TOP_M: Range = Range::new(0.05, 20.0);
}

/// The dock's shape in its own frame: origin at the middle bay's mouth, +x into the bays.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ModelConfig {
    /// The boxes (fingers, back wall), [`Self::BOXES`] of them. Default: four fingers 6 x 2 x 0.4 m at
    /// (3, -9), (3, -3), (3, 3), (3, 9) and the wall 2 x 20 x 0.4 m at (7, 0).
    pub boxes: Vec<BoxSpec>,
    /// The placard boards, [`Self::PLACARDS`] of them. Default: 2 m wide, 0.05 m thick, 0..3 m, at (6, -6), (6, 0),
    /// (6, 6).
    pub placards: Vec<PlacardSpec>,
    /// Bay centres, m (each in [`Self::CENTRE_M`]), numbered from -y, [`Self::PLACARDS`] of them. Default (3, -6), (3, 0), (3, 6).
    pub bays_m: Vec<[f64; 2]>,
}

/// Algorithm 1's cull ([`crate::cull`]) before the fit, with the dock's height gate.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CullConfig {
    /// Slant range below which points are the boat itself, m (range
    /// [`LidarConfig::RANGE_MIN_M`]; default 3.0).
    pub range_min_m: f32,
    /// Slant range beyond which points are dropped, m (range [`LidarConfig::RANGE_MAX_M`], at
    /// least `range_min_m`; default 80: past the 70 m at which the node starts fitting).
    pub range_max_m: f32,
    /// Points at or below this intensity are culled (range [`LidarConfig::INTENSITY_MIN`];
    /// default 12: water).
    pub intensity_min: f32,
    /// Lowest height above the water kept, m (range [`LidarConfig::Z_MIN_M`]; default 0.15).
    pub z_min_m: f32,
    /// Highest height above the water kept, m (range [`LidarConfig::Z_MAX_M`], at least
    /// `z_min_m`; default 3.5: the boards' tops are at 3 m).
    pub z_max_m: f32,
    /// Tilt the gate allows for, deg (range [`LidarConfig::TILT_MARGIN_DEG`]; default 2.5): the
    /// gate widens by `r tan(tilt)`.
    pub tilt_margin_deg: f32,
}

/// The fit's parameters.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FitConfig {
    /// Points farther than this outside the docking area are dropped, m (range
    /// [`Self::AREA_MARGIN_M`]; default 5).
    pub area_margin_m: f64,
    /// A valid fit's dock centre is at most this far outside the docking area, m (range
    /// [`Self::INSIDE_AREA_M`]; default 2).
    pub inside_area_m: f64,
    /// Points are thinned to one centroid per square cell this wide, m (range [`Self::THIN_M`];
    /// default 0.1):
    /// a board's rings stack up on one line, and would outweigh the low faces.
    pub thin_m: f64,
    /// Most thinned points used; more are strided down (range [`Self::MAX_POINTS`]; default
    /// 1200).
    pub max_points: u32,
    /// A point is surely no lower than its height less this and the tilt's share, m (range
    /// [`Self::HEIGHT_MARGIN_M`]; default 0.1, for the heave and the waves); a point surely above a face's top is not on
    /// it, so a board's upper rings cannot slide along the wall 2.5 cm behind it.
    pub height_margin_m: f64,
    /// The boat's unknown tilt the height test allows for, deg (range
    /// [`LidarConfig::TILT_MARGIN_DEG`]; default 2.5): a point at
    /// range `r` may be `r tan(tilt)` off its height.
    pub tilt_margin_deg: f64,
    /// Huber scale of the residuals, m (range [`Self::HUBER_M`]; default 0.1).
    pub huber_m: f64,
    /// Gate of the last Gauss-Newton stage: points farther from the outline are outliers, m
    /// (range [`Self::GATE_M`]; default 0.3).
    pub gate_m: f64,
    /// A point deeper than this inside a box is a hit on its top (the beam passed over the
    /// face) and explains nothing, m (range [`Self::INTERIOR_M`]; default 0.15).
    pub interior_m: f64,
    /// Points within this of the outline are inliers, for the checks and the score, m
    /// (range [`Self::INLIER_M`], at most `gate_m`; default 0.2).
    pub inlier_m: f64,
    /// Fewest inliers (thinned points) of a valid fit (range [`Self::MIN_POINTS`]; default 40).
    pub min_points: u32,
    /// Largest rms distance of the inliers to the outline, m (range [`Self::MAX_RMS_M`];
    /// default 0.1).
    pub max_rms_m: f64,
    /// Least length of the outline with inliers on it, m (range [`Self::MIN_EXPLAINED_M`];
    /// default 6).
    pub min_explained_m: f64,
    /// A fit from no previous one is valid only if the best distinct other pose scores below
    /// this fraction of it (range [`Self::UNIQUE_RATIO`]; default 0.75): from afar only the boards show, and the dock
    /// turned about them fits as well.
    pub unique_ratio: f64,
    /// Largest share of the points close round the dock that fit nothing (range
    /// [`Range::SHARE`]; default 0.2).
    pub max_stray_share: f64,
    /// Scans without a valid fit before the track is dropped (range [`Self::MAX_MISSES`];
    /// default 20, 2 s).
    pub max_misses: u32,
}

/// The node's parameters.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NodeConfig {
    /// The node idles (publishes nothing) while the boat is farther than this from the docking
    /// area, m (range [`Self::IDLE_RANGE_M`]; default 70: the boards are a few points a ring
    /// beyond).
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

impl ModelConfig {
    /// Range of each coordinate of a centre, m.
    pub const CENTRE_M: Range = Range::within(100.0);
    /// How many boxes.
    pub const BOXES: Range = Range::new(1.0, 32.0);
    /// How many placards, and bays.
    pub const PLACARDS: Range = Range::new(0.0, 4.0);
}

/// The dock's `[model]` table, checked alone when a model is built from it.
impl Config for ModelConfig {
    const NAME: &'static str = "dock model";

    fn check(&self, c: &mut Checks) {
        let centre = |c: &mut Checks, field: &str, p: [f64; 2]| {
            c.range(&format!("{field}[0]"), p[0], Self::CENTRE_M);
            c.range(&format!("{field}[1]"), p[1], Self::CENTRE_M);
        };
        c.range("boxes", self.boxes.len(), Self::BOXES);
        for (i, b) in self.boxes.iter().enumerate() {
            c.under(&format!("boxes[{i}]"), |c| {
                centre(c, "centre_m", b.centre_m);
                c.range("size_m[0]", b.size_m[0], BoxSpec::SIZE_M);
                c.range("size_m[1]", b.size_m[1], BoxSpec::SIZE_M);
                c.range("height_m", b.height_m, BoxSpec::HEIGHT_M);
            });
        }
        c.range("placards", self.placards.len(), Self::PLACARDS);
        for (i, p) in self.placards.iter().enumerate() {
            c.under(&format!("placards[{i}]"), |c| {
                centre(c, "centre_m", p.centre_m);
                c.range("width_m", p.width_m, PlacardSpec::WIDTH_M);
                c.range("thickness_m", p.thickness_m, PlacardSpec::THICKNESS_M);
                c.range("bottom_m", p.bottom_m, PlacardSpec::BOTTOM_M);
                c.range("top_m", p.top_m, PlacardSpec::TOP_M.at_least(p.bottom_m + 0.05));
            });
        }
        c.range("bays_m", self.bays_m.len(), Self::PLACARDS);
        for (i, &b) in self.bays_m.iter().enumerate() {
            centre(c, &format!("bays_m[{i}]"), b);
        }
    }
}

/// The dock's `[cull]` table: the ranges of [`LidarConfig`]'s cull.
impl Config for CullConfig {
    const NAME: &'static str = "dock cull";

    fn check(&self, c: &mut Checks) {
        c.range("range_min_m", self.range_min_m, LidarConfig::RANGE_MIN_M);
        c.range("range_max_m", self.range_max_m, LidarConfig::RANGE_MAX_M.at_least(self.range_min_m.into()));
        c.range("intensity_min", self.intensity_min, LidarConfig::INTENSITY_MIN);
        c.range("z_min_m", self.z_min_m, LidarConfig::Z_MIN_M);
        c.range("z_max_m", self.z_max_m, LidarConfig::Z_MAX_M.at_least(self.z_min_m.into()));
        c.range("tilt_margin_deg", self.tilt_margin_deg, LidarConfig::TILT_MARGIN_DEG);
    }
}

impl CullConfig {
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
    /// Range of [`Self::area_margin_m`], m.
    pub const AREA_MARGIN_M: Range = Range::new(0.0, 100.0);
    /// Range of [`Self::inside_area_m`], m.
    pub const INSIDE_AREA_M: Range = Range::new(0.0, 100.0);
    /// Range of [`Self::thin_m`], m.
    pub const THIN_M: Range = Range::new(0.01, 1.0);
    /// Range of [`Self::max_points`].
    pub const MAX_POINTS: Range = Range::new(50.0, 100_000.0);
    /// Range of [`Self::height_margin_m`], m.
    pub const HEIGHT_MARGIN_M: Range = Range::new(0.0, 5.0);
    /// Range of [`Self::huber_m`], m.
    pub const HUBER_M: Range = Range::new(0.005, 1.0);
    /// Range of [`Self::gate_m`], m.
    pub const GATE_M: Range = Range::new(0.05, 2.0);
    /// Range of [`Self::interior_m`], m.
    pub const INTERIOR_M: Range = Range::new(0.02, 2.0);
    /// Range of [`Self::inlier_m`], m.
    pub const INLIER_M: Range = Range::new(0.02, 2.0);
    /// Range of [`Self::min_points`].
    pub const MIN_POINTS: Range = Range::new(3.0, 100_000.0);
    /// Range of [`Self::max_rms_m`], m.
    pub const MAX_RMS_M: Range = Range::new(0.005, 1.0);
    /// Range of [`Self::min_explained_m`], m.
    pub const MIN_EXPLAINED_M: Range = Range::new(0.0, 1000.0);
    /// Range of [`Self::unique_ratio`].
    pub const UNIQUE_RATIO: Range = Range::new(0.1, 1.0);
    /// Range of [`Self::max_misses`].
    pub const MAX_MISSES: Range = Range::new(0.0, 10_000.0);
}

/// The dock's `[fit]` table, checked alone when a fitter is built with it.
impl Config for FitConfig {
    const NAME: &'static str = "dock fit";

    fn check(&self, c: &mut Checks) {
        c.range("area_margin_m", self.area_margin_m, Self::AREA_MARGIN_M);
        c.range("inside_area_m", self.inside_area_m, Self::INSIDE_AREA_M);
        c.range("thin_m", self.thin_m, Self::THIN_M);
        c.range("max_points", self.max_points, Self::MAX_POINTS);
        c.range("height_margin_m", self.height_margin_m, Self::HEIGHT_MARGIN_M);
        c.range("tilt_margin_deg", self.tilt_margin_deg, LidarConfig::TILT_MARGIN_DEG);
        c.range("huber_m", self.huber_m, Self::HUBER_M);
        c.range("gate_m", self.gate_m, Self::GATE_M);
        c.range("interior_m", self.interior_m, Self::INTERIOR_M);
        c.range("inlier_m", self.inlier_m, Self::INLIER_M.at_most(self.gate_m));
        c.range("min_points", self.min_points, Self::MIN_POINTS);
        c.range("max_rms_m", self.max_rms_m, Self::MAX_RMS_M);
        c.range("min_explained_m", self.min_explained_m, Self::MIN_EXPLAINED_M);
        c.range("unique_ratio", self.unique_ratio, Self::UNIQUE_RATIO);
        c.range("max_stray_share", self.max_stray_share, Range::SHARE);
        c.range("max_misses", self.max_misses, Self::MAX_MISSES);
    }
}

impl NodeConfig {
    /// Range of [`Self::idle_range_m`], m.
    pub const IDLE_RANGE_M: Range = Range::new(0.0, 1000.0);
}

impl Config for DockConfig {
    const NAME: &'static str = "dock config";

    fn check(&self, c: &mut Checks) {
        c.under("model", |c| self.model.check(c));
        c.under("cull", |c| self.cull.check(c));
        c.under("fit", |c| self.fit.check(c));
        c.range("node.idle_range_m", self.node.idle_range_m, NodeConfig::IDLE_RANGE_M);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_file_holds_the_defaults() {
        assert_eq!(DockConfig::from_toml_named("data/lidar/dock.toml", DOCK_TOML).unwrap(), DockConfig::default());
        assert_eq!(DockConfig::from_toml_str("[fit]\n").unwrap(), DockConfig::default(), "every table has its default");
    }

    #[test]
    fn bad_values_and_unknown_keys_are_refused_by_line_and_field() {
        for (text, line, field) in [
            ("[fit]\nthin_m = 0.0", 2, "fit.thin_m"),
            ("[fit]\ninlier_m = 0.5", 2, "fit.inlier_m"),
            ("[cull]\nz_max_m = nan", 2, "cull.z_max_m"),
            ("[model]\nboxes = []", 2, "model.boxes"),
            (
                "[model]\nboxes = [\n { centre_m = [0.0, 0.0], size_m = [0.0, 1.0], height_m = 0.4 }]",
                3,
                "model.boxes[0].size_m[0]",
            ),
            ("[model]\nbays_m = [[1e9, 0.0]]", 2, "model.bays_m[0][0]"),
            ("[fit]\ngate = 0.3", 2, "fit.gate"),
            ("[node]\nidle_range_m = -1.0", 2, "node.idle_range_m"),
            // A list's entry is described whole: a missing key is refused at the entry.
            ("[model]\nplacards = [{ centre_m = [6.0, 0.0], width_m = 2.0 }]", 2, "model.placards[0]"),
        ] {
            robotx_config::refusal::<DockConfig>(text, line, field).unwrap();
        }
    }
}
