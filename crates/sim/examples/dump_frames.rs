//! Renders example frames of the robotx2014 course with the simulated camera and writes them as
//! PNGs: `cargo run -p robotx-sim --example dump_frames --release [-- DIR]` (default
//! `crates/sim/examples/frames`).
//!
//! Views: the gates from the start; the dock and its placards from 20 m; the light buoy lit from
//! 15 m; the obstacle field looking into a low sun (glint). Each is the 12th frame of a camera
//! with the default parameters (noise, auto exposure), so the exposure has settled.

use robotx_calib::Calibration;
use robotx_msgs::Pose2;
use robotx_msgs::Stamp;
use robotx_sim::sensors::camera::{CameraParams, CameraSim, write_png};
use robotx_sim::sensors::motion::{BodyPose3, BodyState};
use robotx_sim::sensors::scene::{Scene, SceneBuilder, Sun};
use robotx_sim::{Catalogue, Course, Environment, SimWorld};
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/frames"));
    std::fs::create_dir_all(&dir)?;
    let course = Course::robotx2014()?;
    let catalogue = Catalogue::robotx()?;
    let calib = Calibration::wamv()?.camera("front")?.clone();
    // (name, x, y, yaw deg, world time s, sun (elevation, azimuth) deg)
    let views = [
        ("gates_from_start", 0.0, 0.0, 0.0, 0.0, (35.0, 200.0)),
        ("dock_placards_20m", 140.0, 0.0, 0.0, 0.0, (35.0, 200.0)),
        ("light_buoy_lit_15m", 95.0, -10.0, 0.0, 0.25, (35.0, 200.0)),
        ("obstacles_into_sun", 100.0, -20.0, 220.0, 0.0, (18.0, 215.0)),
    ];
    for (name, x, y, yaw_deg, t, (el, az)) in views {
        let mut world = SimWorld::robotx(&course, Environment::CALM)?;
        world.run_for(t);
        world.boat_mut().set_pose(Pose2 { x, y, yaw: f64::to_radians(yaw_deg) });
        let mut builder = SceneBuilder::new(&world, &catalogue, &course, 1);
        builder.set_sun(Sun::at(el, az));
        let mut scene = Scene::default();
        builder.update(&world, &mut scene);
        let body = BodyState {
            pose: BodyPose3 { x, y, z: 0.0, roll: 0.0, pitch: 0.0, yaw: f64::to_radians(yaw_deg) },
            ..Default::default()
        };
        let mut cam = CameraSim::new(calib.clone(), CameraParams::default(), 7)?;
        let mut rgb = Vec::new();
        let mut meta = None;
        for k in 0..12 {
            meta = Some(cam.render(&scene, &body, Stamp::from_secs_f64(t + k as f64 * 0.1), &mut rgb));
        }
        let path = dir.join(format!("{name}.png"));
        write_png(&path, calib.width, calib.height, &rgb)?;
        let exposure = meta.map_or(0.0, |m| m.exposure_s);
        println!("{} ({:.1} ms exposure)", path.display(), exposure * 1e3);
    }
    Ok(())
}
