//! Buoy colour on simulator-rendered frames: random courses, random poses 5-40 m from a buoy,
//! random sun and the camera's noise and auto exposure; every buoy within 40 m in view and
//! not hidden behind another is classified: in the window the calibration projects it to from
//! the true pose, and as perception would, from a pose with the navigation's error, found by
//! searching the window widened by two sigma of that error.

mod common;

use common::Rng;
use robotx_calib::Calibration;
use robotx_calib::Pose3;
use robotx_msgs::Pose2;
use robotx_msgs::{Colour, Stamp};
use robotx_sim::sensors::camera::{CameraParams, CameraSim};
use robotx_sim::sensors::motion::{BodyPose3, BodyState};
use robotx_sim::sensors::scene::{Scene, SceneBuilder, Sun};
use robotx_sim::{Catalogue, Class, Course, Environment, SimWorld, Solid};
use robotx_vision::{
    CameraModel, ColourParams, Margin, ObjectExtent, RgbImage, Window, classify, feature_window, locate,
};

/// Top above the water and width of a catalogue kind's solids, m.
fn size_of(solids: &[Solid]) -> (f64, f64) {
    let mut top: f64 = 0.0;
    let mut width: f64 = 0.0;
    for s in solids {
        match *s {
            Solid::Sphere { radius_m, at_m } => {
                top = top.max(at_m[2] + radius_m);
                width = width.max(2.0 * radius_m);
            }
            Solid::Cylinder { radius_m, height_m, at_m } => {
                top = top.max(at_m[2] + height_m);
                width = width.max(2.0 * radius_m);
            }
            Solid::Box { size_m, at_m } => {
                top = top.max(at_m[2] + 0.5 * size_m[2]);
                width = width.max(size_m[0].max(size_m[1]));
            }
        }
    }
    (top, width)
}

#[derive(Default)]
struct Tally {
    buoys: u32,
    right: u32,
    unknown: u32,
    nav_right: u32,
    wrong: Vec<String>,
}

