//! The vehicle file: mass, inertia, hull, hydrodynamic damping, air drag and thrusters of a
//! catamaran, read from TOML (`data/vehicles/wamv.toml`, also embedded as [`WAMV_TOML`]).
//!
//! A file is parsed with unknown keys refused (so a typo is an error) and then validated field by
//! field: every rejection names the field and its allowed range ([`VehicleError::Invalid`]).
//! Units are SI; the body frame has x forward, y to port (left), z up, origin at the centre of mass.

use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The WAM-V vehicle file, embedded so the simulator works without any file on disk.
pub const WAMV_TOML: &str = include_str!("../../../data/vehicles/wamv.toml");

/// Why a vehicle file was refused.
#[derive(Debug, thiserror::Error)]
pub enum VehicleError {
    /// The file could not be read.
    #[error("cannot read vehicle file {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Not valid TOML, a missing or unknown field, or a value of the wrong type; the message
    /// names the field.
    #[error("vehicle file does not parse: {0}")]
    Parse(#[from] toml::de::Error),
    /// A field's value is outside its allowed range.
    #[error("vehicle field `{field}` is {value}, allowed: {allowed}")]
    Invalid {
        /// Dotted path of the field, e.g. `hull.pontoons[1].radius_m`.
        field: String,
        /// The value found.
        value: String,
        /// The allowed range, in words.
        allowed: &'static str,
    },
}

/// Everything the dynamics need to know about one vehicle.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleParams {
    /// Name, for logs.
    pub name: String,
    /// Total mass, kg.
    pub mass_kg: f64,
    /// Yaw moment of inertia about the centre of mass, kg m^2.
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
    /// Bounding box along body x, m.
    pub length_m: f64,
    /// Bounding box along body y, m.
    pub beam_m: f64,
    /// The pontoons, one collider each.
    pub pontoons: Vec<Pontoon>,
}

/// One pontoon: a cylinder along body x, seen from above as a capsule (rectangle with rounded
/// ends) of overall length `length_m` and half-width `radius_m`, centred at (0, `y_m`).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pontoon {
    /// Lateral position of its centre line, m (positive to port).
    pub y_m: f64,
    /// Overall length, m.
    pub length_m: f64,
    /// Radius, m.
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
    /// Surge, linear, N per m/s.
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
    /// N per (m/s)^2; 0.5 is VRX's `0.5 * v|v|`.
    pub coeff_n_s2_per_m2: f64,
}

/// The two thrusters of a differential ("H") drive. Each pushes along body +x at its position.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Thrusters {
    /// `[x, y]` of the left (port) thruster, m.
    pub left_m: [f64; 2],
    /// `[x, y]` of the right (starboard) thruster, m.
    pub right_m: [f64; 2],
    /// First-order lag of the force, `dF/dt = (F_cmd - F) / tau`, s; 0 means none.
    pub time_constant_s: f64,
    /// Without a new command for this long, the commanded thrust becomes zero, s.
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
        Self::from_toml_str(WAMV_TOML)
    }

    /// Parses and validates a vehicle file's text.
    pub fn from_toml_str(text: &str) -> Result<Self, VehicleError> {
        let p: Self = toml::from_str(text)?;
        p.validate()?;
        Ok(p)
    }

    /// Reads, parses and validates a vehicle file.
    pub fn from_file(path: &Path) -> Result<Self, VehicleError> {
        let text =
            std::fs::read_to_string(path).map_err(|source| VehicleError::Io { path: path.to_path_buf(), source })?;
        Self::from_toml_str(&text)
    }

    /// Checks every field against its allowed range.
    pub fn validate(&self) -> Result<(), VehicleError> {
        positive("mass_kg", self.mass_kg)?;
        positive("izz_kg_m2", self.izz_kg_m2)?;

        let h = &self.hull;
        positive("hull.length_m", h.length_m)?;
        positive("hull.beam_m", h.beam_m)?;
        if h.pontoons.is_empty() {
            return Err(invalid("hull.pontoons", "an empty list", "at least one pontoon"));
        }
        for (i, p) in h.pontoons.iter().enumerate() {
            within(&format!("hull.pontoons[{i}].y_m"), p.y_m, h.beam_m / 2.0, "finite, |y| <= hull.beam_m / 2")?;
            positive(&format!("hull.pontoons[{i}].radius_m"), p.radius_m)?;
            let f = format!("hull.pontoons[{i}].length_m");
            if !(p.length_m.is_finite() && p.length_m >= 2.0 * p.radius_m && p.length_m <= h.length_m) {
                return Err(invalid(&f, p.length_m, "2 * radius_m <= length <= hull.length_m"));
            }
        }

        let d = &self.damping;
        for (f, v) in [
            ("damping.x_u", d.x_u),
            ("damping.x_uu", d.x_uu),
            ("damping.y_v", d.y_v),
            ("damping.y_vv", d.y_vv),
            ("damping.n_r", d.n_r),
            ("damping.n_rr", d.n_rr),
        ] {
            non_negative(f, v)?;
        }
        non_negative("wind.coeff_n_s2_per_m2", self.wind.coeff_n_s2_per_m2)?;

        let t = &self.thrusters;
        for (side, pos) in [("left_m", t.left_m), ("right_m", t.right_m)] {
            within(&format!("thrusters.{side}[0]"), pos[0], h.length_m / 2.0, "finite, |x| <= hull.length_m / 2")?;
            within(&format!("thrusters.{side}[1]"), pos[1], h.beam_m / 2.0, "finite, |y| <= hull.beam_m / 2")?;
        }
        non_negative("thrusters.time_constant_s", t.time_constant_s)?;
        positive("thrusters.command_timeout_s", t.command_timeout_s)?;
        validate_curve(&t.curve)
    }
}

