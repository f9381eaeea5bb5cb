//! MSER and placard detection on a full 1280x720 frame: the dock and its placards from 20 m.
//! MSER, bright and dark regions of the full grey frame, beside OpenCV's MSER on the same frame
//! (scripts/opencv_peer.py reads it); the placard detector from the RGB frame (grey, half
//! resolution, dark MSER, checks and decoding). Not run in CI:
//! `cargo bench -p robotx-vision --bench mser`.

use criterion::{Criterion, criterion_group, criterion_main};
use robotx_calib::Calibration;
use robotx_msgs::Pose2;
use robotx_msgs::Stamp;
use robotx_sim::sensors::camera::{CameraParams, CameraSim};
use robotx_sim::sensors::motion::{BodyPose3, BodyState};
use robotx_sim::sensors::scene::{Scene, SceneBuilder};
use robotx_sim::{Catalogue, Course, Environment, SimWorld};
use robotx_vision::mser::{Mser, MserParams};
use robotx_vision::{PlacardDetector, RgbImage};
use std::hint::black_box;

/// The dock from 20 m, RGB and grey (BT.601 luma, as OpenCV's RGB2GRAY); the grey is written
/// raw for the peer.
fn frames() -> Option<(Vec<u8>, Vec<u8>, usize, usize)> {
    let course = Course::robotx2014().ok()?;
    let catalogue = Catalogue::robotx().ok()?;
    let calib = Calibration::wamv().ok()?.camera("front").ok()?.clone();
    let mut world = SimWorld::robotx(&course, Environment::CALM).ok()?;
    world.boat_mut().set_pose(Pose2 { x: 140.0, y: 0.0, yaw: 0.0 });
    let builder = SceneBuilder::new(&world, &catalogue, &course, 1);
    let mut scene = Scene::default();
    builder.update(&world, &mut scene);
    let body = BodyState { pose: BodyPose3 { x: 140.0, ..Default::default() }, ..Default::default() };
    let mut cam = CameraSim::new(calib.clone(), CameraParams::default(), 7).ok()?;
    let mut rgb = Vec::new();
    for k in 0..12 {
        cam.render(&scene, &body, Stamp::from_secs_f64(k as f64 * 0.1), &mut rgb);
    }
    let grey: Vec<u8> = rgb
        .chunks_exact(3)
        .map(|p| ((p[0] as u32 * 4899 + p[1] as u32 * 9617 + p[2] as u32 * 1868 + 8192) >> 14) as u8)
        .collect();
    let _ = std::fs::write(std::env::temp_dir().join("robotx_vision_bench_dock.grey"), &grey);
    Some((rgb, grey, calib.width as usize, calib.height as usize))
}

fn bench(c: &mut Criterion) {
    let Some((rgb, grey, w, h)) = frames() else { return };
    let mut m = Mser::default();
    let p = MserParams::default();
    let (mut bright, mut dark) = (Vec::new(), Vec::new());
    m.detect(&grey, w, h, false, &p, &mut bright);
    m.detect(&grey, w, h, true, &p, &mut dark);
    eprintln!("{} bright and {} dark regions", bright.len(), dark.len());
    c.bench_function("mser_both_polarities_1280x720_dock", |b| {
        b.iter(|| {
            m.detect(black_box(&grey), w, h, false, &p, &mut bright);
            m.detect(black_box(&grey), w, h, true, &p, &mut dark);
            (bright.len(), dark.len())
        })
    });
    let mut det = PlacardDetector::default();
    let img = RgbImage { width: w as u32, height: h as u32, data: &rgb };
    let mut found = Vec::new();
    det.detect(&img, &mut found);
    eprintln!("placards: {:?}", found.iter().map(|p| p.shape).collect::<Vec<_>>());
    c.bench_function("placards_1280x720_dock", |b| {
        b.iter(|| {
            det.detect(black_box(&img), &mut found);
            found.len()
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
