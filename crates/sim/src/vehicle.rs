//! The vehicle file: mass, inertia, hull, hydrodynamic damping, air drag and thrusters of a
//! catamaran, read from TOML (`data/vehicles/wamv.toml`, also embedded as [`WAMV_TOML`]).
//!
//! Loaded by [`robotx_config::Config`]: every key required (a vehicle has no default), unknown
//! keys refused (so a typo is an error), then validated field by field: every rejection names
//! the field, its line and its allowed range.
//! Units are SI; the body frame has x forward, y to port (left), z up, origin at the centre of mass.

use robotx_config::{Checks, Config, Range};
use serde::Deserialize;

/// The WAM-V vehicle file, embedded so the simulator works without any file on disk.
pub const WAMV_TOML: &str = include_str!("../../../data/vehicles/wamv.toml");

/// Why a vehicle file was refused.
pub type VehicleError = robotx_config::ConfigError;

/// Everything the dynamics need to know about one vehicle.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleParams {
    /// Name, for logs.
    pub name: String,
    /// Total mass, kg (range [`Range::POSITIVE`]).
    pub mass_kg: f64,
    /// Yaw moment of inertia about the centre of mass, kg m^2 (range [`Range::POSITIVE`]).
    pub izz_kg_m2: f64,
    /// Hull geometry (colliders).
    pub hull: Hull,
    /// Hydrodynamic damping.
    pub damping: Damping,
    /// Air drag.
    pub wind: WindDrag,
    /// Thrusters.
    pub thrusters: Thrusters,
}

/// Hull geometry, top view.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Hull {
    /// Bounding box along body x, m (range [`Range::POSITIVE`]).
    pub length_m: f64,
    /// Bounding box along body y, m (range [`Range::POSITIVE`]).
    pub beam_m: f64,
    /// The pontoons, one collider each (at least one).
    pub pontoons: Vec<Pontoon>,
}

/// One pontoon: a cylinder along body x, seen from above as a capsule (rectangle with rounded
/// ends) of overall length `length_m` and half-width `radius_m`, centred at (0, `y_m`).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pontoon {
    /// Lateral position of its centre line, m (positive to port; within half the beam).
    pub y_m: f64,
    /// Overall length, m (from `2 radius_m` to the hull's length).
    pub length_m: f64,
    /// Radius, m (range [`Range::POSITIVE`]).
    pub radius_m: f64,
}

/// Body-frame hydrodynamic damping `D = diag(lin + quad*|v|)` on the velocity relative to the
/// water (u surge, v sway, r yaw rate):
///
/// `X = -(x_u + x_uu |u|) u`, `Y = -(y_v + y_vv |v|) v`, `N = -(n_r + n_rr |r|) r`.
///
/// No added mass and no Coriolis terms (VRX builds a Coriolis matrix but never applies it).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Damping {
    /// Surge, linear, N per m/s (range [`Range::NON_NEGATIVE`]); so are the others.
    pub x_u: f64,
    /// Surge, quadratic, N per (m/s)^2.
    pub x_uu: f64,
    /// Sway, linear, N per m/s.
    pub y_v: f64,
    /// Sway, quadratic, N per (m/s)^2.
    pub y_vv: f64,
    /// Yaw, linear, N m per rad/s.
    pub n_r: f64,
    /// Yaw, quadratic, N m per (rad/s)^2.
    pub n_rr: f64,
}

/// Air drag from the wind relative to the boat, per world axis (robotx-world.md, after VRX):
/// `F = coeff * w |w|` with `w = wind - boat velocity` (both over ground), applied at the centre
/// of mass (no moment).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindDrag {
    /// N per (m/s)^2 (range [`Range::NON_NEGATIVE`]); 0.5 is VRX's `0.5 * v|v|`.
    pub coeff_n_s2_per_m2: f64,
}

/// The two thrusters of a differential ("H") drive. Each pushes along body +x at its position.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Thrusters {
    /// `[x, y]` of the left (port) thruster, m (on the hull: within half its length and beam).
    pub left_m: [f64; 2],
    /// `[x, y]` of the right (starboard) thruster, m.
    pub right_m: [f64; 2],
    /// First-order lag of the force, `dF/dt = (F_cmd - F) / tau`, s (range [`Range::NON_NEGATIVE`]); 0 means none.
    pub time_constant_s: f64,
    /// Without a new command for this long, the commanded thrust becomes zero, s (range [`Range::POSITIVE`]).
    pub command_timeout_s: f64,
    /// Force of one thruster against its command.
    pub curve: ThrustCurve,
}

