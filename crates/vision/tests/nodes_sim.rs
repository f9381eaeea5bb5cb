//! The vision nodes in the simulator, under LockStep with the lidar node: the camera's frames,
//! the lidar's features and the GPS compass's fixes and headings in, colour votes and the light
//! sequence out, checked against the simulator's truth.

use robotx_bus::LockStep;
use robotx_calib::Calibration;
use robotx_lidar::{LidarConfig, LidarNode};
use robotx_msgs::{Colour, ColourVotes, LightSequence, TruthObjects, topic};
use robotx_sim::course::Pose;
use robotx_sim::sensors::config::SensorConfig;
use robotx_sim::{Catalogue, Course, Environment, Helmsman, SimNode};
use robotx_vision::{ColourNode, LightNode, PanelGeometry};
use std::cell::RefCell;
use std::rc::Rc;
use std::time::Duration;

#[derive(Default)]
struct Seen {
    votes: Vec<ColourVotes>,
    features: Vec<robotx_msgs::FeatureList>,
    light: Vec<LightSequence>,
    objects: Option<TruthObjects>,
}

fn run(course: &Course, seconds: f64, thrust: (f32, f32)) -> Seen {
    let calib = Calibration::wamv().unwrap();
    let camera = calib.camera("front").unwrap().clone();
    let mut sensors = SensorConfig::robotx().unwrap();
    sensors.enabled.hydrophones = false;
    let (sim, _) = SimNode::with_sensors(course, Environment::CALM, sensors, &calib, 3).unwrap();
    let catalogue = Catalogue::robotx().unwrap();
    let light = catalogue.get("light_buoy").and_then(|k| k.light.clone()).unwrap();
    let panel = PanelGeometry {
        centre: course.tasks.light_buoy.buoy.position_m,
        z_m: light.panel_z_m,
        size_m: light.panel_size_m,
    };
    let mut ls = LockStep::new();
    ls.add(sim).unwrap();
    ls.add(Helmsman::constant(thrust.0, thrust.1)).unwrap();
    let lidar = LidarConfig { boundary_enu_m: course.boundary_m.clone(), ..Default::default() };
    ls.add(LidarNode::new(lidar, course.origin).unwrap()).unwrap();
    ls.add(ColourNode::new(camera.clone(), course.origin)).unwrap();
    ls.add(LightNode::new(camera, course.origin, panel)).unwrap();
    let seen: Rc<RefCell<Seen>> = Rc::default();
    let s = seen.clone();
    ls.tap::<topic::Colours>(move |_, m| s.borrow_mut().votes.push(*m)).unwrap();
    let s = seen.clone();
    ls.tap::<topic::LidarFeatures>(move |_, m| s.borrow_mut().features.push(*m)).unwrap();
    let s = seen.clone();
    ls.tap::<topic::LightSequence>(move |_, m| s.borrow_mut().light.push(*m)).unwrap();
    let s = seen.clone();
    ls.tap::<topic::TruthObjects>(move |_, m| s.borrow_mut().objects = Some(*m)).unwrap();
    ls.run_for(Duration::from_secs_f64(seconds));
    drop(ls);
    Rc::try_unwrap(seen).ok().unwrap().into_inner()
}

#[test]
fn lidar_features_get_the_colours_of_their_buoys() {
    let course = Course::robotx2014().unwrap();
    let seen = run(&course, 10.0, (0.25, 0.25));
    let objects = seen.objects.unwrap();
    // Each vote's feature, by id, from the newest feature list that has it; its nearest object.
    let (mut right, mut total) = (0, 0);
    let mut wrong = Vec::new();
    for v in seen.votes.iter().flat_map(|l| l.votes.iter()) {
        let Some(f) = seen.features.iter().rev().flat_map(|l| l.features.iter()).find(|f| f.id == v.feature_id) else {
            continue;
        };
        let near = objects
            .objects
            .iter()
            .filter(|o| o.colour != Colour::Unknown)
            .map(|o| ((o.position.x - f.position.x).hypot(o.position.y - f.position.y), o))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        let Some((d, o)) = near.filter(|(d, _)| *d < 2.0) else { continue };
        total += 1;
        if o.colour == v.colour {
            right += 1;
        } else {
            wrong.push(format!(
                "{} {:?} at {d:.1} m from feature {}: voted {:?} ({:.2})",
                o.kind.as_str(),
                o.colour,
                f.id,
                v.colour,
                v.confidence
            ));
        }
    }
    for w in wrong.iter().take(20) {
        eprintln!("{w}");
    }
    eprintln!("{right} of {total} votes right in {} frames", seen.votes.len());
    assert!(seen.votes.len() >= 80, "{} vote lists", seen.votes.len());
    assert!(total >= 150, "only {total} votes on buoys");
    assert!(right as f64 >= 0.95 * total as f64, "{right} of {total} votes right");
}

#[test]
fn the_light_node_reports_the_sequence_shown() {
    // Start 15 m west of the light buoy, facing it.
    let mut course = Course::robotx2014().unwrap();
    let b = course.tasks.light_buoy.buoy.position_m;
    course.start = Pose { x_m: b[0] - 15.0, y_m: b[1], yaw_rad: 0.0 };
    let seen = run(&course, 12.0, (0.0, 0.0));
    eprintln!("{:?}", seen.light);
    let first = seen.light.first().expect("a sequence within 12 s");
    assert!(first.complete);
    assert_eq!(first.colours[..], course.tasks.light_buoy.sequence[..]);
    assert!(seen.light.iter().all(|l| l.colours[..] == course.tasks.light_buoy.sequence[..]));
}
