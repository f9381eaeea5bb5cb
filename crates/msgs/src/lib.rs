//! Every message type of the robotx stack and every topic name, defined once (PX4's uORB idea).
//!
//! # Units and frames
//! - SI units throughout: metres, seconds, radians, m/s, newtons, pascals. Names carry the unit
//!   when it is not SI base (`lat_deg`, `snr_db`).
//! - Positions are in the local ENU (East, North, Up) frame in metres, anchored at a
//!   [`GeoOrigin`] (the course's geodetic origin).
//! - Yaw is ENU: from East, counter-clockwise, radians in (-pi, pi]. The body frame has x forward,
//!   y to port, z up; sensor frames likewise (x forward, y left, z up).
//! - Stamps are [`Stamp`]s: nanoseconds on the clock the executor hands out (simulated time
//!   under `LockStep`, UTC under `Realtime`).
//! - Floats are finite: a message never carries NaN (validity flags say when a field is unset).
//!
//! # Layout
//! Every type is `#[repr(C)]` and [`ZeroCopySend`](iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend):
//! no heap, no pointers, so a publisher writes it straight into shared memory. Bounded lists use
//! [`FixedVec`], strings [`FixedStr`]. Large payloads (scans, images, audio) are slice topics: a
//! metadata header plus a slice of plain-old-data elements.

pub mod control;
pub mod fixed;
pub mod geo;
pub mod geometry;
pub mod mission;
pub mod nav;
pub mod perception;
pub mod sensors;
pub mod sim;
pub mod system;
pub mod time;
pub mod topic;

pub use control::*;
pub use fixed::{CapacityError, FixedStr, FixedVec};
pub use geo::{GeoOrigin, MAX_REGION, Point2, Pose2, Region, compass_deg_from_yaw, yaw_from_compass_deg};
pub use geometry::{
    convex_signed_distance, cross, crosses_right_of, edge_inverse_slope, point_segment_distance, point_segment_offset,
    polygon_contains, twice_signed_area, wrap_pi,
};
pub use mission::*;
pub use nav::*;
pub use perception::*;
pub use sensors::*;
pub use sim::*;
pub use system::*;
pub use time::{ClockTick, Stamp};
pub use topic::{Element, Message, SliceTopic, Topic};

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip<T: Message>(v: T) {
        let j = serde_json::to_vec(&v).unwrap();
        let back: T = serde_json::from_slice(&j).unwrap();
        assert_eq!(back, v, "{}", String::from_utf8_lossy(&j));
    }

    #[test]
    fn messages_round_trip_through_json_exactly() {
        let mut obs = ObstacleList { stamp: Stamp(5), ..Default::default() };
        let mut o = Obstacle { id: 3, feature_id: 9, buffer_m: 1.5, colour: Colour::Red, ..Default::default() };
        for k in 0..6 {
            let a = k as f64 * std::f64::consts::FRAC_PI_3;
            o.polygon.push(Point2 { x: 10.0 + a.cos() * 0.1234567890123, y: -3.0 + a.sin() / 3.0 }).unwrap();
        }
        obs.obstacles.push(o).unwrap();
        round_trip(obs);
        round_trip(NavState {
            stamp: Stamp(123_456_789),
            origin: GeoOrigin { lat_deg: -33.724223, lon_deg: 150.679736, alt_m: 1.0 },
            pose: Pose2 { x: 0.1, y: 1e-300, yaw: -std::f64::consts::PI },
            vx: 1.0 / 3.0,
            valid: true,
            ..Default::default()
        });
        round_trip(HelmDecision {
            reason: FixedStr::truncated("every course collides within 20 s"),
            mode: HelmMode::AllStop,
            ..Default::default()
        });
        round_trip(LightSequence {
            colours: [Colour::Red, Colour::Blue, Colour::Red],
            complete: true,
            ..Default::default()
        });
    }

    #[test]
    fn schemas_generate_for_every_message() {
        let s = schemars::schema_for!(ObstacleList);
        let j = serde_json::to_string(&s).unwrap();
        assert!(j.contains("polygon") && j.contains("maxItems"), "{j}");
    }
}
