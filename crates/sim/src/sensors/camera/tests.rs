use super::*;
use crate::course::{Course, LightTiming, Placed};
use crate::sensors::motion::BodyPose3;
use crate::sensors::scene::{SceneBuilder, Shore};
use crate::{BoatWorld, Catalogue, Environment, SimWorld, WorldParams};
use robotx_calib::{Calibration, Iso3};
use robotx_msgs::Colour;
use robotx_msgs::Pose2 as BoatPose;

fn calib() -> CameraCalib {
    Calibration::wamv().unwrap().camera("front").unwrap().clone()
}

fn body(x: f64, y: f64, yaw: f64) -> BodyState {
    BodyState { pose: BodyPose3 { x, y, z: 0.0, roll: 0.0, pitch: 0.0, yaw }, ..Default::default() }
}

fn world_from_optical(c: &CameraCalib, b: &BodyState) -> Iso3 {
    b.pose.world_from_body().compose(&c.body_from_optical())
}

fn px(img: &[u8], w: usize, x: usize, y: usize) -> [u8; 3] {
    let i = 3 * (y * w + x);
    [img[i], img[i + 1], img[i + 2]]
}

/// A scene of the objects `objects` on the robotx2014 course's shore.
fn scene_of(objects: &[(String, Placed)]) -> Scene {
    let course = Course::robotx2014().unwrap();
    let catalogue = Catalogue::robotx().unwrap();
    let boat = BoatWorld::wamv(Environment::CALM).unwrap();
    let world = SimWorld::from_objects(boat, &catalogue, objects, WorldParams::default()).unwrap();
    let b = SceneBuilder::new(&world, &catalogue, &course, 1);
    let mut scene = Scene::default();
    b.update(&world, &mut scene);
    scene
}

/// The whole robotx2014 course at its start.
fn robotx2014_scene() -> Scene {
    let course = Course::robotx2014().unwrap();
    let world = SimWorld::robotx(&course, Environment::CALM).unwrap();
    let b = SceneBuilder::new(&world, &Catalogue::robotx().unwrap(), &course, 1);
    let mut scene = Scene::default();
    b.update(&world, &mut scene);
    scene
}

#[test]
fn a_buoys_rendered_centroid_lands_where_the_calibration_predicts() {
    let c = calib();
    let (w, h) = (c.width as usize, c.height as usize);
    let params = CameraParams { reflections: false, threads: 1, ..CameraParams::clean() };
    let me = body(0.0, 0.0, 0.0);
    let empty = scene_of(&[]);
    let mut cam = CameraSim::new(c.clone(), params.clone(), 5).unwrap();
    let mut base = Vec::new();
    cam.render(&empty, &me, Stamp::ZERO, &mut base);
    let pose = world_from_optical(&c, &me);
    let mut worst: f64 = 0.0;
    for range in [8.0, 15.0, 25.0, 40.0] {
        for bearing_deg in [-30.0f64, 0.0, 20.0] {
            let b = bearing_deg.to_radians();
            let at = [range * b.cos(), range * b.sin()];
            let scene = scene_of(&[("buoy".into(), Placed::new("marker_buoy", Colour::Red, at))]);
            let mut cam = CameraSim::new(c.clone(), params.clone(), 5).unwrap();
            let mut img = Vec::new();
            cam.render(&scene, &me, Stamp::ZERO, &mut img);
            // Segment: the pixels the buoy changed.
            let (mut n, mut sx, mut sy) = (0.0, 0.0, 0.0);
            for y in 0..h {
                for x in 0..w {
                    let (p, q) = (px(&img, w, x, y), px(&base, w, x, y));
                    if p.iter().zip(q).any(|(a, b)| a.abs_diff(b) > 3) {
                        n += 1.0;
                        sx += x as f64;
                        sy += y as f64;
                    }
                }
            }
            assert!(n > 20.0, "buoy at {range} m, {bearing_deg} deg: {n} px");
            let got = [sx / n, sy / n];
            // The buoy is a cylinder standing on the water: its visible part is all of it.
            let centre = pose.apply_inverse([at[0], at[1], 0.59]);
            let want = c.project_optical(centre).unwrap();
            let err = (got[0] - want[0]).hypot(got[1] - want[1]);
            worst = worst.max(err);
            assert!(err < 2.0, "buoy at {range} m, {bearing_deg} deg: centroid {got:?}, predicted {want:?}");
            // Its colour is red under normal exposure.
            let p = px(&img, w, want[0].round() as usize, want[1].round() as usize);
            assert!(p[0] > 120 && p[0] as u32 > 2 * p[1] as u32 + 20 && p[0] as u32 > 2 * p[2] as u32 + 20, "{p:?}");
        }
    }
    assert!(worst > 0.0);
}

