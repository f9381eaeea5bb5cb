//! The simulator's camera frames, written as PNG (what `robotx sim --dump-frames` does), played
//! back through the camera driver's file source: on `sensors/camera` they are the simulator's
//! frames bit for bit, with its layout, and the placard detector reads the same three placards
//! in them.

use robotx_bus::{LockStep, RunClock};
use robotx_calib::Calibration;
use robotx_drivers::camera::{CameraConfig, CameraNode};
use robotx_msgs::{CameraFrameMeta, Pose2, Stamp, topic};
use robotx_sim::sensors::camera::{CameraParams, CameraSim, write_png};
use robotx_sim::sensors::motion::{BodyPose3, BodyState};
use robotx_sim::sensors::scene::{Scene, SceneBuilder};
use robotx_sim::{Catalogue, Course, Environment, SimWorld};
use robotx_vision::{PlacardDetector, PlacardParams, RgbImage};
use std::cell::RefCell;
use std::rc::Rc;
use std::time::Duration;

/// A frame as the tap saw it.
type Frame = (CameraFrameMeta, Vec<u8>);

#[test]
fn the_simulators_frames_replayed_through_the_file_source_are_the_same_frames() {
    let course = Course::robotx2014().unwrap();
    let catalogue = Catalogue::robotx().unwrap();
    let calib = Calibration::wamv().unwrap().camera("front").unwrap().clone();
    // The dock and its placards from 20 m, approaching: four frames 1 m apart.
    let dir = tempfile::tempdir().unwrap();
    let mut rendered: Vec<Frame> = Vec::new();
    let mut world = SimWorld::robotx(&course, Environment::CALM).unwrap();
    let mut cam = CameraSim::new(calib.clone(), CameraParams::default(), 11).unwrap();
    for k in 0..4 {
        let x = 140.0 + k as f64;
        world.boat_mut().set_pose(Pose2 { x, y: 0.0, yaw: 0.0 });
        let builder = SceneBuilder::new(&world, &catalogue, &course, 1);
        let mut scene = Scene::default();
        builder.update(&world, &mut scene);
        let body = BodyState { pose: BodyPose3 { x, ..Default::default() }, ..Default::default() };
        let mut rgb = Vec::new();
        let meta = cam.render(&scene, &body, Stamp::from_secs_f64(k as f64 * 0.1), &mut rgb);
        write_png(&dir.path().join(format!("frame_{k:04}.png")), meta.width, meta.height, &rgb).unwrap();
        rendered.push((meta, rgb));
    }

    let cfg = CameraConfig {
        name: calib_name(&rendered[0].0),
        files: Some(dir.path().to_path_buf()),
        width: calib.width,
        height: calib.height,
        fps: 10.0,
        ..Default::default()
    };
    let mut ls = LockStep::new();
    ls.add(CameraNode::start(&cfg, RunClock::wall()).unwrap()).unwrap();
    let seen: Rc<RefCell<Vec<Frame>>> = Default::default();
    let s = seen.clone();
    ls.tap_slice::<topic::CameraFrame>(move |_, m, px| s.borrow_mut().push((*m, px.to_vec()))).unwrap();
    ls.run_for(Duration::from_millis(1_000));
    let seen = seen.take();
    assert_eq!(seen.len(), 4);

    let mut detector = PlacardDetector::new(PlacardParams::default());
    let mut read = |m: &CameraFrameMeta, px: &[u8]| {
        let mut found = Vec::new();
        detector.detect(&RgbImage { width: m.width, height: m.height, data: px }, &mut found);
        found
    };
    for ((sm, spx), (bm, bpx)) in rendered.iter().zip(&seen) {
        assert!(spx == bpx, "frame {}: the pixels differ", bm.seq);
        let layout = |m: &CameraFrameMeta| (m.width, m.height, m.stride, m.format, m.camera);
        assert_eq!(layout(sm), layout(bm));
        let (a, b) = (read(sm, spx), read(bm, bpx));
        assert_eq!(a, b);
        assert_eq!(a.len(), 3, "the dock's three placards from {} m: {a:?}", 20 - bm.seq);
    }
}

fn calib_name(m: &CameraFrameMeta) -> String {
    m.camera.as_str().to_owned()
}
