//! The turn model: where the boat is when it has turned onto each course.
//!
//! A boat at heading `psi` and surge `u` that turns onto course `theta` at the rate `omega`
//! sweeps `D = wrap(theta - psi)` in `|D| / omega` seconds. Were it to go where it points, it
//! would follow an arc of radius `R = u / omega` and end, relative to where it started, at
//!
//! `p(D) = sign(D) R (sin(psi + D) - sin psi, cos psi - cos(psi + D))`.
//!
//! It does not: a catamaran has no keel, and in the turn its velocity lags its heading. In
//! the body frame the sway `v` obeys `m dv/dt = -m u r - (Y_v + Y_vv |v|) v` (the first term
//! is the turning frame's), so a hard turn builds a skid outward of about `m u r / Y_v`
//! (0.3 m/s at 0.7 m/s and 19 deg/s on the WAM-V), and the skid left at the turn's end carries
//! the boat on sideways while it decays, `sign(v) (m / Y_vv) ln(1 + Y_vv |v| / Y_v)` metres.
//! With `mass_kg > 0` the table integrates that, from the sway the boat has now, for a hard
//! turn each way (`TURN_SUBSTEPS` steps a degree of heading), and each course's end is the
//! point reached plus the decay's drift; with `mass_kg = 0` it is the arc.
//!
//! The table holds, per course, that end point, the turn's midpoint, the time and length of
//! the turn. It depends on the boat, not on any obstacle: it is built once a tick and shared
//! by every avoidance behavior.

use crate::domain::Domain;
use robotx_msgs::wrap_pi;

/// The turn model's parameters.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TurnParams {
    /// Yaw rate of a hard turn, rad/s.
    pub rate: f64,
    /// The boat's mass for the skid, kg (0: no skid, the plain arc).
    pub mass_kg: f64,
    /// Linear sway drag, N per m/s.
    pub y_v: f64,
    /// Quadratic sway drag, N per (m/s)^2.
    pub y_vv: f64,
}

impl Default for TurnParams {
    /// 0.25 rad/s (14 deg/s): what the WAM-V's differential thrust gives against its yaw
    /// damping in the simulator; the skid of the WAM-V of `data/vehicles/wamv.toml` (180 kg,
    /// sway drag 100 N per m/s and 100 N per (m/s)^2).
    fn default() -> Self {
        Self { rate: 0.25, mass_kg: 180.0, y_v: 100.0, y_vv: 100.0 }
    }
}

/// Integration steps per domain step of heading.
const TURN_SUBSTEPS: usize = 2;

/// A hard turn one way, sampled at every `step` of heading from 0 to half a circle: the
/// position relative to the start and the sway there.
#[derive(Clone, Debug, Default)]
struct Track {
    pos: Vec<[f64; 2]>,
    sway: Vec<f64>,
}

impl TurnParams {
    /// The skid a steady turn at surge `u` and yaw rate `r` settles at, m/s (to the left;
    /// outward of the turn): `m u r = -(Y_v + Y_vv |v|) v` solved for `v`.
    pub fn steady_sway(&self, u: f64, r: f64) -> f64 {
        if self.mass_kg <= 0.0 || self.y_v <= 0.0 {
            return 0.0;
        }
        let f = self.mass_kg * u * r.abs();
        let v = if self.y_vv > 0.0 {
            (-self.y_v + (self.y_v * self.y_v + 4.0 * self.y_vv * f).sqrt()) / (2.0 * self.y_vv)
        } else {
            f / self.y_v
        };
        -v.copysign(u * r)
    }

    /// How far a sway `v` carries the boat sideways while the drag takes it out, m (signed).
    fn decay_drift(&self, v: f64) -> f64 {
        if self.mass_kg <= 0.0 || self.y_v <= 0.0 {
            return 0.0;
        }
        let drift = if self.y_vv > 0.0 {
            self.mass_kg / self.y_vv * (self.y_vv * v.abs() / self.y_v).ln_1p()
        } else {
            self.mass_kg * v.abs() / self.y_v
        };
        drift.copysign(v)
    }
}

/// Per course: the turn's end and midpoint relative to the boat (m), its time (s) and
/// length (m), and the course's unit vector.
#[derive(Clone, Debug, Default)]
pub struct TurnTable {
    /// End of the turn, relative to the boat, m.
    pub end: Vec<[f32; 2]>,
    /// Middle of the arc, relative to the boat, m.
    pub mid: Vec<[f32; 2]>,
    /// Time of the turn, s.
    pub time: Vec<f32>,
    /// Length of the arc, m.
    pub length: Vec<f32>,
    /// `(cos theta, sin theta)` of each course.
    pub dir: Vec<[f32; 2]>,
    /// The hard turns to the left and to the right.
    tracks: [Track; 2],
}