/// The colour name of a panel's mean pixel (`None`: dark).
fn led_colour(p: [f64; 3]) -> Option<Colour> {
    let [r, g, b] = p;
    if r.max(g).max(b) < 90.0 {
        return None;
    }
    let hi = |v: f64| v > 150.0;
    let lo = |v: f64| v < 110.0;
    Some(match (hi(r), hi(g), hi(b)) {
        (true, true, false) if lo(b) => Colour::Yellow,
        (true, false, false) if lo(g) && lo(b) => Colour::Red,
        (false, true, false) if lo(r) && lo(b) => Colour::Green,
        (false, false, true) if lo(r) && lo(g) => Colour::Blue,
        _ => Colour::Unknown,
    })
}

fn light_sequence_follows(timing: LightTiming, times: &[f64]) {
    let mut course = Course::robotx2014().unwrap();
    course.tasks.light_buoy.timing = timing;
    course.tasks.light_buoy.sequence = vec![Colour::Red, Colour::Yellow, Colour::Blue];
    let catalogue = Catalogue::robotx().unwrap();
    let mut world = SimWorld::robotx(&course, Environment::CALM).unwrap();
    let builder = SceneBuilder::new(&world, &catalogue, &course, 1);
    // Face the panel that looks out at 120 degrees, from 15 m.
    let buoy = course.tasks.light_buoy.buoy.position_m;
    let a = 120f64.to_radians();
    let at = [buoy[0] + 15.0 * a.cos(), buoy[1] + 15.0 * a.sin()];
    let yaw = a - std::f64::consts::PI;
    world.boat_mut().set_pose(BoatPose { x: at[0], y: at[1], yaw });
    let c = calib();
    let mut cam = CameraSim::new(c.clone(), CameraParams::default(), 3).unwrap();
    let mut scene = Scene::default();
    let mut img = Vec::new();
    let mut seen = Vec::new();
    for &t in times {
        world.run_for(t - world.time_s());
        builder.update(&world, &mut scene);
        let p = world.boat().pose();
        let me = body(p.x, p.y, p.yaw);
        cam.render(&scene, &me, Stamp::from_secs_f64(world.time_s()), &mut img);
        // The panel's face centre: tower half 0.15 m + the panel's 0.02 m, at z 1.3 m.
        let led = world.truth(world.objects().iter().position(|o| o.path == "tasks.light_buoy.buoy").unwrap()).unwrap();
        let face = [led.position_m[0] + 0.17 * a.cos(), led.position_m[1] + 0.17 * a.sin(), 1.3];
        let uv = c.project_optical(world_from_optical(&c, &me).apply_inverse(face)).unwrap();
        let mut mean = [0.0; 3];
        let mut n = 0.0;
        for y in uv[1].round() as usize - 2..=uv[1].round() as usize + 2 {
            for x in uv[0].round() as usize - 1..=uv[0].round() as usize + 1 {
                let q = px(&img, c.width as usize, x, y);
                for k in 0..3 {
                    mean[k] += q[k] as f64;
                }
                n += 1.0;
            }
        }
        let mean = mean.map(|v| v / n);
        let want = course.tasks.light_buoy.colour_at(world.time_s());
        assert_eq!(led_colour(mean), want, "{timing:?} at {:.2} s: panel {mean:?}", world.time_s());
        seen.push(want);
    }
    assert!(seen.contains(&None) && seen.contains(&Some(Colour::Yellow)), "{seen:?}");
}

#[test]
fn the_light_panel_follows_the_robotx2014_timing() {
    // 0.5 s per colour, then 2 s dark: period 3.5 s.
    light_sequence_follows(LightTiming::Robotx2014, &[0.25, 0.75, 1.25, 1.8, 2.6, 3.3, 3.8, 4.2]);
}

