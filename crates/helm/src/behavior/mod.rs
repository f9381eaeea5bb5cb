//! Behaviors: each turns the situation into its own objective function over the domain and a
//! priority weight, or into nothing when it has nothing to say this tick.
//!
//! - [`waypoint`]: a list of points, with capture radius, slip radius, capture line and lead.
//! - [`gate`]: through a gate's midpoint, perpendicular to it.
//! - [`station`]: hold a point.
//! - [`dock`]: into a bay along its axis, hold at the berth, back out (bypassing the
//!   optimisation, as observation does).
//! - [`heading`]: hold a heading.
//! - [`route`]: a route around the obstacles when the straight line to a waypoint is blocked.
//! - [`avoid`]: one per obstacle, from the closest point of approach along each course with a
//!   turn model of the boat ([`turn`]), and the time to collision at each speed.

pub mod avoid;
pub mod dock;
pub mod gate;
pub mod heading;
pub mod route;
pub mod station;
pub mod turn;
pub mod waypoint;

use crate::domain::Domain;
use turn::TurnTable;

/// The boat as the behaviors see it in one tick.
#[derive(Clone, Copy, Debug)]
pub struct Situation<'a> {
    /// East, north, m.
    pub position: [f64; 2],
    /// ENU yaw, rad.
    pub yaw: f64,
    /// Speed along the heading, m/s.
    pub speed: f64,
    /// The decision space.
    pub domain: &'a Domain,
    /// Where a turn onto each course ends, for the avoidance behaviors.
    pub turn: &'a TurnTable,
}

/// A behavior's course profile: 100 at `bearing`, falling linearly to 0 at `base` rad off.
pub(crate) fn course_profile(domain: &Domain, bearing: f64, base: f64, out: &mut [f32]) {
    for (i, u) in out.iter_mut().enumerate().take(domain.courses) {
        let off = robotx_msgs::wrap_pi(domain.course(i) - bearing);
        *u = crate::domain::peak_utility(off, 0.0, base);
    }
}

/// A behavior's speed profile: 100 at `speed`, falling linearly to 0 at `width` m/s off.
pub(crate) fn speed_profile(domain: &Domain, speed: f64, width: f64, out: &mut [f32]) {
    for (j, u) in out.iter_mut().enumerate().take(domain.speeds) {
        *u = crate::domain::peak_utility(domain.speed(j) - speed, 0.0, width);
    }
}
