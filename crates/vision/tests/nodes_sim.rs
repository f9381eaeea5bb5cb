//! The vision nodes in the simulator, under LockStep with the lidar node: the camera's frames,
//! the lidar's features and the GPS compass's fixes and headings in, colour votes and the light
//! sequence out, checked against the simulator's truth; and the placard node before the dock.

use robotx_bus::LockStep;
use robotx_calib::Calibration;
use robotx_lidar::{LidarConfig, LidarNode};
use robotx_msgs::{Colour, ColourVotes, LightSequence, PlacardDetections, Shape, TruthObjects, topic};
use robotx_sim::course::Pose;
use robotx_sim::sensors::config::SensorConfig;
use robotx_sim::{Catalogue, Course, Environment, Helmsman, SimNode};
use robotx_vision::{ColourNode, LightNode, PanelDesign, PlacardNode, PlacardParams};
use std::cell::RefCell;
use std::rc::Rc;
use std::time::Duration;

#[derive(Default)]
struct Seen {
    votes: Vec<ColourVotes>,
    features: Vec<robotx_msgs::FeatureList>,
    light: Vec<LightSequence>,
    placards: Vec<PlacardDetections>,
    frames: u32,
    objects: Option<TruthObjects>,
}

fn run(course: &Course, seconds: f64, thrust: (f32, f32)) -> Seen {
    let calib = Calibration::wamv().unwrap();
    let camera = calib.camera("front").unwrap().clone();
    let mut sensors = SensorConfig::robotx().unwrap();
    sensors.enabled.hydrophones = false;
    let (sim, _) = SimNode::with_sensors(course, Environment::CALM, sensors, &calib, 3).unwrap();
    // What the mission would say once it has found the buoy among the tracks: here, from the
    // course (this test is about the vision node, not the search).
    let [x, y] = course.tasks.light_buoy.buoy.position_m;
    let target = robotx_msgs::LightTarget { valid: true, position: robotx_msgs::Point2 { x, y }, ..Default::default() };
    let mut ls = LockStep::new();
    ls.add(robotx_bus::testing::Script::<topic::LightTarget>::new("mission", Duration::from_millis(500), move |_| {
        Some(target)
    }))
    .unwrap();
    ls.add(sim).unwrap();
    ls.add(Helmsman::constant(thrust.0, thrust.1)).unwrap();
    ls.add(robotx_drivers::estop::EStopChain::new(robotx_drivers::estop::ChainParams::default())).unwrap();
    let lidar = LidarConfig { boundary_enu_m: course.boundary_m.clone(), ..Default::default() };
    ls.add(robotx_nav::NavNode::new(course.origin)).unwrap();
    ls.add(LidarNode::new(lidar).unwrap()).unwrap();
    ls.add(ColourNode::new(camera.clone())).unwrap();
    ls.add(LightNode::new(camera.clone(), PanelDesign::default())).unwrap();
    ls.add(PlacardNode::new(camera, PlacardParams::default(), 5.0)).unwrap();
    let seen: Rc<RefCell<Seen>> = Rc::default();
    let s = seen.clone();
    ls.tap::<topic::Colours>(move |_, m| s.borrow_mut().votes.push(*m)).unwrap();
    let s = seen.clone();
    ls.tap::<topic::LidarFeatures>(move |_, m| s.borrow_mut().features.push(*m)).unwrap();
    let s = seen.clone();
    ls.tap::<topic::LightSequence>(move |_, m| s.borrow_mut().light.push(*m)).unwrap();
    let s = seen.clone();
    ls.tap::<topic::Placards>(move |_, m| s.borrow_mut().placards.push(*m)).unwrap();
    let s = seen.clone();
    ls.tap_slice::<topic::CameraFrame>(move |_, _, _| s.borrow_mut().frames += 1).unwrap();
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

#[test]
fn the_placard_node_reads_each_bays_symbol_at_its_bearing() {
    // 22 m out from the placards, a little off the dock's axis, still.
    let mut course = Course::robotx2014().unwrap();
    let dock = course.tasks.docking.dock.position_m;
    let (x, y, yaw) = (dock[0] - 16.0, dock[1] + 3.0, -0.1f64);
    course.start = Pose { x_m: x, y_m: y, yaw_rad: yaw };
    let seen = run(&course, 3.0, (0.0, 0.0));
    // Five frames a second of the camera's ten get a message, detections or not.
    assert!(seen.frames >= 25, "{} frames", seen.frames);
    assert_eq!(seen.placards.len() as u32, seen.frames.div_ceil(2), "{} frames", seen.frames);
    let stamps: Vec<i64> = seen.placards.iter().map(|m| m.stamp.nanos()).collect();
    assert!(stamps.windows(2).all(|w| (w[1] - w[0] - 200_000_000).abs() < 1_000_000), "{stamps:?}");
    // Each bay's placard (dock frame x 6 m, y -6, 0, 6; the dock is not turned) from the
    // camera, 0.75 m ahead of the hull centre.
    let catalogue = Catalogue::robotx().unwrap();
    let bays = &catalogue.get("dock").and_then(|k| k.dock.clone()).unwrap().bays;
    let cam = (x + 0.75 * yaw.cos(), y + 0.75 * yaw.sin());
    let truth: Vec<(Shape, f64)> = course
        .tasks
        .docking
        .placards
        .iter()
        .map(|p| {
            let at = bays[p.bay].placard_at_m;
            (p.symbol, (dock[1] + at[1] - cam.1).atan2(dock[0] + at[0] - cam.0) - yaw)
        })
        .collect();
    let mut read = [0u32; 3];
    for m in &seen.placards {
        for d in m.detections.iter() {
            // The nearest bay by bearing must show that symbol, within half a degree.
            let (k, (shape, b)) = truth
                .iter()
                .enumerate()
                .min_by(|a, b| (a.1.1 - d.bearing as f64).abs().total_cmp(&(b.1.1 - d.bearing as f64).abs()))
                .unwrap();
            assert_eq!(d.shape, *shape, "{d:?} vs {truth:?}");
            assert!((b - d.bearing as f64).abs() < 0.5f64.to_radians(), "{d:?} vs {truth:?}");
            read[k] += 1;
        }
    }
    let looked = seen.placards.len() as f64;
    eprintln!("{looked} frames looked at: each bay read in {read:?} of them");
    assert!(read.iter().all(|&n| n as f64 >= 0.9 * looked), "{read:?} of {looked}");
}

#[test]
fn the_light_panel_design_is_the_catalogue_light_buoys() {
    // The detector knows the buoy's design, as a team does; the simulator draws the catalogue's.
    let light = Catalogue::robotx().unwrap().get("light_buoy").and_then(|k| k.light.clone()).unwrap();
    let d = PanelDesign::default();
    assert_eq!((d.z_m, d.size_m), (light.panel_z_m, light.panel_size_m));
}