#[test]
fn the_light_panel_follows_the_vrx_timing() {
    // 1 s per colour, then 2 s dark: period 5 s.
    light_sequence_follows(LightTiming::Vrx, &[0.5, 1.5, 2.5, 3.5, 4.5, 5.3, 6.7]);
}

#[test]
fn placard_symbols_show_with_their_areas_on_the_face_towards_the_bays() {
    let course = Course::robotx2014().unwrap();
    let catalogue = Catalogue::robotx().unwrap();
    let world = SimWorld::robotx(&course, Environment::CALM).unwrap();
    let b = SceneBuilder::new(&world, &catalogue, &course, 1);
    let mut scene = Scene::default();
    b.update(&world, &mut scene);
    let c = calib();
    let (w, _) = (c.width as usize, c.height as usize);
    // The placards hang at x = 166 m (dock at 160, boards 6 m in), y = -6, 0, 6; from 16 m out.
    let me = body(150.0, 0.0, 0.0);
    let mut cam = CameraSim::new(c.clone(), CameraParams::clean(), 1).unwrap();
    let mut img = Vec::new();
    cam.render(&scene, &me, Stamp::ZERO, &mut img);
    let pose = world_from_optical(&c, &me);
    let project = |p: [f64; 3]| c.project_optical(pose.apply_inverse(p)).unwrap();
    let face_x = 166.0 - 0.025;
    let mut dark_px = Vec::new();
    for (bay_y, symbol_m2) in
        [(-6.0, 3f64.sqrt() / 4.0), (0.0, std::f64::consts::PI * 0.25), (6.0, 2.0 * 0.99 * 0.33 - 0.33 * 0.33)]
    {
        // Pixels per square metre on the board: the projected area of a 1 m square at its centre.
        let q = [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]
            .map(|[dy, dz]| project([face_x, bay_y + dy, 1.5 + dz]));
        let per_m2 = 0.5 * (0..4).map(|i| q[i][0] * q[(i + 1) % 4][1] - q[(i + 1) % 4][0] * q[i][1]).sum::<f64>().abs();
        // Dark pixels inside the board (1.6 x 2.6 m of it, away from its edges).
        let corners =
            [[-0.8, 0.2], [0.8, 0.2], [-0.8, 2.8], [0.8, 2.8]].map(|[dy, z]| project([face_x, bay_y + dy, z]));
        let (x0, x1) = (
            corners.iter().map(|p| p[0]).fold(f64::MAX, f64::min),
            corners.iter().map(|p| p[0]).fold(f64::MIN, f64::max),
        );
        let (y0, y1) = (
            corners.iter().map(|p| p[1]).fold(f64::MAX, f64::min),
            corners.iter().map(|p| p[1]).fold(f64::MIN, f64::max),
        );
        let mut dark = 0.0;
        let mut white = 0usize;
        for y in y0.ceil() as usize..y1.floor() as usize {
            for x in x0.ceil() as usize..x1.floor() as usize {
                let p = px(&img, w, x, y);
                let l = (p[0] as f64 + p[1] as f64 + p[2] as f64) / 3.0;
                // Coverage from the grey level between board white and symbol black.
                dark += ((200.0 - l) / 170.0).clamp(0.0, 1.0);
                white += (l > 200.0) as usize;
            }
        }
        let want = symbol_m2 * per_m2;
        assert!((dark - want).abs() < 0.1 * want, "bay at y {bay_y}: {dark:.0} dark px, symbol {want:.0} px");
        assert!(white as f64 > 2.0 * want, "the board is white");
        dark_px.push(dark);
    }
    // Triangle < cross < circle.
    assert!(dark_px[0] < dark_px[2] && dark_px[2] < dark_px[1], "{dark_px:?}");

    // From behind (east of the dock), the boards' backs carry no symbol.
    let behind = body(185.0, 0.0, std::f64::consts::PI);
    cam.render(&scene, &behind, Stamp::ZERO, &mut img);
    let pose = world_from_optical(&c, &behind);
    let at = |dy: f64| {
        let q = c.project_optical(pose.apply_inverse([166.025, dy, 1.5])).unwrap();
        px(&img, w, q[0].round() as usize, q[1].round() as usize)
    };
    let (mid, side) = (at(0.0), at(0.8));
    assert!(mid.iter().zip(side).all(|(a, b)| a.abs_diff(b) < 12), "back of the circle's board: {mid:?} vs {side:?}");
}

