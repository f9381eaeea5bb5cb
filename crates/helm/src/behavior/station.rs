//! StationKeep: hold a point.
//!
//! The desired speed grows with the distance `r` to the point: 0 within `inner_m`, rising
//! linearly to `outer_speed` at `outer_m` but never under `min_speed` (the domain's first
//! speed step: below it the solver would round the creep to a stop short of the point),
//! `transit_speed` beyond. Outside `inner_m` the
//! course utility peaks at the bearing to the point; inside it is flat, so the solver keeps
//! the heading (its tie-break) and the speed loop brakes. Half course, half speed.

use super::{Situation, course_profile, speed_profile};
use crate::domain::Grid;

/// Parameters.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StationParams {
    /// No speed within this radius, m.
    pub inner_m: f64,
    /// Speed reaches `outer_speed` at this radius, m.
    pub outer_m: f64,
    /// Speed at `outer_m`, m/s.
    pub outer_speed: f64,
    /// Least speed outside `inner_m`, m/s.
    pub min_speed: f64,
    /// Speed beyond `outer_m`, m/s.
    pub transit_speed: f64,
    /// Speed utility falls to 0 this far off the desired speed, m/s.
    pub speed_width: f64,
    /// Priority weight.
    pub weight: f64,
}

impl Default for StationParams {
    /// Tighter than MOOS-IvP's 4 m / 15 m (a 1 m hold is asked for): 0.4 m, 6 m at 0.6 m/s.
    fn default() -> Self {
        Self {
            inner_m: 0.4,
            outer_m: 6.0,
            outer_speed: 0.6,
            min_speed: 0.2,
            transit_speed: 1.4,
            speed_width: 0.6,
            weight: 100.0,
        }
    }
}

/// The behavior.
#[derive(Clone, Debug)]
pub struct StationKeep {
    /// Parameters.
    pub params: StationParams,
    /// The point, ENU m.
    pub point: [f64; 2],
    course: Vec<f32>,
    speed: Vec<f32>,
}

impl StationKeep {
    /// Holding `point`, profiles sized for `domain`.
    pub fn new(params: StationParams, point: [f64; 2], domain: &crate::domain::Domain) -> Self {
        Self { params, point, course: vec![0.0; domain.courses], speed: vec![0.0; domain.speeds] }
    }

    /// The desired speed at distance `r`.
    pub fn desired_speed(&self, r: f64) -> f64 {
        let p = &self.params;
        if r <= p.inner_m {
            0.0
        } else if r <= p.outer_m {
            (p.outer_speed * (r - p.inner_m) / (p.outer_m - p.inner_m).max(1e-6)).max(p.min_speed)
        } else {
            p.transit_speed
        }
    }

    /// Builds the function; always active while the goal is set (`None` only for a
    /// non-finite point).
    pub fn build(&mut self, s: &Situation<'_>, grid: &mut Grid) -> Option<f32> {
        let (dx, dy) = (self.point[0] - s.position[0], self.point[1] - s.position[1]);
        let r = dx.hypot(dy);
        if !r.is_finite() {
            return None;
        }
        if r <= self.params.inner_m {
            self.course.fill(100.0);
        } else {
            course_profile(s.domain, dy.atan2(dx), std::f64::consts::PI, &mut self.course);
        }
        speed_profile(s.domain, self.desired_speed(r), self.params.speed_width, &mut self.speed);
        grid.set_separable(&self.course, &self.speed, 0.5, 0.5);
        Some(self.params.weight as f32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speed_grows_with_distance_and_the_heading_is_free_inside() {
        let d = crate::domain::Domain::default();
        let mut k = StationKeep::new(StationParams::default(), [0.0, 0.0], &d);
        assert_eq!(k.desired_speed(0.3), 0.0);
        assert!((k.desired_speed(3.2) - 0.3).abs() < 1e-9);
        assert_eq!(k.desired_speed(0.6), 0.2, "never a creep the domain rounds to 0");
        assert_eq!(k.desired_speed(20.0), 1.4);
        let t = crate::behavior::turn::TurnTable::new(&d);
        let mut g = Grid::new(&d);
        let s = Situation { position: [0.2, 0.0], yaw: 1.0, speed: 0.0, domain: &d, turn: &t };
        k.build(&s, &mut g).unwrap();
        // Flat in course, peaked at speed 0.
        assert_eq!(g.at(0, 0), g.at(200, 0));
        assert!(g.at(0, 0) > g.at(0, 3));
        // From 10 m east: west at 1.4 m/s.
        let s = Situation { position: [10.0, 0.0], ..s };
        k.build(&s, &mut g).unwrap();
        let best = (0..d.cells()).max_by(|&a, &b| g.values()[a].total_cmp(&g.values()[b])).unwrap();
        assert_eq!((best / d.speeds, best % d.speeds), (180, 7));
    }
}
