//! The helm's parameters from TOML (`data/helm/helm.toml`, embedded as [`HELM_TOML`]), loaded
//! by [`robotx_config::Config`]: every table and key may be left out (its default), unknown keys
//! are refused, then each value is checked against its range with the field and line named.
//! The ranges are the lists in [`HelmConfig`]'s `check`: lengths, times, speeds and gains > 0
//! or >= 0, as each field's meaning allows.

use crate::domain::Domain;
use crate::helm::HelmConfig;
use robotx_config::{Checks, Config, Range};

pub use robotx_config::ConfigError;

/// The defaults as a file, embedded.
pub const HELM_TOML: &str = include_str!("../../../data/helm/helm.toml");

impl Config for HelmConfig {
    const NAME: &'static str = "helm config";

    /// Every value within its range.
    fn check(&self, c: &mut Checks) {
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
            c.range(field, value, Range::POSITIVE);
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
            ("persistence_weight", self.persistence_weight),
            ("avoid.clear_ttc_s", self.avoid.clear_ttc_s),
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
        ];
        for &(field, value) in non_negative {
            c.range(field, value, Range::NON_NEGATIVE);
        }
        let (a, d) = (&self.avoid, &self.dock);
        for (field, v, lo, other) in [
            ("avoid.clear_ttc_s", a.clear_ttc_s, a.allowable_ttc_s, "avoid.allowable_ttc_s"),
            ("dock.go_around_most_m", d.go_around_most_m, d.go_around_back_m, "dock.go_around_back_m"),
        ] {
            if v.is_nan() || v < lo {
                c.refuse(field, format!("{v} is not at least {other} ({lo})"));
            }
        }
        c.range("avoid.others_share", a.others_share, Range::SHARE);
        if self.station.inner_m >= self.station.outer_m {
            c.refuse("station.inner_m", format!("{} is not less than station.outer_m", self.station.inner_m));
        }
        if a.inner_m >= a.outer_m {
            c.refuse("avoid.inner_m", format!("{} is not less than avoid.outer_m", a.inner_m));
        }
        c.range("domain.courses", self.domain.courses, Domain::COURSES);
        c.range("domain.speeds", self.domain.speeds, Domain::SPEEDS);
        for (table, g) in [("control.heading", self.control.heading), ("control.speed", self.control.speed)] {
            c.under(table, |c| {
                for (field, v) in [("kp", g.kp), ("ki", g.ki), ("kd", g.kd), ("i_limit", g.i_limit)] {
                    c.range(field, v, Range::NON_NEGATIVE);
                }
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn the_embedded_file_is_the_default() {
        let c = HelmConfig::from_toml_named("data/helm/helm.toml", HELM_TOML).unwrap();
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
    }

    #[test]
    fn bad_files_are_refused_by_line_and_field() {
        for (text, line, field) in [
            ("[avoid]\nweigth = 3.0\n", 2, "avoid.weigth"),
            ("[turn]\nrate = -1.0\n", 2, "turn.rate"),
            ("[station]\ninner_m = 9.0\n", 2, "station.inner_m"),
            // A PID's gains are one group: all five or none.
            ("[control.heading]\nkp = 1.0\n", 1, "control.heading"),
            ("[control.speed]\nkp = 1.0\nki = -1.0\nkd = 0.0\ni_limit = 1.0\nout_limit = 1.0\n", 3, "control.speed.ki"),
            ("[domain]\ncourses = 4\n", 2, "domain.courses"),
            // The drift's clamps are bounds: a negative one is refused here, not a panic in a tick.
            ("[dock]\nmax_crab = -0.1\n", 2, "dock.max_crab"),
            ("[dock]\nmax_offset_m = -0.1\n", 2, "dock.max_offset_m"),
            ("[dock]\nmax_entry_turn = -0.1\n", 2, "dock.max_entry_turn"),
            ("[dock]\ngo_around_most_m = 3.0\n", 2, "dock.go_around_most_m"),
        ] {
            robotx_config::refusal::<HelmConfig>(text, line, field).unwrap();
        }
        let e = HelmConfig::from_toml_str("[dock]\ngo_around_most_m = 3.0\n").unwrap_err();
        assert!(e.to_string().contains("at least dock.go_around_back_m"), "{e}");
        let e = HelmConfig::from_toml_str("[control.heading]\nkp = 1.0\n").unwrap_err();
        assert!(e.reason.contains("ki"), "{e}");
        for bad in ["1.5", "-0.1", "nan"] {
            let e = HelmConfig::from_toml_str(&format!("[avoid]\nothers_share = {bad}\n")).unwrap_err();
            assert_eq!(e.field.as_deref(), Some("avoid.others_share"), "{bad}: {e}");
        }
        assert!(HelmConfig::from_file(Path::new("/nonexistent/helm.toml")).is_err());
    }
}