#[test]
fn frames_are_deterministic_for_a_seed_whatever_the_threads() {
    let scene = scene_of(&[("b".into(), Placed::new("marker_buoy", Colour::Green, [12.0, 2.0]))]);
    let c = calib();
    let mut moving = body(0.0, 0.0, 0.1);
    moving.yaw_rate = 0.8;
    let render = |seed: u64, threads: usize| {
        let mut cam = CameraSim::new(c.clone(), CameraParams { threads, ..CameraParams::default() }, seed).unwrap();
        let (mut a, mut b) = (Vec::new(), Vec::new());
        cam.render(&scene, &moving, Stamp::ZERO, &mut a);
        let meta = cam.render(&scene, &moving, Stamp::from_secs_f64(0.1), &mut b);
        (a, b, meta)
    };
    let (a1, b1, m1) = render(9, 2);
    let (a2, b2, m2) = render(9, 1);
    assert!(a1 == a2 && b1 == b2, "same seed, other thread count: frames differ");
    assert_eq!(m1, m2);
    assert_eq!((m1.seq, m1.width, m1.height, m1.stride), (1, 1280, 720, 3840));
    assert_eq!(m1.camera.as_str(), "front");
    let (a3, _, _) = render(10, 2);
    assert!(a1 != a3, "another seed gives other noise");
}

#[test]
fn exposure_wanders_between_frames() {
    let scene = scene_of(&[]);
    let c = calib();
    let mut cam = CameraSim::new(c, CameraParams::default(), 4).unwrap();
    let mut img = Vec::new();
    let (mut means, mut exposures) = (Vec::new(), Vec::new());
    for k in 0..30 {
        let meta = cam.render(&scene, &body(0.0, 0.0, 0.0), Stamp::from_secs_f64(k as f64 * 0.1), &mut img);
        exposures.push(meta.exposure_s as f64);
        means.push(img.iter().map(|&v| v as f64).sum::<f64>() / img.len() as f64);
    }
    let (lo, hi) = (exposures.iter().cloned().fold(f64::MAX, f64::min), exposures.iter().cloned().fold(0.0, f64::max));
    assert!(hi / lo > 1.1 && hi / lo < 3.0, "exposures {lo:.4}..{hi:.4} s");
    let (mlo, mhi) = (means.iter().cloned().fold(f64::MAX, f64::min), means.iter().cloned().fold(0.0, f64::max));
    assert!(mhi / mlo > 1.04 && mhi / mlo < 1.8, "mean levels {mlo:.1}..{mhi:.1}");
}

#[test]
fn noise_has_the_configured_sigma() {
    let mut scene = scene_of(&[]);
    scene.shore = Shore::default();
    let c = calib();
    let quiet = CameraParams { clouds: 0.0, ..CameraParams::clean() };
    let noisy = CameraParams { noise_sigma: 0.007, ..quiet.clone() };
    let (mut a, mut b) = (Vec::new(), Vec::new());
    CameraSim::new(c.clone(), quiet, 2).unwrap().render(&scene, &body(0.0, 0.0, 0.0), Stamp::ZERO, &mut a);
    CameraSim::new(c.clone(), noisy, 2).unwrap().render(&scene, &body(0.0, 0.0, 0.0), Stamp::ZERO, &mut b);
    // A flat patch of sky, away from the sun (behind the camera) and from saturation.
    let (mut n, mut s, mut ss) = (0.0, 0.0, 0.0);
    for y in 10..60 {
        for x in 300..980 {
            let i = 3 * (y * c.width as usize + x);
            for k in 0..3 {
                assert!(a[i + k] > 20 && a[i + k] < 235, "patch not mid-range: {}", a[i + k]);
                let d = b[i + k] as f64 - a[i + k] as f64;
                n += 1.0;
                s += d;
                ss += d * d;
            }
        }
    }
    let sigma = (ss / n - (s / n).powi(2)).sqrt() / 255.0;
    assert!((sigma - 0.007).abs() < 0.001, "noise sigma {sigma:.4} of full scale");
    assert!((s / n).abs() < 0.1, "noise is biased: {}", s / n);
}