#[test]
fn buoy_colours_are_right_for_98_percent_of_buoys_within_40_m() {
    let catalogue = Catalogue::robotx().unwrap();
    let calib = Calibration::wamv().unwrap().camera("front").unwrap().clone();
    let cam = CameraModel::new(calib.clone());
    let params = ColourParams::default();
    let mut rng = Rng(17);
    let mut tally = Tally::default();
    let mut rgb = Vec::new();
    let views = 150;
    for view in 0..views {
        let course = Course::random(1000 + view);
        let mut world = SimWorld::robotx(&course, Environment::CALM).unwrap();
        let buoys: Vec<usize> = (0..world.objects().len())
            .filter(|&i| matches!(world.objects()[i].class, Class::Buoy | Class::Totem))
            .collect();
        // Look at a random buoy from 5-40 m, off the camera's axis by up to 25 deg.
        let target = &world.objects()[buoys[(rng.uniform() * buoys.len() as f64) as usize % buoys.len()]];
        let (r, bearing) = (rng.range(5.0, 40.0), rng.range(-std::f64::consts::PI, std::f64::consts::PI));
        let a = target.anchor_m;
        let (x, y) = (a[0] - r * bearing.cos(), a[1] - r * bearing.sin());
        let yaw = bearing + rng.range(-25f64.to_radians(), 25f64.to_radians());
        world.boat_mut().set_pose(Pose2 { x, y, yaw });
        let mut builder = SceneBuilder::new(&world, &catalogue, &course, view);
        builder.set_sun(Sun::at(rng.range(15.0, 70.0), rng.range(0.0, 360.0)));
        let mut scene = Scene::default();
        builder.update(&world, &mut scene);
        let body = BodyState { pose: BodyPose3 { x, y, z: 0.0, roll: 0.0, pitch: 0.0, yaw }, ..Default::default() };
        let mut sim = CameraSim::new(calib.clone(), CameraParams::default(), view).unwrap();
        for k in 0..8 {
            sim.render(&scene, &body, Stamp::from_secs_f64(k as f64 * 0.1), &mut rgb);
        }
        let img = RgbImage { width: calib.width, height: calib.height, data: &rgb };
        // The pose perception would have: the nav error (0.2 m, 0.3 deg of heading).
        let noisy = Pose3 {
            x: x + 0.2 * rng.normal(),
            y: y + 0.2 * rng.normal(),
            yaw: yaw + 0.3f64.to_radians() * rng.normal(),
            ..Default::default()
        };
        let t_true = cam.world_from_optical(&Pose3 { x, y, yaw, ..Default::default() });
        let t_nav = cam.world_from_optical(&noisy);
        // Every object's true window, to leave out those hidden behind a nearer one.
        let mut windows: Vec<(f64, Window)> = Vec::new();
        let at = |i: usize| world.truth(i).map_or(world.objects()[i].anchor_m, |t| t.position_m);
        for (i, o) in world.objects().iter().enumerate() {
            let Some(kind) = catalogue.get(&o.kind) else { continue };
            let (top, width) = size_of(&kind.solids);
            let e = ObjectExtent { centre: at(i), base_m: 0.0, height_m: top, width_m: width };
            if let Some(w) = feature_window(&cam, &t_true, &e, &Margin::NONE) {
                windows.push(((at(i)[0] - x).hypot(at(i)[1] - y), w));
            }
        }
        for &i in &buoys {
            let o = &world.objects()[i];
            let d = (at(i)[0] - x).hypot(at(i)[1] - y);
            let Some(kind) = catalogue.get(&o.kind) else { continue };
            let (top, width) = size_of(&kind.solids);
            let e = ObjectExtent { centre: at(i), base_m: 0.0, height_m: top, width_m: width };
            let Some(truth) = feature_window(&cam, &t_true, &e, &Margin::NONE) else { continue };
            let whole = truth.x0 > 0 && truth.y0 > 0 && truth.x1 < calib.width && truth.y1 < calib.height;
            let hidden = windows.iter().any(|(dd, w)| {
                *dd < d - 0.5
                    && w.x0 < truth.x1 + 4
                    && truth.x0 < w.x1 + 4
                    && w.y0 < truth.y1 + 4
                    && truth.y0 < w.y1 + 4
            });
            if !(3.0..=40.0).contains(&d) || !whole || hidden {
                continue;
            }
            // Where the calibration puts it (the true pose), with 2 px to spare: the classes.
            let Some(win) = feature_window(&cam, &t_true, &e, &Margin { px: 2.0, ..Margin::NONE }) else { continue };
            let vote = classify(&img, &win, &params);
            tally.buoys += 1;
            if vote.colour == o.colour {
                tally.right += 1;
            } else {
                if vote.colour == Colour::Unknown {
                    tally.unknown += 1;
                }
                tally.wrong.push(format!("view {view}: {} {:?} at {d:.1} m: {vote:?}", o.kind, o.colour));
            }
            // As perception sees it: the window from the pose with the navigation's error
            // (0.2 m, 0.3 deg), searched within two sigma for the box of the expected size.
            let search = feature_window(&cam, &t_nav, &e, &Margin::default());
            let expected = feature_window(&cam, &t_nav, &e, &Margin { px: 1.0, ..Margin::NONE });
            if let (Some(search), Some(expected)) = (search, expected) {
                let sigma = 0.5 * (search.width() - expected.width()).max(2) as f64;
                let found = locate(&img, &search, expected.width(), expected.height(), sigma, &params);
                let vote = found.map(|w| classify(&img, &w, &params));
                if vote.is_some_and(|v| v.colour == o.colour) {
                    tally.nav_right += 1;
                } else {
                    tally.wrong.push(format!("view {view} (nav): {} {:?} at {d:.1} m: {vote:?}", o.kind, o.colour));
                }
            }
        }
    }
    for w in &tally.wrong {
        eprintln!("{w}");
    }
    let share = tally.right as f64 / tally.buoys.max(1) as f64;
    eprintln!("{} of {} buoys right ({:.1} %), {} unknown", tally.right, tally.buoys, 100.0 * share, tally.unknown);
    let nav = tally.nav_right as f64 / tally.buoys.max(1) as f64;
    eprintln!("with the navigation's error and the search: {} right ({:.1} %)", tally.nav_right, 100.0 * nav);
    assert!(tally.buoys >= 1000, "only {} buoys seen", tally.buoys);
    assert!(share >= 0.98, "{:.1} % right where the calibration puts them", 100.0 * share);
    assert!(nav >= 0.98, "{:.1} % right with the navigation's error", 100.0 * nav);
}
