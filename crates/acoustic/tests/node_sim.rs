//! The bearing node in the simulator, under LockStep: the hydrophone blocks and the GPS
//! compass in, one bearing per ping out, checked against the course's pinger.

use robotx_acoustic::{BearingNode, BearingParams};
use robotx_bus::LockStep;
use robotx_calib::Calibration;
use robotx_msgs::{Bearing, topic, wrap_pi};
use robotx_sim::course::Pose;
use robotx_sim::sensors::config::SensorConfig;
use robotx_sim::{Course, Environment, Helmsman, SimNode};
use std::cell::RefCell;
use std::rc::Rc;
use std::time::Duration;

fn run(course: &Course, seconds: f64, thrust: (f32, f32)) -> Vec<Bearing> {
    let calib = Calibration::wamv().unwrap();
    let mut sensors = SensorConfig::robotx().unwrap();
    sensors.enabled.camera = false;
    sensors.enabled.lidar = false;
    let (sim, _) = SimNode::with_sensors(course, Environment::CALM, sensors, &calib, 5).unwrap();
    let mut ls = LockStep::new();
    ls.add(sim).unwrap();
    ls.add(Helmsman::constant(thrust.0, thrust.1)).unwrap();
    let array = calib.hydrophone_array("t_array").unwrap();
    let node = BearingNode::new(array, BearingParams::default(), course.origin).unwrap();
    ls.add(node).unwrap();
    let seen: Rc<RefCell<Vec<Bearing>>> = Rc::default();
    let s = seen.clone();
    ls.tap::<topic::Bearing>(move |_, m| s.borrow_mut().push(*m)).unwrap();
    ls.run_for(Duration::from_secs_f64(seconds));
    drop(ls);
    Rc::try_unwrap(seen).ok().unwrap().into_inner()
}

#[test]
fn each_ping_gives_a_bearing_to_the_pinger() {
    // 30 m west of the pinger and 10 m south, heading north-east, still.
    let mut course = Course::robotx2014().unwrap();
    let p = course.tasks.acoustic.pinger.position_m;
    let (x, y) = (p[0] - 30.0, p[1] - 10.0);
    course.start = Pose { x_m: x, y_m: y, yaw_rad: 0.8 };
    let bearings = run(&course, 9.0, (0.0, 0.0));
    // A ping every 2 s.
    assert!(bearings.len() >= 4, "{} bearings in 9 s", bearings.len());
    for b in &bearings {
        let truth = (p[1] - b.vehicle.y).atan2(p[0] - b.vehicle.x);
        let err = wrap_pi(b.azimuth - truth);
        assert!(err.abs() < (3.0 * b.sigma as f64).max(1f64.to_radians()), "{b:?}: {:.2} deg off", err.to_degrees());
        assert!((b.frequency_hz - course.tasks.acoustic.pinger.frequency_hz as f32).abs() < 60.0, "{b:?}");
        assert!(b.quality > 0.5, "{b:?}");
    }
}