#[test]
fn turning_blurs_by_the_angle_swept_in_the_exposure() {
    let c = calib();
    let mut b = body(0.0, 0.0, 0.0);
    b.yaw_rate = 1.0;
    // f * |omega_y| * T: the yaw axis is 15 degrees off the optical y axis.
    let want = c.fx * 15f64.to_radians().cos() * 0.004;
    assert_eq!(post::blur_lengths(&c, &b, 0.004), [want.round() as usize, 1]);
    b.yaw_rate = 0.0;
    b.attitude_rate[1] = 0.5;
    assert_eq!(post::blur_lengths(&c, &b, 0.01), [1, (c.fy * 0.5 * 0.01).round() as usize]);
    // And a blurred frame still renders, with the buoy's edge spread.
    let scene = scene_of(&[("b".into(), Placed::new("marker_buoy", Colour::Red, [10.0, 0.0]))]);
    let mut fast = body(0.0, 0.0, 0.0);
    fast.yaw_rate = 2.0;
    let params = CameraParams { motion_blur: true, exposure_s: 0.01, ..CameraParams::clean() };
    let (mut sharp, mut smeared) = (Vec::new(), Vec::new());
    CameraSim::new(c.clone(), params.clone(), 1).unwrap().render(&scene, &body(0.0, 0.0, 0.0), Stamp::ZERO, &mut sharp);
    CameraSim::new(c.clone(), params, 1).unwrap().render(&scene, &fast, Stamp::ZERO, &mut smeared);
    let centre = c.project_body([10.0 - 0.75, 0.0, 0.59 - 1.5]).unwrap();
    let row = centre[1].round() as usize;
    let w = c.width as usize;
    // Pixels part buoy, part water: redness (R - (G + B) / 2) between the water's and the paint's.
    let edge = |img: &[u8]| {
        (0..w)
            .filter(|&x| {
                let p = px(img, w, x, row).map(|v| v as f64);
                (-12.0..35.0).contains(&(p[0] - 0.5 * (p[1] + p[2])))
            })
            .count()
    };
    assert!(edge(&smeared) > edge(&sharp) + 6, "blurred edge {} px vs sharp {} px", edge(&smeared), edge(&sharp));
}

#[test]
fn bad_parameters_are_refused_by_field() {
    let c = calib();
    for (p, field) in [
        (CameraParams { noise_sigma: -0.1, ..CameraParams::default() }, "camera.noise_sigma"),
        (CameraParams { threads: 0, ..CameraParams::default() }, "camera.threads"),
        (CameraParams { rate_hz: f64::NAN, ..CameraParams::default() }, "camera.rate_hz"),
        (CameraParams { haze: 1.0, ..CameraParams::default() }, "camera.haze"),
        (CameraParams { name: String::new(), ..CameraParams::default() }, "camera.name"),
    ] {
        let e = CameraSim::new(c.clone(), p, 1).err().expect("refused");
        assert!(e.to_string().contains(field), "{e} does not name {field}");
    }
    let mut bad = c.clone();
    bad.fx = -3.0;
    assert!(CameraSim::new(bad, CameraParams::default(), 1).err().unwrap().to_string().contains("calib.fx"));
    let parsed: CameraParams = toml::from_str("noise_sigma = 0.01\nthreads = 1").unwrap();
    assert_eq!((parsed.noise_sigma, parsed.threads, parsed.rate_hz), (0.01, 1, 10.0));
    assert!(toml::from_str::<CameraParams>("nois_sigma = 0.01").is_err());
}

