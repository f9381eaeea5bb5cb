use robotx_calib::Calibration;
use robotx_msgs::Stamp;
use robotx_sim::sensors::camera::{CameraParams, CameraSim};
use robotx_sim::sensors::motion::{BodyPose3, BodyState};
use robotx_sim::sensors::scene::{Scene, SceneBuilder};
use robotx_sim::{Catalogue, Course, Environment, SimWorld};
fn main() {
    let course = Course::robotx2014().unwrap();
    let world = SimWorld::robotx(&course, Environment::CALM).unwrap();
    let builder = SceneBuilder::new(&world, &Catalogue::robotx().unwrap(), &course, 1);
    let mut scene = Scene::default();
    builder.update(&world, &mut scene);
    let calib = Calibration::wamv().unwrap().camera("front").unwrap().clone();
    let threads: usize = std::env::args().nth(1).map_or(1, |s| s.parse().unwrap());
    let prims: bool = std::env::args().nth(2).is_none();
    if !prims {
        scene.prims.clear();
    }
    let mut cam = CameraSim::new(calib, CameraParams { threads, ..CameraParams::default() }, 1).unwrap();
    let body = BodyState { pose: BodyPose3::default(), ..Default::default() };
    let mut rgb = Vec::new();
    for _ in 0..3 {
        cam.render(&scene, &body, Stamp::ZERO, &mut rgb);
    }
    let n = 20;
    let t = std::time::Instant::now();
    for _ in 0..n {
        cam.render(&scene, &body, Stamp::ZERO, &mut rgb);
    }
    println!("{:.2} ms/frame threads {threads} prims {prims}", t.elapsed().as_secs_f64() * 1e3 / n as f64);
}
#[allow(dead_code)]
fn passes() {}
