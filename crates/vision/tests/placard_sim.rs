//! Placards on simulator-rendered frames: 300 random views of the dock of a random course, the
//! camera 5-30 m from one of its placards and up to 45 deg off the board's axis, with a random
//! sun, the camera's noise, auto exposure and motion blur (the boat turning, rolling and
//! pitching), and in some views defocus, glare or a post in front of the board. Every symbol the
//! detector reports is scored against the truth (precision); every symbol 5-30 m off, within
//! 45 deg of its axis, whole in the frame and not behind another board must be found (recall).
//! Then 100 views of the rest of the course (buoys, totems, the light buoy, the shore and its
//! buildings, glint), where every report is a false one.

mod common;

use common::Rng;
use robotx_calib::Calibration;
use robotx_calib::Pose3;
use robotx_msgs::Pose2;
use robotx_msgs::{Shape, Stamp};
use robotx_sim::sensors::camera::{CameraParams, CameraSim};
use robotx_sim::sensors::motion::{BodyPose3, BodyState};
use robotx_sim::sensors::scene::{Scene, SceneBuilder, Sun};
use robotx_sim::{Catalogue, Class, Course, Environment, SimWorld};
use robotx_vision::{CameraModel, PlacardDetector, RgbImage};
use std::f64::consts::PI;

/// One placard's symbol as the camera should see it.
struct Truth {
    shape: Shape,
    centre: [f64; 2],
    /// Half the symbol's size in the image, px.
    half_px: f64,
    /// Horizontal range, m, and angle off the board's axis, rad.
    range_m: f64,
    off_axis: f64,
    /// The board's box in the image (for hiding the symbols behind it).
    board: [f64; 4],
    in_frame: bool,
}

/// Post effects on the frame: defocus, glare, an occluding post.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Effect {
    None,
    Defocus(usize),
    Glare { at: [f64; 2], radius: f64, gain: f64 },
    Post { x: f64, width: f64 },
}

fn apply(effect: Effect, rgb: &mut [u8], w: usize, h: usize) {
    match effect {
        Effect::None => {}
        Effect::Defocus(r) => {
            // A box blur of radius r: along rows (step 1 pixel of n = w), then along columns
            // (step w pixels of n = h).
            let mut tmp = rgb.to_vec();
            box_pass(rgb, &mut tmp, w, h, r, true);
            box_pass(&tmp, rgb, w, h, r, false);
        }
        Effect::Glare { at, radius, gain } => {
            for (i, p) in rgb.chunks_exact_mut(3).enumerate() {
                let (x, y) = ((i % w) as f64, (i / w) as f64);
                let d2 = ((x - at[0]).powi(2) + (y - at[1]).powi(2)) / (radius * radius);
                let add = gain * (-d2).exp();
                for c in p.iter_mut() {
                    *c = (*c as f64 + add).min(255.0) as u8;
                }
            }
        }
        Effect::Post { x, width } => {
            for (i, p) in rgb.chunks_exact_mut(3).enumerate() {
                if ((i % w) as f64 - x).abs() <= 0.5 * width {
                    p.copy_from_slice(&[70, 62, 55]);
                }
            }
        }
    }
}

/// One pass of a box blur of radius `r` from `src` into `dst`, along rows or columns.
fn box_pass(src: &[u8], dst: &mut [u8], w: usize, h: usize, r: usize, rows: bool) {
    let (n, stride) = if rows { (w, 1) } else { (h, w) };
    for y in 0..h {
        for x in 0..w {
            let (i, base) = if rows { (x, y * w) } else { (y, x) };
            let (a, b) = (i.saturating_sub(r), (i + r).min(n - 1));
            for c in 0..3 {
                let s: u32 = (a..=b).map(|k| src[3 * (base + k * stride) + c] as u32).sum();
                dst[3 * (y * w + x) + c] = (s / (b - a + 1) as u32) as u8;
            }
        }
    }
}

#[derive(Default)]
struct Tally {
    eligible: u32,
    found: u32,
    reported: u32,
    right: u32,
    wrong: Vec<String>,
    missed: Vec<String>,
}

