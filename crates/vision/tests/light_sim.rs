//! The light buoy's sequence on simulator-rendered video: 200 random courses (random sequence
//! of three of the four LED colours, either timing), the camera 8-25 m off the light buoy
//! looking at it from a random side, a random sun, the camera's noise and auto exposure, the
//! navigation's error on the window, one frame in ten dropped, from a random moment of the
//! cycle. Algorithm 2 must report the right sequence.

mod common;

use common::Rng;
use robotx_calib::Calibration;
use robotx_calib::Pose3;
use robotx_msgs::Pose2;
use robotx_msgs::Stamp;
use robotx_sim::course::LightTiming;
use robotx_sim::sensors::camera::{CameraParams, CameraSim};
use robotx_sim::sensors::motion::{BodyPose3, BodyState};
use robotx_sim::sensors::scene::{Scene, SceneBuilder, Sun};
use robotx_sim::{Catalogue, Course, Environment, SimWorld};
use robotx_vision::{
    CameraModel, LedThresholds, LightSequence, Margin, ObjectExtent, RgbImage, SequenceParams, feature_window,
    led_colour,
};

#[test]
fn light_sequences_are_read_right_in_98_percent_of_200_random_runs() {
    let catalogue = Catalogue::robotx().unwrap();
    let calib = Calibration::wamv().unwrap().camera("front").unwrap().clone();
    let cam = CameraModel::new(calib.clone());
    let light = catalogue.get("light_buoy").and_then(|k| k.light.clone()).unwrap();
    let (panel_lo, panel_hi) =
        (light.panel_z_m - 0.5 * light.panel_size_m[1], light.panel_z_m + 0.5 * light.panel_size_m[1]);
    let mut rng = Rng(29);
    let (mut right, mut wrong, mut none, mut seconds) = (0, Vec::new(), 0, 0.0);
    let runs = 200;
    let mut rgb = Vec::new();
    for run in 0..runs {
        let mut course = Course::random(5000 + run);
        course.tasks.light_buoy.timing = if run % 2 == 0 { LightTiming::Robotx2014 } else { LightTiming::Vrx };
        let task = course.tasks.light_buoy.clone();
        let mut world = SimWorld::robotx(&course, Environment::CALM).unwrap();
        world.run_for(rng.range(0.0, task.period_s()));
        let b = task.buoy.position_m;
        let (r, bearing) = (rng.range(8.0, 25.0), rng.range(-std::f64::consts::PI, std::f64::consts::PI));
        let (x, y) = (b[0] - r * bearing.cos(), b[1] - r * bearing.sin());
        let yaw = bearing + rng.range(-20f64.to_radians(), 20f64.to_radians());
        world.boat_mut().set_pose(Pose2 { x, y, yaw });
        let mut builder = SceneBuilder::new(&world, &catalogue, &course, run);
        builder.set_sun(Sun::at(rng.range(15.0, 70.0), rng.range(0.0, 360.0)));
        let mut scene = Scene::default();
        let body = BodyState { pose: BodyPose3 { x, y, z: 0.0, roll: 0.0, pitch: 0.0, yaw }, ..Default::default() };
        let mut sim = CameraSim::new(calib.clone(), CameraParams::default(), run).unwrap();
        // The navigation's error, a bias for the run (its slow part).
        let nav = Pose3 {
            x: x + 0.2 * rng.normal(),
            y: y + 0.2 * rng.normal(),
            yaw: yaw + 0.3f64.to_radians() * rng.normal(),
            ..Default::default()
        };
        let t_nav = cam.world_from_optical(&nav);
        let panel = ObjectExtent { centre: b, base_m: panel_lo, height_m: panel_hi, width_m: 0.6 };
        let Some(window) = feature_window(&cam, &t_nav, &panel, &Margin::default()) else {
            panic!("run {run}: the light buoy is out of view");
        };
        // The lit face as the geometry predicts it: the panel's area at its depth.
        let face =
            feature_window(&cam, &t_nav, &ObjectExtent { width_m: light.panel_size_m[0], ..panel }, &Margin::NONE);
        let panel_px = face.map_or(1.0, |w| w.area() as f64);
        let mut algo = LightSequence::new(SequenceParams::default(), LedThresholds::default());
        let mut got = None;
        for k in 0..160 {
            world.run_for(0.1);
            if rng.uniform() < 0.1 {
                continue;
            }
            builder.update(&world, &mut scene);
            let stamp = Stamp::from_secs_f64(k as f64 * 0.1);
            sim.render(&scene, &body, stamp, &mut rgb);
            let img = RgbImage { width: calib.width, height: calib.height, data: &rgb };
            let (colour, _) = led_colour(&img, &window, panel_px, algo.thresholds());
            if let Some(rep) = algo.observe(stamp, colour) {
                got = Some(rep);
                seconds += k as f64 * 0.1;
                break;
            }
        }
        match got {
            Some(rep) if rep.colours[..] == task.sequence[..] => right += 1,
            Some(rep) => wrong
                .push(format!("run {run} ({:?}, {r:.0} m): {:?}, shown {:?}", task.timing, rep.colours, task.sequence)),
            None => {
                none += 1;
                wrong.push(format!(
                    "run {run} ({:?}, {r:.0} m): nothing; adaptations {:?}",
                    task.timing,
                    algo.adaptations()
                ));
            }
        }
    }
    for w in &wrong {
        eprintln!("{w}");
    }
    eprintln!(
        "{right} of {runs} right, {} wrong, {none} without a report; {:.1} s to a report on average",
        wrong.len() - none,
        seconds / right.max(1) as f64
    );
    assert!(right * 100 >= runs * 98, "{right} of {runs} right");
}
