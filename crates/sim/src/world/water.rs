//! The forces of the water and the air on a moored floating object, and its mooring.
//!
//! For an object of mass `m`, footprint width `d` (twice its footprint radius), waterplane area
//! `A` and height above the waterline `H` (top of its solids), with `V` its velocity over ground,
//! `C` the current, `W` the wind, `p` its position and `a` its anchor:
//!
//! - draft `h = m / (rho_w A)` (it floats: displaced volume `m / rho_w` over the waterplane);
//! - water drag `F_w = -(b + c_w |u|) u`, `u = V - C`, with `c_w = rho_w Cd_w d h / 2` (quadratic
//!   drag of the submerged side) and `b = 2 zeta sqrt(k m)`, an equivalent linear damping (chain,
//!   wave radiation) of damping ratio `zeta` against the mooring, so a displaced buoy settles;
//! - air drag `F_a = c_a |w| w`, `w = W - V`, `c_a = rho_a Cd_a d H / 2`;
//! - mooring spring `F_m = -k (p - a)` (slack 0, `k` the catalogue's `stiffness_n_per_m`);
//! - the rope: inextensible at the swing radius `r_s`. After each step an object found beyond it
//!   is put back on the circle (just inside, by [`ROPE_MARGIN_M`], so the `f32` state never reads
//!   past it) and loses its outward radial velocity (an inelastic jerk of the rope).
//!
//! In steady current alone a buoy sits where `k |p - a| = b |C| + c_w |C|^2`: a marker buoy
//! (20 kg, k = 40 N/m) in 0.5 m/s about 0.48 m down-current of its anchor.

use crate::catalogue::{Flat, ObjectKind, Solid};

/// Water density, kg/m^3.
pub const RHO_WATER: f64 = 1025.0;
/// Air density, kg/m^3.
pub const RHO_AIR: f64 = 1.225;
/// How far inside the swing radius the rope puts an object back, m.
pub const ROPE_MARGIN_M: f64 = 1e-4;

/// Coefficients of [`Drag`], common to all objects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WaterParams {
    /// Drag coefficient of the submerged part, `Cd_w`.
    pub water_cd: f64,
    /// Drag coefficient of the part above water, `Cd_a`.
    pub air_cd: f64,
    /// Damping ratio of the equivalent linear damping against the mooring, `zeta`.
    pub damping_ratio: f64,
}

impl Default for WaterParams {
    fn default() -> Self {
        Self { water_cd: 1.0, air_cd: 1.0, damping_ratio: 0.5 }
    }
}

/// One object's drag and mooring coefficients (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drag {
    /// Linear water damping `b`, N s/m.
    pub linear_n_s_per_m: f64,
    /// Quadratic water drag `c_w`, N s^2/m^2.
    pub water_n_s2_per_m2: f64,
    /// Quadratic air drag `c_a`, N s^2/m^2.
    pub air_n_s2_per_m2: f64,
    /// Mooring stiffness `k`, N/m.
    pub stiffness_n_per_m: f64,
    /// Swing radius `r_s`, m.
    pub swing_radius_m: f64,
}

impl Drag {
    /// The coefficients of a floating kind of mass `mass_kg` moored with stiffness `k` and swing
    /// radius `swing_m`.
    pub fn of(kind: &ObjectKind, mass_kg: f64, k: f64, swing_m: f64, p: &WaterParams) -> Self {
        let d = 2.0 * kind.footprint_radius();
        let area = waterplane_area(&kind.footprint);
        let draft = if area > 0.0 { mass_kg / (RHO_WATER * area) } else { 0.0 };
        Self {
            linear_n_s_per_m: 2.0 * p.damping_ratio * (k * mass_kg).sqrt(),
            water_n_s2_per_m2: 0.5 * RHO_WATER * p.water_cd * d * draft,
            air_n_s2_per_m2: 0.5 * RHO_AIR * p.air_cd * d * height_above_water(&kind.solids),
            stiffness_n_per_m: k,
            swing_radius_m: swing_m,
        }
    }

    /// The force on the object, ENU N, at `pos` with velocity `vel` over ground, moored at
    /// `anchor`, in `current` and `wind` (all ENU, m and m/s).
    pub fn force(&self, pos: [f64; 2], vel: [f64; 2], anchor: [f64; 2], current: [f64; 2], wind: [f64; 2]) -> [f64; 2] {
        let u = [vel[0] - current[0], vel[1] - current[1]];
        let w = [wind[0] - vel[0], wind[1] - vel[1]];
        let (su, sw) = (u[0].hypot(u[1]), w[0].hypot(w[1]));
        let water = self.linear_n_s_per_m + self.water_n_s2_per_m2 * su;
        let air = self.air_n_s2_per_m2 * sw;
        let k = self.stiffness_n_per_m;
        std::array::from_fn(|i| -water * u[i] + air * w[i] - k * (pos[i] - anchor[i]))
    }
}

