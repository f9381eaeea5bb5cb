//! ConstantHeading: hold a heading at a speed. Course utility 100 within `peak / 2` of the
//! heading, falling to 0 over `base` beyond; speed utility peaked at the speed.

use super::{Situation, speed_profile};
use crate::domain::{Grid, peak_utility};

/// Parameters.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HeadingParams {
    /// Full width of the flat top, rad.
    pub peak: f64,
    /// Width of the fall to 0 beyond the top, rad.
    pub base: f64,
    /// Speed, m/s.
    pub speed: f64,
    /// Speed utility falls to 0 this far off, m/s.
    pub speed_width: f64,
    /// Priority weight.
    pub weight: f64,
}

impl Default for HeadingParams {
    /// MOOS-IvP's 10 deg peak and 170 deg base.
    fn default() -> Self {
        Self { peak: 10f64.to_radians(), base: 170f64.to_radians(), speed: 1.0, speed_width: 1.4, weight: 100.0 }
    }
}

/// The behavior.
#[derive(Clone, Debug)]
pub struct ConstantHeading {
    /// Parameters.
    pub params: HeadingParams,
    /// ENU yaw to hold, rad.
    pub heading: f64,
    course: Vec<f32>,
    speed: Vec<f32>,
}

impl ConstantHeading {
    /// Holding `heading`, profiles sized for `domain`.
    pub fn new(params: HeadingParams, heading: f64, domain: &crate::domain::Domain) -> Self {
        Self { params, heading, course: vec![0.0; domain.courses], speed: vec![0.0; domain.speeds] }
    }

    /// Builds the function (`None` for a non-finite heading).
    pub fn build(&mut self, s: &Situation<'_>, grid: &mut Grid) -> Option<f32> {
        if !self.heading.is_finite() {
            return None;
        }
        let d = s.domain;
        for (i, u) in self.course.iter_mut().enumerate() {
            *u = peak_utility(robotx_msgs::wrap_pi(d.course(i) - self.heading), self.params.peak, self.params.base);
        }
        speed_profile(d, self.params.speed, self.params.speed_width, &mut self.speed);
        grid.set_separable(&self.course, &self.speed, 0.5, 0.5);
        Some(self.params.weight as f32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_within_the_peak_and_zero_behind() {
        let d = crate::domain::Domain::default();
        let t = crate::behavior::turn::TurnTable::new(&d);
        let mut h = ConstantHeading::new(HeadingParams::default(), 0.0, &d);
        let mut g = Grid::new(&d);
        let s = Situation { position: [0.0, 0.0], yaw: 0.0, speed: 0.0, domain: &d, turn: &t };
        h.build(&s, &mut g).unwrap();
        let j = d.nearest_speed(1.0);
        assert_eq!(g.at(0, j), g.at(4, j));
        assert_eq!(g.at(0, j), g.at(356, j));
        assert!(g.at(30, j) < g.at(5, j));
        assert_eq!(g.at(180, j), 50.0, "course part 0, speed part 100");
    }
}
