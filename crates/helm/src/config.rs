//! The helm's parameters from TOML (`data/helm/helm.toml`, embedded as [`HELM_TOML`]): every
//! table optional (its defaults), unknown keys refused, then each value checked against its
//! range with the field named in the error.

use crate::helm::HelmConfig;
use std::path::Path;

/// The defaults as a file, embedded.
pub const HELM_TOML: &str = include_str!("../../../data/helm/helm.toml");

/// Why a configuration was refused.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// Not TOML, or an unknown or mistyped key.
    #[error("helm config: {0}")]
    Parse(#[from] toml::de::Error),
    /// A value outside its range.
    #[error("helm config: `{field}` is {value}, allowed: {allowed}")]
    Invalid {
        /// The dotted field name.
        field: &'static str,
        /// The value found.
        value: f64,
        /// The range, in words.
        allowed: &'static str,
    },
    /// The file could not be read.
    #[error("helm config: {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The error.
        source: std::io::Error,
    },
}

impl HelmConfig {
    /// Parses and checks a configuration's text.
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        let c: Self = toml::from_str(text)?;
        c.validate()?;
        Ok(c)
    }

    /// Reads, parses and checks a file.
    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| ConfigError::Io { path: path.display().to_string(), source })?;
        Self::from_toml_str(&text)
    }

    /// Every value within its range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let positive: &[(&'static str, f64)] = &[
            ("domain.speed_max", self.domain.speed_max),
            ("turn.rate", self.turn.rate),
            ("waypoint.speed", self.waypoint.speed),
            ("waypoint.course_base", self.waypoint.course_base),
            ("waypoint.speed_width", self.waypoint.speed_width),
            ("station.outer_m", self.station.outer_m),
            ("station.speed_width", self.station.speed_width),
            ("heading.base", self.heading.base),
            ("heading.speed_width", self.heading.speed_width),
            ("avoid.half_beam_m", self.avoid.half_beam_m),
            ("avoid.allowable_ttc_s", self.avoid.allowable_ttc_s),
            ("avoid.max_clearance_m", self.avoid.max_clearance_m),
            ("avoid.ttc_speed_floor", self.avoid.ttc_speed_floor),
            ("route.cell_m", self.route.cell_m),
            ("route.horizon_m", self.route.horizon_m),
            ("route.lead_m", self.route.lead_m),
            ("avoid.outer_m", self.avoid.outer_m),
            ("hold_tolerance", self.hold_tolerance),
            ("nav_timeout_s", self.nav_timeout_s),
            ("command_timeout_s", self.command_timeout_s),
            ("obstacles_timeout_s", self.obstacles_timeout_s),
            ("control.plant.forward_n", self.control.plant.forward_n),
            ("control.plant.reverse_n", self.control.plant.reverse_n),
            ("control.plant.arm_m", self.control.plant.arm_m),
            ("control.heading.out_limit", self.control.heading.out_limit),
            ("control.speed.out_limit", self.control.speed.out_limit),
            ("avoid.hull_m[0]", self.avoid.hull_m[0]),
            ("avoid.hull_m[1]", self.avoid.hull_m[1]),
            ("dock.enter_speed", self.dock.enter_speed),
            ("dock.min_speed", self.dock.min_speed),
            ("dock.speed_gain", self.dock.speed_gain),
            ("dock.lookahead_m", self.dock.lookahead_m),
            ("dock.hold_lookahead_m", self.dock.hold_lookahead_m),
            ("dock.max_correction", self.dock.max_correction),
            ("dock.hold_m", self.dock.hold_m),
            ("dock.hold_kp", self.dock.hold_kp),
            ("dock.hold_force_n", self.dock.hold_force_n),
            ("dock.tolerance_m", self.dock.tolerance_m),
            ("dock.cross_tolerance_m", self.dock.cross_tolerance_m),
            ("dock.heading_tolerance", self.dock.heading_tolerance),
            ("dock.astern_speed", self.dock.astern_speed),
            ("dock.astern_straight_m", self.dock.astern_straight_m),
            ("dock.drift_tau_s", self.dock.drift_tau_s),
            ("dock.go_around_back_m", self.dock.go_around_back_m),
            ("dock.go_around_most_m", self.dock.go_around_most_m),
            ("dock.berth_depth_m", self.dock.berth_depth_m),
            ("dock.half_length_m", self.dock.half_length_m),
        ];
        for &(field, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(ConfigError::Invalid { field, value, allowed: "a positive number" });
            }
        }
        let non_negative: &[(&'static str, f64)] = &[
            ("waypoint.turn_radius_m", self.waypoint.turn_radius_m),
            ("waypoint.capture_radius_m", self.waypoint.capture_radius_m),
            ("waypoint.slip_radius_m", self.waypoint.slip_radius_m),
            ("waypoint.lead_m", self.waypoint.lead_m.unwrap_or(0.0)),
            ("waypoint.weight", self.waypoint.weight),
            ("gate.approach_m", self.gate.approach_m),
            ("gate.exit_m", self.gate.exit_m),
            ("station.inner_m", self.station.inner_m),
            ("station.outer_speed", self.station.outer_speed),
            ("station.min_speed", self.station.min_speed),
            ("station.transit_speed", self.station.transit_speed),
            ("station.weight", self.station.weight),
            ("heading.peak", self.heading.peak),
            ("heading.weight", self.heading.weight),
            ("avoid.inner_m", self.avoid.inner_m),
            ("avoid.weight", self.avoid.weight),
            ("control.plant.x_u", self.control.plant.x_u),
            ("control.plant.x_uu", self.control.plant.x_uu),
            ("avoid.clear_ttc_s", self.avoid.clear_ttc_s - self.avoid.allowable_ttc_s),
            ("persistence_weight", self.persistence_weight),
            ("avoid.bow_m", self.avoid.bow_m),
            ("avoid.sweep_m", self.avoid.sweep_m),
            ("avoid.sweep_core_m", self.avoid.sweep_core_m),
            ("route.margin_m", self.route.margin_m),
            ("route.clearance_m", self.route.clearance_m),
            ("dock.hold_kd", self.dock.hold_kd),
            ("dock.go_around_m", self.dock.go_around_m),
            ("dock.drift_lead_s", self.dock.drift_lead_s),
            ("dock.max_offset_m", self.dock.max_offset_m),
            ("dock.max_crab", self.dock.max_crab),
            ("dock.max_entry_turn", self.dock.max_entry_turn),
            ("dock.go_around_most_m", self.dock.go_around_most_m - self.dock.go_around_back_m),
        ];
        for &(field, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                let allowed = match field {
                    "avoid.clear_ttc_s" => "at least avoid.allowable_ttc_s",
                    "dock.go_around_most_m" => "at least dock.go_around_back_m",
                    _ => "0 or more",
                };
                return Err(ConfigError::Invalid { field, value, allowed });
            }
        }
        let share = self.avoid.others_share;
        if !(0.0..=1.0).contains(&share) {
            return Err(ConfigError::Invalid { field: "avoid.others_share", value: share, allowed: "0 to 1" });
        }
        if self.station.inner_m >= self.station.outer_m {
            return Err(ConfigError::Invalid {
                field: "station.inner_m",
                value: self.station.inner_m,
                allowed: "less than station.outer_m",
            });
        }
        if self.avoid.inner_m >= self.avoid.outer_m {
            return Err(ConfigError::Invalid {
                field: "avoid.inner_m",
                value: self.avoid.inner_m,
                allowed: "less than avoid.outer_m",
            });
        }
        if self.domain.checked().is_none() {
            return Err(ConfigError::Invalid {
                field: "domain",
                value: self.domain.courses as f64,
                allowed: "8..=4096 courses, 2..=256 speeds",
            });
        }
        for (field, g) in [("control.heading", self.control.heading), ("control.speed", self.control.speed)] {
            for v in [g.kp, g.ki, g.kd, g.i_limit] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(ConfigError::Invalid { field, value: v, allowed: "gains and limits 0 or more" });
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_file_is_the_default_and_bad_files_are_refused() {
        let c = HelmConfig::from_toml_str(HELM_TOML).unwrap();
        let d = HelmConfig::default();
        let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
        assert!(close(c.hold_tolerance, d.hold_tolerance) && close(c.heading.peak, d.heading.peak));
        assert!(close(c.waypoint.course_base, d.waypoint.course_base) && close(c.heading.base, d.heading.base));
        let fix = |mut x: HelmConfig| {
            (x.hold_tolerance, x.heading.peak, x.heading.base, x.waypoint.course_base) =
                (d.hold_tolerance, d.heading.peak, d.heading.base, d.waypoint.course_base);
            x
        };
        assert_eq!(fix(c), d);
        assert_eq!(HelmConfig::from_toml_str("").unwrap(), d, "every table optional");
        let e = HelmConfig::from_toml_str("[avoid]\nweigth = 3.0\n").unwrap_err();
        assert!(e.to_string().contains("weigth"), "{e}");
        let e = HelmConfig::from_toml_str("[turn]\nrate = -1.0\n").unwrap_err();
        assert!(e.to_string().contains("turn.rate"), "{e}");
        let e = HelmConfig::from_toml_str("[station]\ninner_m = 9.0\n").unwrap_err();
        assert!(e.to_string().contains("station.inner_m"), "{e}");
        let e = HelmConfig::from_toml_str("[control.heading]\nkp = 1.0\n").unwrap_err();
        assert!(e.to_string().contains("ki"), "{e}");
        // The drift's clamps are bounds: a negative one is refused here, not a panic in a tick.
        for (table, field) in [("dock", "max_crab"), ("dock", "max_offset_m"), ("dock", "max_entry_turn")] {
            let e = HelmConfig::from_toml_str(&format!("[{table}]\n{field} = -0.1\n")).unwrap_err();
            assert!(e.to_string().contains(&format!("{table}.{field}")), "{e}");
        }
        let e = HelmConfig::from_toml_str("[dock]\ngo_around_most_m = 3.0\n").unwrap_err();
        assert!(e.to_string().contains("at least dock.go_around_back_m"), "{e}");
        for bad in ["1.5", "-0.1", "nan"] {
            let e = HelmConfig::from_toml_str(&format!("[avoid]\nothers_share = {bad}\n")).unwrap_err();
            assert!(e.to_string().contains("avoid.others_share"), "{bad}: {e}");
        }
        assert!(HelmConfig::from_file(Path::new("/nonexistent/helm.toml")).is_err());
    }
}