/// The rope's correction of an object at `pos` moving at `vel` moored at `anchor` with swing
/// radius `r_s`: `None` within the radius, else the new position and velocity.
pub fn rope(pos: [f64; 2], vel: [f64; 2], anchor: [f64; 2], r_s: f64) -> Option<([f64; 2], [f64; 2])> {
    let e = [pos[0] - anchor[0], pos[1] - anchor[1]];
    let r = e[0].hypot(e[1]);
    if !(r > r_s && r > 0.0) {
        return None;
    }
    let n = [e[0] / r, e[1] / r];
    let keep = (r_s - ROPE_MARGIN_M).max(0.0);
    let p = [anchor[0] + n[0] * keep, anchor[1] + n[1] * keep];
    let outward = (vel[0] * n[0] + vel[1] * n[1]).max(0.0);
    Some((p, [vel[0] - outward * n[0], vel[1] - outward * n[1]]))
}

/// Total area of the footprint parts, m^2 (overlaps counted twice).
pub fn waterplane_area(footprint: &[Flat]) -> f64 {
    footprint
        .iter()
        .map(|f| match *f {
            Flat::Circle { radius_m, .. } => std::f64::consts::PI * radius_m * radius_m,
            Flat::Rect { size_m, .. } => size_m[0] * size_m[1],
        })
        .sum()
}

/// Moment of inertia about the object origin of mass `m` spread over the footprint by area,
/// kg m^2: each part `m_i (r^2 / 2)` (disc) or `m_i (a^2 + b^2) / 12` (rectangle), plus
/// `m_i |c_i|^2`.
pub fn footprint_inertia(footprint: &[Flat], m: f64) -> f64 {
    let area = waterplane_area(footprint);
    if area <= 0.0 {
        return 0.0;
    }
    footprint
        .iter()
        .map(|f| {
            let part = waterplane_area(std::slice::from_ref(f));
            let mi = m * part / area;
            let c = f.centre();
            let own = match *f {
                Flat::Circle { radius_m, .. } => radius_m * radius_m / 2.0,
                Flat::Rect { size_m, .. } => (size_m[0] * size_m[0] + size_m[1] * size_m[1]) / 12.0,
            };
            mi * (own + c[0] * c[0] + c[1] * c[1])
        })
        .sum()
}

/// Top of the highest solid above the waterline, m (0 if all are under water).
fn height_above_water(solids: &[Solid]) -> f64 {
    solids
        .iter()
        .map(|s| match *s {
            Solid::Sphere { radius_m, at_m } => at_m[2] + radius_m,
            Solid::Cylinder { height_m, at_m, .. } => at_m[2] + height_m,
            Solid::Box { size_m, at_m } => at_m[2] + size_m[2],
        })
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalogue::Catalogue;

    #[test]
    fn a_marker_buoy_settles_half_a_metre_down_a_half_metre_per_second_current() {
        let c = Catalogue::robotx().unwrap();
        let k = c.get("marker_buoy").unwrap();
        let d = Drag::of(k, 20.0, 40.0, 1.0, &WaterParams::default());
        // Steady state: k x = b C + c_w C^2.
        let x = (d.linear_n_s_per_m * 0.5 + d.water_n_s2_per_m2 * 0.25) / 40.0;
        assert!((0.4..0.6).contains(&x), "{x} {d:?}");
        let f = d.force([x, 0.0], [0.0; 2], [0.0; 2], [0.5, 0.0], [0.0; 2]);
        assert!(f[0].abs() < 1e-9 && f[1] == 0.0, "{f:?}");
    }

    #[test]
    fn the_rope_puts_an_object_back_inside_and_stops_it_going_out() {
        let (p, v) = rope([2.0, 0.0], [1.0, 1.0], [0.0; 2], 1.0).unwrap();
        assert!(p[0] < 1.0 && p[0] > 0.999 && p[1] == 0.0, "{p:?}");
        assert_eq!(v, [0.0, 1.0]);
        assert!(rope([0.5, 0.0], [1.0, 0.0], [0.0; 2], 1.0).is_none());
        // Coming back in: no change to the velocity.
        let (_, v) = rope([1.5, 0.0], [-1.0, 0.0], [0.0; 2], 1.0).unwrap();
        assert_eq!(v, [-1.0, 0.0]);
    }
}