impl TurnTable {
    /// A table for `domain` (allocates; [`TurnTable::update`] then never does).
    pub fn new(domain: &Domain) -> Self {
        let n = domain.courses;
        let dir = (0..n).map(|i| domain.course(i).sin_cos()).map(|(s, c)| [c as f32, s as f32]).collect();
        let track = || Track { pos: Vec::with_capacity(n / 2 + 3), sway: Vec::with_capacity(n / 2 + 3) };
        Self {
            end: vec![[0.0; 2]; n],
            mid: vec![[0.0; 2]; n],
            time: vec![0.0; n],
            length: vec![0.0; n],
            dir,
            tracks: [track(), track()],
        }
    }

    /// The table for a boat at heading `yaw` with surge `speed` (negative counts as 0) and
    /// sway `sway` (m/s, to the left).
    pub fn update(&mut self, domain: &Domain, yaw: f64, speed: f64, sway: f64, p: &TurnParams) {
        let omega = p.rate.max(1e-3);
        let u = if speed.is_finite() { speed.max(0.0) } else { 0.0 };
        let v0 = if sway.is_finite() && p.mass_kg > 0.0 { sway } else { 0.0 };
        let n = domain.courses.min(self.end.len());
        if n == 0 {
            return;
        }
        let step = std::f64::consts::TAU / domain.courses as f64;
        for (k, sign) in [(0, 1.0), (1, -1.0)] {
            self.tracks[k].integrate(yaw, u, v0, sign * omega, step, p);
        }
        for i in 0..n {
            let d = wrap_pi(domain.course(i) - yaw);
            let track = &self.tracks[usize::from(d < 0.0)];
            let (at, v) = track.at(d.abs() / step);
            let (at_mid, _) = track.at(0.5 * d.abs() / step);
            // The skid left at the turn's end carries the boat on across its new heading.
            let (s, c) = (yaw + d).sin_cos();
            let drift = p.decay_drift(v);
            self.end[i] = [(at[0] - drift * s) as f32, (at[1] + drift * c) as f32];
            self.mid[i] = [at_mid[0] as f32, at_mid[1] as f32];
            self.time[i] = (d.abs() / omega) as f32;
            self.length[i] = (u * d.abs() / omega) as f32;
        }
    }
}

impl Track {
    /// Integrates a turn at the yaw rate `r` (rad/s, signed) from heading `yaw`, surge `u`
    /// and sway `v`, storing a point every heading `step` to just past half a circle.
    fn integrate(&mut self, yaw: f64, u: f64, v: f64, r: f64, step: f64, p: &TurnParams) {
        let samples = (std::f64::consts::PI / step).ceil() as usize + 2;
        self.pos.clear();
        self.sway.clear();
        let dt = step / r.abs() / TURN_SUBSTEPS as f64;
        let (mut x, mut y, mut psi, mut v) = (0.0, 0.0, yaw, v);
        self.pos.push([x, y]);
        self.sway.push(v);
        let skid = p.mass_kg > 0.0;
        for _ in 1..samples {
            for _ in 0..TURN_SUBSTEPS {
                // The heading at the middle of the step: exact for the arc but for O(dt^3).
                let (s, c) = (psi + 0.5 * r * dt).sin_cos();
                x += (u * c - v * s) * dt;
                y += (u * s + v * c) * dt;
                if skid {
                    // Semi-implicit in the drag, so a large step cannot overshoot.
                    let drag = (p.y_v + p.y_vv * v.abs()) / p.mass_kg;
                    v = (v - u * r * dt) / (1.0 + drag * dt);
                }
                psi += r * dt;
            }
            self.pos.push([x, y]);
            self.sway.push(v);
        }
    }