/// Force of one thruster against its command in [-1, 1]: a piecewise-linear table of
/// `[command, force N]` points, commands strictly increasing from -1 to 1, forces non-decreasing,
/// `F(-1) <= 0 <= F(1)`. Between points `F(c) = F_i + (F_{i+1} - F_i) (c - c_i) / (c_{i+1} - c_i)`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(transparent)]
pub struct ThrustCurve(pub Vec<[f64; 2]>);

impl ThrustCurve {
    /// Force for `command`, N. The command is clamped to [-1, 1]; NaN counts as 0.
    pub fn force_n(&self, command: f64) -> f64 {
        let c = if command.is_nan() { 0.0 } else { command.clamp(-1.0, 1.0) };
        let pts = &self.0;
        let (Some(first), Some(last)) = (pts.first(), pts.last()) else {
            return 0.0;
        };
        if c <= first[0] {
            return first[1];
        }
        for w in pts.windows(2) {
            let ([c0, f0], [c1, f1]) = (w[0], w[1]);
            if c <= c1 {
                return f0 + (f1 - f0) * (c - c0) / (c1 - c0);
            }
        }
        last[1]
    }

    /// Full-forward force `F(1)`, N.
    pub fn max_forward_n(&self) -> f64 {
        self.force_n(1.0)
    }

    /// Full-reverse force `F(-1)`, N (negative or zero).
    pub fn max_reverse_n(&self) -> f64 {
        self.force_n(-1.0)
    }
}

impl VehicleParams {
    /// The embedded WAM-V ([`WAMV_TOML`]).
    pub fn wamv() -> Result<Self, VehicleError> {
        Self::from_toml_named("data/vehicles/wamv.toml", WAMV_TOML)
    }

    /// Checks every field ([`Config::validate`], callable without the trait in scope).
    pub fn validate(&self) -> Result<(), VehicleError> {
        Config::validate(self)
    }
}

impl Config for VehicleParams {
    const NAME: &'static str = "vehicle";

    /// Checks every field against its allowed range.
    fn check(&self, c: &mut Checks) {
        c.range("mass_kg", self.mass_kg, Range::POSITIVE);
        c.range("izz_kg_m2", self.izz_kg_m2, Range::POSITIVE);

        let h = &self.hull;
        c.range("hull.length_m", h.length_m, Range::POSITIVE);
        c.range("hull.beam_m", h.beam_m, Range::POSITIVE);
        if h.pontoons.is_empty() {
            c.refuse("hull.pontoons", "an empty list; at least one pontoon");
        }
        for (i, p) in h.pontoons.iter().enumerate() {
            c.under(&format!("hull.pontoons[{i}]"), |c| {
                c.range("y_m", p.y_m, Range::within(h.beam_m / 2.0));
                c.range("radius_m", p.radius_m, Range::POSITIVE);
                c.range("length_m", p.length_m, Range::new(2.0 * p.radius_m, h.length_m));
            });
        }

        let d = &self.damping;
        c.under("damping", |c| {
            for (f, v) in
                [("x_u", d.x_u), ("x_uu", d.x_uu), ("y_v", d.y_v), ("y_vv", d.y_vv), ("n_r", d.n_r), ("n_rr", d.n_rr)]
            {
                c.range(f, v, Range::NON_NEGATIVE);
            }
        });
        c.range("wind.coeff_n_s2_per_m2", self.wind.coeff_n_s2_per_m2, Range::NON_NEGATIVE);

        let t = &self.thrusters;
        c.under("thrusters", |c| {
            for (side, pos) in [("left_m", t.left_m), ("right_m", t.right_m)] {
                c.range(&format!("{side}[0]"), pos[0], Range::within(h.length_m / 2.0));
                c.range(&format!("{side}[1]"), pos[1], Range::within(h.beam_m / 2.0));
            }
            c.range("time_constant_s", t.time_constant_s, Range::NON_NEGATIVE);
            c.range("command_timeout_s", t.command_timeout_s, Range::POSITIVE);
            check_curve(c, &t.curve);
        });
    }
}

