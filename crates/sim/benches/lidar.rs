//! One simulated VLP-16 turn (16 x 1875 rays) cast against the robotx2014 course: from the start
//! (gates ahead, 60 parts, the shoreline, the water) and from inside the obstacle field. One
//! core. Target: at most 2 ms a turn.

use criterion::{Criterion, criterion_group, criterion_main};
use robotx_bus::testing::pin_to_one_core;
use robotx_calib::Calibration;
use robotx_msgs::Pose2;
use robotx_msgs::Stamp;
use robotx_sim::sensors::lidar::{LidarParams, LidarSim};
use robotx_sim::sensors::motion::{SeaMotion, WaveMotion};
use robotx_sim::sensors::scene::{Scene, SceneBuilder};
use robotx_sim::{Catalogue, Course, Environment, SimWorld};
use std::hint::black_box;

fn lidar(c: &mut Criterion) {
    pin_to_one_core();
    let course = Course::robotx2014().expect("embedded course");
    let calib = Calibration::wamv().expect("calibration");
    let catalogue = Catalogue::robotx().expect("catalogue");
    let motion = WaveMotion::new(&SeaMotion::LIGHT_CHOP, 1);
    for (name, pose) in [
        ("lidar_turn_vlp16_start", Pose2 { x: 0.0, y: 0.0, yaw: 0.0 }),
        ("lidar_turn_vlp16_obstacle_field", Pose2 { x: 60.0, y: -50.0, yaw: 0.3 }),
    ] {
        let mut world = SimWorld::robotx(&course, Environment::CALM).expect("world");
        world.boat_mut().set_pose(pose);
        let builder = SceneBuilder::new(&world, &catalogue, &course, 1);
        let mut scene = Scene::default();
        builder.update(&world, &mut scene);
        let mut sim = LidarSim::new(calib.lidar("top").expect("lidar"), LidarParams::default(), 3).expect("lidar");
        let mut points = Vec::new();
        let mut t = 0.0;
        let body0 = motion.body_state(0.0, pose.x, pose.y, pose.yaw, [1.5, 0.0], 0.05);
        sim.scan(&scene, &body0, Stamp(0), 1.0, &mut points);
        println!("{name}: {} points, {} parts", points.len(), scene.prims.len());
        c.bench_function(name, |b| {
            b.iter(|| {
                t += 0.1;
                let body = motion.body_state(t, pose.x, pose.y, pose.yaw, [1.5, 0.0], 0.05);
                let meta = sim.scan(&scene, &body, Stamp::from_secs_f64(t), 1.0, &mut points);
                black_box(meta.points)
            })
        });
    }
}

criterion_group!(benches, lidar);
criterion_main!(benches);