fn validate_curve(curve: &ThrustCurve) -> Result<(), VehicleError> {
    const F: &str = "thrusters.curve";
    let pts = &curve.0;
    if pts.len() < 2 {
        return Err(invalid(F, format!("{} points", pts.len()), "at least 2 [command, force] points"));
    }
    for (i, [c, f]) in pts.iter().enumerate() {
        if !c.is_finite() || !f.is_finite() {
            return Err(invalid(&format!("{F}[{i}]"), format!("[{c}, {f}]"), "finite numbers"));
        }
    }
    if pts[0][0] != -1.0 || pts[pts.len() - 1][0] != 1.0 {
        return Err(invalid(
            F,
            format!("commands {} .. {}", pts[0][0], pts[pts.len() - 1][0]),
            "commands from exactly -1 to exactly 1",
        ));
    }
    for (i, w) in pts.windows(2).enumerate() {
        if w[1][0] <= w[0][0] {
            return Err(invalid(&format!("{F}[{}]", i + 1), w[1][0], "commands strictly increasing"));
        }
        if w[1][1] < w[0][1] {
            return Err(invalid(&format!("{F}[{}]", i + 1), w[1][1], "forces non-decreasing (monotonic)"));
        }
    }
    if curve.max_reverse_n() > 0.0 || curve.max_forward_n() < 0.0 {
        return Err(invalid(F, "a curve not spanning zero", "F(-1) <= 0 <= F(1)"));
    }
    Ok(())
}

fn invalid(field: &str, value: impl ToString, allowed: &'static str) -> VehicleError {
    VehicleError::Invalid { field: field.to_owned(), value: value.to_string(), allowed }
}

fn positive(field: &str, v: f64) -> Result<(), VehicleError> {
    if v.is_finite() && v > 0.0 { Ok(()) } else { Err(invalid(field, v, "finite and > 0")) }
}

fn non_negative(field: &str, v: f64) -> Result<(), VehicleError> {
    if v.is_finite() && v >= 0.0 { Ok(()) } else { Err(invalid(field, v, "finite and >= 0")) }
}

fn within(field: &str, v: f64, limit: f64, allowed: &'static str) -> Result<(), VehicleError> {
    if v.is_finite() && v.abs() <= limit { Ok(()) } else { Err(invalid(field, v, allowed)) }
}

#[cfg(test)]
mod tests {
    use super::*;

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

    fn refused(from: &str, to: &str) -> String {
        assert!(WAMV_TOML.contains(from), "{from}");
        let text = WAMV_TOML.replacen(from, to, 1);
        let e = VehicleParams::from_toml_str(&text).unwrap_err();
        e.to_string()
    }

    #[test]
    fn malformed_vehicle_files_are_refused_naming_the_field() {
        let m = refused("mass_kg = 180.0", "mass_kg = 180.0\nmass_lb = 400.0");
        assert!(m.contains("mass_lb"), "{m}");
        let m = refused("x_uu = 150.0", "x_uu = 150.0\nx_uuu = 1.0");
        assert!(m.contains("x_uuu"), "{m}");
        let m = refused("mass_kg = 180.0", "mass_kg = -180.0");
        assert!(m.contains("`mass_kg`") && m.contains("-180") && m.contains("> 0"), "{m}");
        let m = refused("[0.0, 0.0],", "[0.0, 0.0],\n    [0.5, 300.0],");
        assert!(m.contains("thrusters.curve[3]") && m.contains("monotonic"), "{m}");
        let m = refused("[0.0, 0.0],", "[0.0, 0.0],\n    [0.0, 10.0],");
        assert!(m.contains("thrusters.curve[2]") && m.contains("strictly increasing"), "{m}");
        let m = refused("[1.0, 250.0],", "[0.9, 250.0],");
        assert!(m.contains("thrusters.curve") && m.contains("exactly 1"), "{m}");
        let m = refused("radius_m = 0.213", "radius_m = 0.0");
        assert!(m.contains("hull.pontoons[0].radius_m"), "{m}");
        let m = refused("n_rr = 800.0", "n_rr = nan");
        assert!(m.contains("damping.n_rr"), "{m}");
        let m = refused("command_timeout_s = 1.0", "");
        assert!(m.contains("command_timeout_s"), "{m}");
        let m = refused("right_m = [-2.374, -1.027]", "right_m = [-2.374, -3.0]");
        assert!(m.contains("thrusters.right_m[1]"), "{m}");
    }
}
