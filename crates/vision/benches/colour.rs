//! One feature's colour: the search window, `locate` and `classify`, on a simulator frame of
//! the robotx2014 gates from the start; and the whole frame's HSV, to set beside OpenCV's
//! `cvtColor` (scripts/opencv_peer.py reads the same frame). Not run in CI:
//! `cargo bench -p robotx-vision --bench colour`.

use criterion::{Criterion, criterion_group, criterion_main};
use robotx_calib::Calibration;
use robotx_calib::Pose3;
use robotx_msgs::Stamp;
use robotx_sim::sensors::camera::{CameraParams, CameraSim, write_png};
use robotx_sim::sensors::motion::{BodyPose3, BodyState};
use robotx_sim::sensors::scene::{Scene, SceneBuilder};
use robotx_sim::{Catalogue, Course, Environment, SimWorld};
use robotx_vision::hsv::{Hsv, rgb_to_hsv};
use robotx_vision::{
    CameraModel, ColourParams, Locator, Margin, ObjectExtent, RgbImage, classify, feature_window, locate,
};
use std::hint::black_box;

/// The gates from the start, rendered after the exposure settles; written as a PNG for the peer.
fn frame() -> Option<Vec<u8>> {
    let course = Course::robotx2014().ok()?;
    let catalogue = Catalogue::robotx().ok()?;
    let calib = Calibration::wamv().ok()?.camera("front").ok()?.clone();
    let world = SimWorld::robotx(&course, Environment::CALM).ok()?;
    let builder = SceneBuilder::new(&world, &catalogue, &course, 1);
    let mut scene = Scene::default();
    builder.update(&world, &mut scene);
    let body = BodyState { pose: BodyPose3::default(), ..Default::default() };
    let mut cam = CameraSim::new(calib.clone(), CameraParams::default(), 7).ok()?;
    let mut rgb = Vec::new();
    for k in 0..12 {
        cam.render(&scene, &body, Stamp::from_secs_f64(k as f64 * 0.1), &mut rgb);
    }
    let path = std::env::temp_dir().join("robotx_vision_bench_frame.png");
    write_png(&path, calib.width, calib.height, &rgb).ok()?;
    eprintln!("frame written to {}", path.display());
    Some(rgb)
}

fn bench(c: &mut Criterion) {
    let Some(rgb) = frame() else { return };
    let Ok(calib) = Calibration::wamv() else { return };
    let Ok(calib) = calib.camera("front") else { return };
    let cam = CameraModel::new(calib.clone());
    let img = RgbImage { width: calib.width, height: calib.height, data: &rgb };
    let t = cam.world_from_optical(&Pose3::default());
    let params = ColourParams::default();
    // The first gate's red marker (25, -7): 26 m off, 0.65 m wide, 1.18 m tall.
    let buoy = ObjectExtent { centre: [25.0, -7.0], base_m: 0.0, height_m: 1.18, width_m: 0.65 };
    let (Some(search), Some(expected)) = (
        feature_window(&cam, &t, &buoy, &Margin::default()),
        feature_window(&cam, &t, &buoy, &Margin { px: 1.0, ..Margin::NONE }),
    ) else {
        return;
    };
    let sigma = 0.5 * (search.width() - expected.width()).max(2) as f64;
    if let Some(w) = locate(&img, &search, expected.width(), expected.height(), sigma, &params) {
        eprintln!("search {search:?}, found {w:?}: {:?}", classify(&img, &w, &params));
    }
    // As the node runs it: the locator's buffers kept from call to call.
    let mut locator = Locator::default();
    c.bench_function("colour_of_one_feature_26m", |b| {
        b.iter(|| {
            let w = locator.locate(black_box(&img), &search, expected.width(), expected.height(), sigma, &params);
            w.map(|w| classify(&img, &w, &params))
        })
    });
    let mut hsv = vec![Hsv::default(); rgb.len() / 3];
    // Our HSV of the frame, for the peer to compare with OpenCV's pixel by pixel.
    let bytes: Vec<u8> = rgb
        .chunks_exact(3)
        .flat_map(|p| {
            let q = rgb_to_hsv(p[0], p[1], p[2]);
            [q.h, q.s, q.v]
        })
        .collect();
    let _ = std::fs::write(std::env::temp_dir().join("robotx_vision_bench_frame.hsv"), bytes);
    c.bench_function("hsv_full_frame_1280x720", |b| {
        b.iter(|| {
            for (o, p) in hsv.iter_mut().zip(black_box(&rgb).chunks_exact(3)) {
                *o = rgb_to_hsv(p[0], p[1], p[2]);
            }
            black_box(&hsv);
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