    /// Position and sway `a` steps of heading into the turn (linear between samples).
    fn at(&self, a: f64) -> ([f64; 2], f64) {
        let last = self.pos.len().saturating_sub(1);
        if last == 0 {
            return (self.pos.first().copied().unwrap_or([0.0; 2]), self.sway.first().copied().unwrap_or(0.0));
        }
        let a = a.clamp(0.0, last as f64);
        let k = (a.floor() as usize).min(last - 1);
        let f = a - k as f64;
        let (p0, p1) = (self.pos[k], self.pos[k + 1]);
        (
            [p0[0] + f * (p1[0] - p0[0]), p0[1] + f * (p1[1] - p0[1])],
            self.sway[k] + f * (self.sway[k + 1] - self.sway[k]),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// No skid: the plain arc.
    const ARC: TurnParams = TurnParams { rate: 0.25, mass_kg: 0.0, y_v: 100.0, y_vv: 100.0 };

    #[test]
    fn a_quarter_turn_ends_a_radius_ahead_and_aside() {
        let d = Domain::default();
        let mut t = TurnTable::new(&d);
        // Heading north at 1 m/s, 0.25 rad/s: R = 4 m. A turn to the west (left) ends 4 m
        // north and 4 m west; to the east, 4 m north and 4 m east.
        t.update(&d, std::f64::consts::FRAC_PI_2, 1.0, 0.0, &ARC);
        let (w, e) = (t.end[180], t.end[0]);
        assert!((w[0] + 4.0).abs() < 1e-3 && (w[1] - 4.0).abs() < 1e-3, "{w:?}");
        assert!((e[0] - 4.0).abs() < 1e-3 && (e[1] - 4.0).abs() < 1e-3, "{e:?}");
        assert!((t.time[180] - std::f32::consts::TAU).abs() < 1e-3);
        assert!((t.length[0] - std::f32::consts::TAU).abs() < 1e-3);
        // The arc's middle, 45 deg in: R (1 - cos 45, sin 45) aside and ahead.
        let m = t.mid[180];
        assert!((m[0] + 4.0 * (1.0 - std::f32::consts::FRAC_1_SQRT_2)).abs() < 1e-3, "{m:?}");
        // No turn: nowhere to go; stopped: turning in place.
        assert!(t.end[90][0].abs() < 1e-6 && t.end[90][1].abs() < 1e-6);
        t.update(&d, 0.0, 0.0, 0.0, &ARC);
        assert!(t.end.iter().all(|p| p[0].abs() < 1e-6 && p[1].abs() < 1e-6));
    }

    #[test]
    fn a_hard_turn_skids_outward_and_the_skid_carries_on_after_it() {
        let d = Domain::default();
        let (mut arc, mut skid) = (TurnTable::new(&d), TurnTable::new(&d));
        // Heading east at 1 m/s, a quarter turn to the left (north).
        arc.update(&d, 0.0, 1.0, 0.0, &ARC);
        skid.update(&d, 0.0, 1.0, 0.0, &TurnParams::default());
        let (a, s) = (arc.end[90], skid.end[90]);
        // The arc ends 4 m ahead and 4 m to the left. The skid is outward, to the right of
        // the turn: it ends further east (it went on east longer) and less far north
        // (after the turn, heading north, the skid left carries it on east).
        // 1.8 m further on and 1.0 m less far round (2.0 m from the arc's end).
        assert!((1.7..1.85).contains(&(s[0] - a[0])), "outward: {s:?} against {a:?}");
        assert!((0.9..1.05).contains(&(a[1] - s[1])), "less far round: {s:?} against {a:?}");
        // The sway there is outward and near its steady value m u r / (Y_v + Y_vv |v|):
        // 180 * 0.25 / (100 + 100 v) at v = 0.32 m/s.
        let v = skid.tracks[0].at(90.0).1;
        assert!((-0.36..-0.25).contains(&v), "{v}");
        let steady = TurnParams::default().steady_sway(1.0, 0.25);
        assert!((v - steady).abs() < 0.02, "{v} against the steady {steady}");
        // The same with the boat's present skid: a boat already sliding right ends further
        // right on the straight course.
        skid.update(&d, 0.0, 1.0, -0.3, &TurnParams::default());
        assert!(skid.end[0][1] < -0.2, "{:?}", skid.end[0]);
        // Mirror images each way.
        skid.update(&d, 0.0, 1.0, 0.0, &TurnParams::default());
        let (l, r) = (skid.end[90], skid.end[270]);
        assert!((l[0] - r[0]).abs() < 1e-3 && (l[1] + r[1]).abs() < 1e-3, "{l:?} {r:?}");
    }

    #[test]
    fn the_decay_drift_is_the_integral_of_the_sway() {
        let p = TurnParams::default();
        // Integrate m dv/dt = -(Y_v + Y_vv |v|) v by small steps.
        let (mut v, mut x, dt) = (0.4f64, 0.0, 1e-4);
        for _ in 0..200_000 {
            x += v * dt;
            v -= (p.y_v + p.y_vv * v.abs()) * v / p.mass_kg * dt;
        }
        assert!((p.decay_drift(0.4) - x).abs() < 1e-3, "{} {x}", p.decay_drift(0.4));
        assert!((p.decay_drift(-0.4) + x).abs() < 1e-3);
        assert_eq!(ARC.decay_drift(0.4), 0.0);
    }
}