fn check_curve(c: &mut Checks, curve: &ThrustCurve) {
    const F: &str = "curve";
    let pts = &curve.0;
    if pts.len() < 2 {
        return c.refuse(F, format!("{} points; at least 2 [command, force] points", pts.len()));
    }
    for (i, [cmd, f]) in pts.iter().enumerate() {
        if !cmd.is_finite() || !f.is_finite() {
            return c.refuse(&format!("{F}[{i}]"), format!("[{cmd}, {f}]; finite numbers"));
        }
    }
    let (first, last) = (pts[0][0], pts[pts.len() - 1][0]);
    if first != -1.0 || last != 1.0 {
        return c.refuse(F, format!("commands {first} .. {last}; commands from exactly -1 to exactly 1"));
    }
    for (i, w) in pts.windows(2).enumerate() {
        if w[1][0] <= w[0][0] {
            return c.refuse(&format!("{F}[{}]", i + 1), format!("{}; commands strictly increasing", w[1][0]));
        }
        if w[1][1] < w[0][1] {
            return c.refuse(&format!("{F}[{}]", i + 1), format!("{}; forces non-decreasing (monotonic)", w[1][1]));
        }
    }
    if curve.max_reverse_n() > 0.0 || curve.max_forward_n() < 0.0 {
        c.refuse(F, "a curve not spanning zero; F(-1) <= 0 <= F(1)");
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn embedded_wamv_loads_with_the_vrx_numbers() {
        let p = VehicleParams::wamv().unwrap();
        assert_eq!((p.mass_kg, p.izz_kg_m2), (180.0, 446.0));
        assert_eq!(p.hull.pontoons.len(), 2);
        assert_eq!(p.damping.x_uu, 150.0);
        assert_eq!(p.thrusters.curve.max_forward_n(), 250.0);
        assert_eq!(p.thrusters.curve.max_reverse_n(), -100.0);
        assert_eq!(p.thrusters.curve.force_n(0.5), 125.0);
        assert_eq!(p.thrusters.curve.force_n(-0.5), -50.0);
        assert_eq!(p.thrusters.curve.force_n(7.0), 250.0);
        assert_eq!(p.thrusters.curve.force_n(f64::NAN), 0.0);
        let on_disk = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/vehicles/wamv.toml");
        assert_eq!(VehicleParams::from_file(Path::new(on_disk)).unwrap(), p);
    }

    #[test]
    fn malformed_vehicle_files_are_refused_naming_the_field_and_line() {
        // (replace, with, the field refused, its text in the edited file, what the reason says)
        for (from, to, field, at, says) in [
            ("mass_kg = 180.0", "mass_kg = 180.0\nmass_lb = 400.0", "mass_lb", "mass_lb", "unknown field"),
            ("x_uu = 150.0", "x_uu = 150.0\nx_uuu = 1.0", "damping.x_uuu", "x_uuu", "unknown field"),
            ("mass_kg = 180.0", "mass_kg = -180.0", "mass_kg", "mass_kg", "-180 is not > 0"),
            ("[0.0, 0.0],", "[0.0, 0.0],\n    [0.5, 300.0],", "thrusters.curve[3]", "[1.0, 250.0]", "monotonic"),
            (
                "[0.0, 0.0],",
                "[0.0, 0.0],\n    [0.0, 10.0],",
                "thrusters.curve[2]",
                "[0.0, 10.0]",
                "strictly increasing",
            ),
            ("[1.0, 250.0],", "[0.9, 250.0],", "thrusters.curve", "curve = [", "exactly 1"),
            ("radius_m = 0.213", "radius_m = 0.0", "hull.pontoons[0].radius_m", "radius_m", "not > 0"),
            ("n_rr = 800.0", "n_rr = nan", "damping.n_rr", "n_rr = nan", "NaN"),
            ("right_m = [-2.374, -1.027]", "right_m = [-2.374, -3.0]", "thrusters.right_m[1]", "right_m = [", "-3"),
        ] {
            assert!(WAMV_TOML.contains(from), "{from}");
            let text = WAMV_TOML.replacen(from, to, 1);
            let e = VehicleParams::from_toml_str(&text).unwrap_err();
            let line = robotx_config::line_of(&text, text.find(at).unwrap_or(0));
            assert_eq!((e.line, e.field.as_deref()), (Some(line), Some(field)), "{to}: {e}");
            assert!(e.reason.contains(says), "{to}: {e}");
        }
        // Every key is required: a vehicle has no default.
        let e = VehicleParams::from_toml_str(&WAMV_TOML.replacen("command_timeout_s = 1.0", "", 1)).unwrap_err();
        assert!(e.reason.contains("command_timeout_s") && e.field.as_deref() == Some("thrusters"), "{e}");
        let e = VehicleParams::from_toml_str("name = 'x'\nmass_kg = -1.0\n").unwrap_err();
        assert!(e.to_string().starts_with("vehicle: line "), "{e}");
    }
}