#[test]
fn placards_are_read_with_precision_099_and_recall_09_over_300_views() {
    let catalogue = Catalogue::robotx().unwrap();
    let calib = Calibration::wamv().unwrap().camera("front").unwrap().clone();
    let cam = CameraModel::new(calib.clone());
    let (w, h) = (calib.width as usize, calib.height as usize);
    let mut det = PlacardDetector::default();
    let mut rng = Rng(29);
    let mut tally = Tally::default();
    let mut rgb = Vec::new();
    let mut out = Vec::new();
    let (placard_views, views) = (300, 400);
    let mut world = None;
    let mut course = Course::random(0);
    for view in 0..views {
        // A new course every third view.
        if view % 3 == 0 {
            course = Course::random(500 + view / 3);
            world = SimWorld::robotx(&course, Environment::CALM).ok();
        }
        let world = world.as_mut().unwrap();
        let placards: Vec<usize> =
            (0..world.objects().len()).filter(|&i| world.objects()[i].class == Class::Placard).collect();
        let symbol_of = |j: usize| course.tasks.docking.placards[j].symbol;
        // The camera 5-30 m from a random placard, up to 45 deg off its axis, the placard
        // anywhere across the middle 60 deg of the view; the boat rolling and pitching.
        // After those, clutter: a buoy, a totem or the light buoy from 5-40 m, whatever is
        // behind it; any report that is not a placard's symbol is a false one.
        let (x, y, yaw, r) = if view < placard_views {
            let target = &world.objects()[placards[view as usize % placards.len()]];
            let (r, alpha) = (rng.range(5.0, 30.0), rng.range(-45f64.to_radians(), 45f64.to_radians()));
            let out_dir = target.yaw_rad + PI + alpha;
            let (x, y) = (target.anchor_m[0] + r * out_dir.cos(), target.anchor_m[1] + r * out_dir.sin());
            (x, y, out_dir + PI + rng.range(-30f64.to_radians(), 30f64.to_radians()), r)
        } else {
            let others: Vec<usize> = (0..world.objects().len())
                .filter(|&i| matches!(world.objects()[i].class, Class::Buoy | Class::Totem | Class::LightBuoy))
                .collect();
            let target = &world.objects()[others[(rng.uniform() * others.len() as f64) as usize % others.len()]];
            let (r, bearing) = (rng.range(5.0, 40.0), rng.range(-PI, PI));
            let (x, y) = (target.anchor_m[0] - r * bearing.cos(), target.anchor_m[1] - r * bearing.sin());
            (x, y, bearing + rng.range(-25f64.to_radians(), 25f64.to_radians()), -1.0)
        };
        let (roll, pitch) = (rng.range(-0.05, 0.05), rng.range(-0.04, 0.04));
        world.boat_mut().set_pose(Pose2 { x, y, yaw });
        let mut builder = SceneBuilder::new(world, &catalogue, &course, view);
        builder.set_sun(Sun::at(rng.range(15.0, 70.0), rng.range(0.0, 360.0)));
        let mut scene = Scene::default();
        builder.update(world, &mut scene);
        let body = BodyState {
            pose: BodyPose3 { x, y, z: 0.0, roll, pitch, yaw },
            yaw_rate: rng.range(-0.4, 0.4),
            attitude_rate: [rng.range(-0.1, 0.1), rng.range(-0.1, 0.1), 0.0],
            ..Default::default()
        };
        let mut sim = CameraSim::new(calib.clone(), CameraParams::default(), view).unwrap();
        for k in 0..6 {
            sim.render(&scene, &body, Stamp::from_secs_f64(k as f64 * 0.1), &mut rgb);
        }
        // The truth: each placard's symbol centre and board corners through eq. 3.
        let t = cam.world_from_optical(&Pose3 { x, y, z: 0.0, roll, pitch, yaw });
        let truths: Vec<Truth> = placards
            .iter()
            .enumerate()
            .filter_map(|(j, &i)| {
                let o = &world.objects()[i];
                let (c, s) = (o.yaw_rad.cos(), o.yaw_rad.sin());
                // The board's face is 2.5 cm towards -x of its centre line; the symbol at 1.5 m.
                let face = |u: f64, z: f64| [o.anchor_m[0] - 0.025 * c - u * s, o.anchor_m[1] - 0.025 * s + u * c, z];
                let (centre, _) = cam.project(&t, face(0.0, 1.5))?;
                let corners: Vec<[f64; 2]> = [(-1.0, 0.0), (1.0, 0.0), (-1.0, 3.0), (1.0, 3.0)]
                    .iter()
                    .filter_map(|&(u, z)| cam.project(&t, face(u, z)).map(|p| p.0))
                    .collect();
                let sym: Vec<[f64; 2]> = [(-0.5, 1.0), (0.5, 1.0), (-0.5, 2.0), (0.5, 2.0)]
                    .iter()
                    .filter_map(|&(u, z)| cam.project(&t, face(u, z)).map(|p| p.0))
                    .collect();
                let span = |v: &[[f64; 2]], k: usize| {
                    v.iter().map(|p| p[k]).fold(f64::MAX, f64::min)..=v.iter().map(|p| p[k]).fold(f64::MIN, f64::max)
                };
                let (sx, sy) = (span(&sym, 0), span(&sym, 1));
                let half_px = 0.5 * (sx.end() - sx.start()).max(sy.end() - sy.start());
                let (bx, by) = (span(&corners, 0), span(&corners, 1));
                let to_cam = [x - o.anchor_m[0], y - o.anchor_m[1]];
                let range_m = to_cam[0].hypot(to_cam[1]);
                let normal = [-c, -s];
                let off_axis = ((to_cam[0] * normal[0] + to_cam[1] * normal[1]) / range_m).clamp(-1.0, 1.0).acos();
                let in_frame = sym.len() == 4
                    && *sx.start() > 2.0
                    && *sy.start() > 2.0
                    && *sx.end() < w as f64 - 3.0
                    && *sy.end() < h as f64 - 3.0;
                let sane =
                    (0.0..w as f64).contains(&centre[0]) && (0.0..h as f64).contains(&centre[1]) && half_px < 400.0;
                if !sane {
                    return None;
                }
                Some(Truth {
                    shape: symbol_of(j),
                    centre,
                    half_px,
                    range_m,
                    off_axis,
                    board: [*bx.start(), *by.start(), *bx.end(), *by.end()],
                    in_frame,
                })
            })
            .collect();
        // Defocus, glare on the target's board, or a post in front of it, each in a sixth of
        // the views.
        let tc =
            truths.iter().find(|tr| tr.range_m < r + 0.01 && tr.range_m > r - 0.01).map(|tr| (tr.centre, tr.half_px));
        let effect = match (view % 6, tc) {
            (1, _) => Effect::Defocus(1 + (rng.uniform() * 2.0) as usize),
            (3, Some((c, hp))) => Effect::Glare {
                at: [c[0] + rng.range(-3.0, 3.0) * hp, c[1] + rng.range(-3.0, 3.0) * hp],
                radius: hp * rng.range(1.0, 3.0),
                gain: rng.range(60.0, 140.0),
            },
            (5, Some((c, hp))) => {
                // On the board beside the symbol, from just clipping its edge to a symbol's
                // width off.
                let side = if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
                let width = hp * rng.range(0.3, 0.8);
                Effect::Post { x: c[0] + side * (hp * rng.range(0.9, 2.0) + 0.5 * width), width }
            }
            _ => Effect::None,
        };
        apply(effect, &mut rgb, w, h);
        det.detect(&RgbImage { width: calib.width, height: calib.height, data: &rgb }, &mut out);
        // Precision: each report is a symbol, and the right one.
        let mut hit = vec![false; truths.len()];
        for p in &out {
            tally.reported += 1;
            let m = truths.iter().position(|tr| {
                (p.centre[0] as f64 - tr.centre[0]).abs() < 0.5 * tr.half_px + 3.0
                    && (p.centre[1] as f64 - tr.centre[1]).abs() < 0.5 * tr.half_px + 3.0
            });
            match m {
                Some(k) if truths[k].shape == p.shape => {
                    tally.right += 1;
                    hit[k] = true;
                }
                _ => tally.wrong.push(format!(
                    "view {view} ({effect:?}): {:?} at {:?} (conf {:.2}, ncc {:?}, k {:.2}, sol {:.2}); truth {:?}",
                    p.shape,
                    p.centre,
                    p.confidence,
                    p.ncc,
                    p.k,
                    p.solidity,
                    m.map(|k| (truths[k].shape, truths[k].centre))
                )),
            }
        }
        // Recall: each symbol that should be readable.
        for (k, tr) in truths.iter().enumerate() {
            let behind = truths.iter().any(|o| {
                o.range_m < tr.range_m - 0.5
                    && o.board[0] < tr.centre[0] + tr.half_px
                    && tr.centre[0] - tr.half_px < o.board[2]
                    && o.board[1] < tr.centre[1] + tr.half_px
                    && tr.centre[1] - tr.half_px < o.board[3]
            });
            if !tr.in_frame || behind || !(5.0..=30.0).contains(&tr.range_m) || tr.off_axis > 45f64.to_radians() {
                continue;
            }
            tally.eligible += 1;
            if hit[k] {
                tally.found += 1;
            } else {
                tally.missed.push(format!(
                    "view {view} ({effect:?}): {:?} at {:?}, {:.1} m, {:.0} deg off, {:.0} px: {:?}",
                    tr.shape,
                    tr.centre,
                    tr.range_m,
                    tr.off_axis.to_degrees(),
                    2.0 * tr.half_px,
                    det.rejections()
                ));
            }
        }
    }
    for m in tally.wrong.iter().chain(&tally.missed) {
        eprintln!("{m}");
    }
    let precision = tally.right as f64 / tally.reported.max(1) as f64;
    let recall = tally.found as f64 / tally.eligible.max(1) as f64;
    eprintln!(
        "{} reports, {} right: precision {precision:.3}; {} of {} readable symbols found: recall {recall:.3}",
        tally.reported, tally.right, tally.found, tally.eligible
    );
    assert!(tally.eligible >= 300, "only {} readable symbols", tally.eligible);
    assert!(precision >= 0.99, "precision {precision:.3}");
    assert!(recall >= 0.9, "recall {recall:.3}");
}
