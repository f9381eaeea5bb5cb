//! One full 1280x720 frame of the simulated camera on the robotx2014 course, default parameters
//! (noise, auto exposure, motion blur on, 2 render threads): from the start pose looking down the
//! gates, and from 20 m off the dock looking at the placards. Target: at most 5 ms a frame.
//! `png_encode_1280x720_dock` encodes one such rendered frame (noise on) as a PNG, what
//! `robotx sim --frames` does for every saved frame.

use criterion::{Criterion, criterion_group, criterion_main};
use robotx_calib::Calibration;
use robotx_msgs::Stamp;
use robotx_sim::sensors::camera::{CameraParams, CameraSim, encode_png};
use robotx_sim::sensors::motion::{BodyPose3, BodyState};
use robotx_sim::sensors::scene::{Scene, SceneBuilder};
use robotx_sim::{Catalogue, Course, Environment, SimWorld};
use std::hint::black_box;

fn camera(c: &mut Criterion) {
    let course = Course::robotx2014().expect("embedded course");
    let world = SimWorld::robotx(&course, Environment::CALM).expect("world");
    let builder = SceneBuilder::new(&world, &Catalogue::robotx().expect("catalogue"), &course, 1);
    let mut scene = Scene::default();
    builder.update(&world, &mut scene);
    let calib = Calibration::wamv().expect("calibration").camera("front").expect("front camera").clone();
    for (name, x, y) in [("frame_1280x720_gates_from_start", 0.0, 0.0), ("frame_1280x720_dock_20m", 140.0, 0.0)] {
        let mut cam = CameraSim::new(calib.clone(), CameraParams::default(), 1).expect("camera");
        let mut body = BodyState { pose: BodyPose3 { x, y, ..Default::default() }, ..Default::default() };
        body.yaw_rate = 0.05;
        let mut rgb = Vec::new();
        let mut k = 0u64;
        c.bench_function(name, |b| {
            b.iter(|| {
                k += 1;
                scene.time_s = k as f64 * 0.1;
                black_box(cam.render(&scene, &body, Stamp::from_secs_f64(scene.time_s), &mut rgb))
            })
        });
    }
    let mut cam = CameraSim::new(calib.clone(), CameraParams::default(), 1).expect("camera");
    let body = BodyState { pose: BodyPose3 { x: 140.0, ..Default::default() }, ..Default::default() };
    let mut rgb = Vec::new();
    cam.render(&scene, &body, Stamp::ZERO, &mut rgb);
    let size = encode_png(calib.width, calib.height, &rgb).expect("frame size").len();
    eprintln!("png: {size} bytes for {} raw ({:.2})", rgb.len(), size as f64 / rgb.len() as f64);
    c.bench_function("png_encode_1280x720_dock", |b| {
        b.iter(|| black_box(encode_png(calib.width, calib.height, black_box(&rgb)).map(|v| v.len())))
    });
}

criterion_group!(benches, camera);
criterion_main!(benches);
