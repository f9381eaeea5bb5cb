//! The acoustic nodes in the simulator, under LockStep: the hydrophone blocks and the GPS
//! compass in, one bearing per ping out, and the pinger's position from them, checked against
//! the course's pinger.

use robotx_acoustic::{BearingNode, BearingParams, FusionParams, PingerNode};
use robotx_bus::LockStep;
use robotx_calib::Calibration;
use robotx_msgs::{Bearing, PingerEstimate, PingerParticles, topic, wrap_pi};
use robotx_sim::course::Pose;
use robotx_sim::sensors::config::SensorConfig;
use robotx_sim::{Course, Environment, Helmsman, SimNode};
use std::cell::RefCell;
use std::rc::Rc;
use std::time::Duration;

type Seen = (Vec<Bearing>, Vec<PingerEstimate>, Vec<PingerParticles>);

fn run(course: &Course, seconds: f64, thrust: (f32, f32)) -> Seen {
    let calib = Calibration::wamv().unwrap();
    let mut sensors = SensorConfig::robotx().unwrap();
    sensors.enabled.camera = false;
    sensors.enabled.lidar = false;
    let (sim, _) = SimNode::with_sensors(course, Environment::CALM, sensors, &calib, 5).unwrap();
    let mut ls = LockStep::new();
    ls.add(sim).unwrap();
    ls.add(robotx_nav::NavNode::new(course.origin)).unwrap();
    ls.add(Helmsman::constant(thrust.0, thrust.1)).unwrap();
    ls.add(robotx_drivers::estop::EStopChain::new(robotx_drivers::estop::ChainParams::default())).unwrap();
    let array = calib.hydrophone_array("t_array").unwrap();
    let node = BearingNode::new(array, BearingParams::default()).unwrap();
    ls.add(node).unwrap();
    ls.add(PingerNode::new(FusionParams::default(), &course.boundary_m, 0.1).unwrap()).unwrap();
    let seen: Rc<RefCell<Seen>> = Rc::default();
    let s = seen.clone();
    ls.tap::<topic::Bearing>(move |_, m| s.borrow_mut().0.push(*m)).unwrap();
    let s = seen.clone();
    ls.tap::<topic::Pinger>(move |_, m| s.borrow_mut().1.push(*m)).unwrap();
    let s = seen.clone();
    ls.tap::<topic::PingerParticles>(move |_, m| s.borrow_mut().2.push(*m)).unwrap();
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
    let (bearings, _, _) = run(&course, 9.0, (0.0, 0.0));
    // The world azimuth is the compass's yaw plus the array's bearing: its spread is both.
    let compass = SensorConfig::robotx().unwrap().gnss.heading_sigma_deg.to_radians();
    // A ping every 2 s.
    assert!(bearings.len() >= 4, "{} bearings in 9 s", bearings.len());
    for b in &bearings {
        // The boat lies still in calm water: the truth is seen from where it started.
        let truth = (p[1] - y).atan2(p[0] - x);
        let body = wrap_pi(b.azimuth_body - (truth - course.start.yaw_rad));
        let sigma = b.sigma as f64;
        assert!(
            body.abs() < (3.0 * sigma).max(1f64.to_radians()),
            "{b:?}: {:.2} deg off in the body",
            body.to_degrees()
        );
        let err = wrap_pi(b.azimuth - truth);
        let world = 3.0 * sigma.hypot(compass);
        assert!(err.abs() < world.max(1f64.to_radians()), "{b:?}: {:.2} deg off", err.to_degrees());
        assert!((b.frequency_hz - course.tasks.acoustic.pinger.frequency_hz as f32).abs() < 60.0, "{b:?}");
        assert!(b.quality > 0.5, "{b:?}");
    }
}

#[test]
fn a_pass_by_the_pinger_locates_it() {
    // 45 m west and 25 m south of the pinger, heading east at a slow cruise for a minute.
    let mut course = Course::robotx2014().unwrap();
    let p = course.tasks.acoustic.pinger.position_m;
    course.start = Pose { x_m: p[0] - 45.0, y_m: p[1] - 25.0, yaw_rad: 0.0 };
    let (bearings, estimates, clouds) = run(&course, 60.0, (0.35, 0.35));
    let last = estimates.last().expect("an estimate");
    let travelled = (bearings.last().unwrap().vehicle.x - bearings[0].vehicle.x)
        .hypot(bearings.last().unwrap().vehicle.y - bearings[0].vehicle.y);
    let err = (last.position.x - p[0]).hypot(last.position.y - p[1]);
    let gn = (last.cross_check.x - p[0]).hypot(last.cross_check.y - p[1]);
    eprintln!(
        "{} bearings over {travelled:.0} m, {} estimates; the last {err:.2} m off (Gauss-Newton {gn:.2} m), converged {}, cov {:?}",
        bearings.len(),
        estimates.len(),
        last.converged,
        last.covariance
    );
    assert!(bearings.len() >= 25, "{}", bearings.len());
    assert!(travelled > 20.0, "the boat must move: {travelled} m");
    assert!(err < 2.0, "{err} m off");
    assert!(gn < 3.0, "cross-check {gn} m off");
    assert!(last.converged && last.bearings as usize <= bearings.len());
    // The first estimates, after one bearing, are not converged.
    assert!(!estimates[0].converged);
    // The console's particles: one draw per estimate, of the filter's belief. The last draw's
    // mean and spread are the estimate's; the first, after one bearing, is a long ridge.
    assert_eq!(clouds.len(), estimates.len());
    let moments = |c: &PingerParticles| {
        let n = c.particles.len() as f64;
        let (mx, my) = c.particles.iter().fold((0.0, 0.0), |(a, b), q| (a + q.x / n, b + q.y / n));
        let (xx, yy) =
            c.particles.iter().fold((0.0, 0.0), |(a, b), q| (a + (q.x - mx).powi(2) / n, b + (q.y - my).powi(2) / n));
        (mx, my, xx + yy)
    };
    let end = clouds.last().unwrap();
    assert_eq!((end.particles.len(), end.total as usize), (PingerParticles::DRAW, FusionParams::default().particles));
    assert_eq!(end.stamp, last.stamp);
    let (mx, my, var) = moments(end);
    let est_var = last.covariance[0] + last.covariance[2];
    eprintln!(
        "last draw: mean {:.2} m from the estimate, spread {var:.3} m^2 against {est_var:.3}",
        (mx - last.position.x).hypot(my - last.position.y)
    );
    assert!((mx - last.position.x).hypot(my - last.position.y) < 0.5);
    assert!(var > 0.5 * est_var && var < 2.0 * est_var, "draw spread {var} against the estimate's {est_var}");
    let (_, _, first) = moments(&clouds[0]);
    assert!(first > 20.0 * var, "the first draw spreads {first} m^2, the last {var}");
}