#[test]
fn the_simd_build_renders_the_same_bits_as_the_baseline() {
    let scene = robotx2014_scene();
    let c = calib();
    // Still (the background encoded at its samples) and turning (motion blur: every pixel
    // encoded after the blur).
    let still = body(0.0, 0.0, -0.3);
    let mut turning = still;
    turning.yaw_rate = 0.6;
    let mut frames = Vec::new();
    for simd in Simd::available() {
        let mut cam = CameraSim::new(c.clone(), CameraParams::default(), 8).unwrap();
        cam.simd = simd;
        let (mut a, mut b) = (Vec::new(), Vec::new());
        cam.render(&scene, &still, Stamp::ZERO, &mut a);
        cam.render(&scene, &turning, Stamp::ZERO, &mut b);
        frames.push((a, b));
    }
    assert!(frames.windows(2).all(|f| f[0] == f[1]), "the builds {:?} differ", Simd::available());
}

#[test]
fn a_part_reaching_behind_the_camera_is_cast_wherever_it_shows() {
    use crate::sensors::geometry::Shape3;
    use crate::sensors::scene::{Prim, Surface};
    let c = calib();
    let me = body(0.0, 0.0, 0.0);
    let pose = world_from_optical(&c, &me);
    // Walls alongside and across the boat, through the camera plane (the eye is at x = 0.75).
    for (centre, half, yaw) in [
        ([0.5, 2.0, 1.0], [3.0, 0.3, 1.0], 0.0),
        ([0.9, -1.5, 0.5], [2.0, 0.2, 2.0], 0.4),
        ([2.0, 0.0, -0.2], [1.3, 6.0, 0.3], 0.0),
    ] {
        let prim = Prim::new(Shape3::Box { centre, half, yaw }, Surface::Paint, [0.5; 3], 100.0, 0);
        let scene = Scene { prims: vec![prim], ..Default::default() };
        let mut rects = Vec::new();
        objects::object_rects(&c, &pose, &scene, false, &mut rects);
        let (w, h) = (c.width as usize, c.height as usize);
        let mut shown = 0;
        for v in 0..h {
            for u in 0..w {
                let r = pose.rotation.apply(c.ray_optical(u as f64, v as f64));
                let n = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
                if prim.intersect(pose.translation, [r[0] / n, r[1] / n, r[2] / n], 0.05, 1e9).is_some() {
                    shown += 1;
                    let inside = rects.iter().any(|q| {
                        (q.x0 as usize..q.x1 as usize).contains(&u) && (q.y0 as usize..q.y1 as usize).contains(&v)
                    });
                    assert!(inside, "{centre:?}: pixel ({u}, {v}) shows the part outside {rects:?}");
                }
            }
        }
        assert!(shown > 1000, "{centre:?}: the part shows in {shown} px");
        let area: u64 = rects.iter().map(|q| ((q.x1 - q.x0) * (q.y1 - q.y0)) as u64).sum();
        assert!(area < (w * h) as u64, "{centre:?}: the rectangle is the whole image");
    }
}

/// FNV-1a over a frame's bytes: a change anywhere in the renderer (or the noise stream it
/// draws from) shows as another value.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3))
}

/// Refactors of the renderer and of its random streams must keep frames bit for bit: these are
/// the hashes of seeded robotx2014 frames (still, turning with blur, the dock) as rendered when
/// the background was one module and the noise a hand-written xoshiro256++.
#[test]
fn seeded_frames_keep_their_recorded_hashes() {
    let mut scene = robotx2014_scene();
    let c = calib();
    let mut cam = CameraSim::new(c, CameraParams::default(), 11).unwrap();
    let mut turning = body(0.0, 0.0, 0.2);
    turning.yaw_rate = 0.5;
    let poses = [body(0.0, 0.0, 0.0), body(0.0, 0.0, 0.0), turning, body(140.0, 0.0, 0.0), body(60.0, -20.0, 1.2)];
    let mut img = Vec::new();
    let mut got = Vec::new();
    for (k, pose) in poses.iter().enumerate() {
        scene.time_s = k as f64 * 0.1;
        cam.render(&scene, pose, Stamp::from_secs_f64(scene.time_s), &mut img);
        got.push(fnv1a(&img));
    }
    let want: [u64; 5] = [
        0xf84f_85dd_9f16_f73c,
        0x64be_f170_32ba_8551,
        0x8c5e_3f37_b264_6362,
        0xfe2f_158d_c76f_5387,
        0x7b41_b1e7_f24f_1573,
    ];
    assert_eq!(got, want, "rendered frames changed: {got:#018x?}");
}
