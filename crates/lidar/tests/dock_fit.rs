//! The dock fitter on synthetic scans against a known pose: rays cast in the plane from a
//! sensor onto the model's outline (the 0.4 m faces hide one another, the boards are seen over
//! them), 2 cm of range noise, outliers over the docking area, hits on the tops behind faces,
//! whole and partial views; and inputs that must not break it.

use robotx_lidar::dock::{DockConfig, FitCheck};
use robotx_lidar::{DockFitter, DockModel};
use robotx_msgs::{Pose2, Region, wrap_pi};

/// splitmix64, and normal deviates by Box-Muller.
struct Rng(u64);
impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        (((z ^ (z >> 31)) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        (-2.0 * self.uniform().ln()).sqrt() * (std::f64::consts::TAU * self.uniform()).cos()
    }
}

/// Range along the ray `o + r u` to the nearest of `model`'s faces that face `o` and stand at
/// least `min_top` tall (dock frame).
fn cast(model: &DockModel, o: [f64; 2], u: [f64; 2], min_top: f64) -> Option<f64> {
    let mut best: Option<f64> = None;
    for s in model.segments().iter().filter(|s| s.top >= min_top && s.faces(o)) {
        let d = [s.b[0] - s.a[0], s.b[1] - s.a[1]];
        let den = u[0] * d[1] - u[1] * d[0];
        if den.abs() < 1e-12 {
            continue;
        }
        let w = [s.a[0] - o[0], s.a[1] - o[1]];
        let r = (w[0] * d[1] - w[1] * d[0]) / den;
        let t = (w[0] * u[1] - w[1] * u[0]) / den;
        if r > 0.0 && (0.0..=1.0).contains(&t) && best.is_none_or(|b| r < b) {
            best = Some(r);
        }
    }
    best
}

/// A scan of the dock at `truth` from `sensor` (dock frame) over azimuths `from..to` (rad,
/// dock frame), every 0.2 deg: the low faces at 0.2 m, the boards at 2 m (over the low faces),
/// `outliers` points anywhere in `area`, `tops` hits a metre behind the faces they passed over.
fn scan(
    truth: &Pose2,
    sensor: [f64; 2],
    (from, to): (f64, f64),
    outliers: usize,
    tops: bool,
    area: &Region,
    rng: &mut Rng,
) -> Vec<[f64; 3]> {
    let model = DockModel::default();
    let mut pts = Vec::new();
    let n = ((to - from) / 0.2f64.to_radians()) as usize;
    for k in 0..=n {
        let a = from + (to - from) * k as f64 / n as f64;
        let u = [a.cos(), a.sin()];
        for (min_top, z) in [(0.0, 0.2), (1.0, 2.0)] {
            if let Some(r) = cast(&model, sensor, u, min_top) {
                let r = r + 0.02 * rng.normal();
                let p = truth.to_world([sensor[0] + r * u[0], sensor[1] + r * u[1]]);
                pts.push([p[0], p[1], z]);
                if tops && min_top == 0.0 && k % 3 == 0 {
                    let q = truth.to_world([sensor[0] + (r + 1.0) * u[0], sensor[1] + (r + 1.0) * u[1]]);
                    if model.inside(truth.to_body(q)) {
                        pts.push([q[0], q[1], 0.4]);
                    }
                }
            }
        }
    }
    let (lo, hi) = bounds(area);
    for _ in 0..outliers {
        let p = [lo[0] + (hi[0] - lo[0]) * rng.uniform(), lo[1] + (hi[1] - lo[1]) * rng.uniform()];
        pts.push([p[0], p[1], 3.0 * rng.uniform()]);
    }
    pts
}

fn bounds(area: &Region) -> ([f64; 2], [f64; 2]) {
    let c = area.corners.as_slice();
    let lo = [c.iter().map(|p| p.x).fold(f64::MAX, f64::min), c.iter().map(|p| p.y).fold(f64::MAX, f64::min)];
    let hi = [c.iter().map(|p| p.x).fold(f64::MIN, f64::max), c.iter().map(|p| p.y).fold(f64::MIN, f64::max)];
    (lo, hi)
}

/// A square docking area `half` m about the dock frame's point `at`.
fn area_about(truth: &Pose2, at: [f64; 2], half: f64) -> Region {
    let c = truth.to_world(at);
    Region::from_corners(&[
        [c[0] - half, c[1] - half],
        [c[0] + half, c[1] - half],
        [c[0] + half, c[1] + half],
        [c[0] - half, c[1] + half],
    ])
}

fn errors(fit: &Pose2, truth: &Pose2) -> (f64, f64) {
    ((fit.x - truth.x).hypot(fit.y - truth.y), wrap_pi(fit.yaw - truth.yaw).abs().to_degrees())
}

fn fitter() -> DockFitter {
    DockFitter::new(DockModel::default(), DockConfig::default().fit).unwrap()
}

#[test]
fn acquires_a_whole_view_through_noise_outliers_and_tops() {
    let truth = Pose2 { x: 212.0, y: -40.0, yaw: 2.4 };
    let area = area_about(&truth, [6.0, 3.0], 25.0);
    let mut rng = Rng(1);
    let sensor = [-15.0, 2.0];
    let pts = scan(&truth, sensor, (-1.2, 1.2), 150, true, &area, &mut rng);
    let mut f = fitter();
    let fit = f.fit(&pts, truth.to_world(sensor), &area);
    let (e, y) = errors(&fit.pose, &truth);
    eprintln!("{} points: {fit:?}, {e:.3} m {y:.2} deg", pts.len());
    assert!(fit.valid && !fit.tracked, "{fit:?}");
    assert!(e < 0.05 && y < 0.3, "{e:.3} m {y:.2} deg");
    // The next scan is tracked from it.
    let fit = f.fit(&pts, truth.to_world(sensor), &area);
    assert!(fit.valid && fit.tracked && errors(&fit.pose, &truth).0 < 0.05, "{fit:?}");
}

#[test]
fn acquires_partial_views_and_never_takes_a_wrong_one() {
    let mut rng = Rng(2);
    let mut valid = Vec::new();
    for (k, (sensor, sector, boards)) in [
        // 57 deg off to the left: the near fingers hide most of the far bays' backs.
        ([-9.0, 14.0], (-1.6, 0.0), true),
        // Far to the right, looking across the mouths.
        ([-6.0, -22.0], (0.6, 1.7), true),
        // Close in front of the middle bay, a 100 deg sector.
        ([-7.0, 0.0], (-0.9, 0.9), true),
        // The low faces only (the boards hidden), from 12 m.
        ([-12.0, 4.0], (-1.2, 1.2), false),
        // Only the two left bays and the dock's left end, the third board hidden.
        ([-10.0, 8.0], (-0.5, 1.2), true),
        // Only the middle bay.
        ([-12.0, 0.0], (-0.25, 0.25), true),
    ]
    .into_iter()
    .enumerate()
    {
        let truth = Pose2 { x: -30.0 + 10.0 * k as f64, y: 75.0, yaw: -0.3 + 0.2 * k as f64 };
        let area = area_about(&truth, [2.0, -2.0], 22.0);
        let mut pts = scan(&truth, sensor, sector, 60, true, &area, &mut rng);
        if !boards {
            pts.retain(|p| p[2] < 1.0);
        }
        let fit = fitter().fit(&pts, truth.to_world(sensor), &area);
        let (e, y) = errors(&fit.pose, &truth);
        eprintln!(
            "view {k}: {} points, {:?} {e:.3} m {y:.2} deg, runner-up {:.2}",
            pts.len(),
            fit.check,
            fit.runner_up
        );
        if fit.valid {
            assert!(e < 0.1 && y < 0.5, "view {k}: {e:.3} m {y:.2} deg, {fit:?}");
        }
        valid.push(fit.valid);
    }
    // A view that hides a board the sensor faces is refused: the dock one bay over fits what
    // is left as well (and on the water the boards, 3 m tall, are seen over everything).
    assert_eq!(valid, [true, true, true, false, false, false]);
}

#[test]
fn tracks_from_half_a_metre_and_three_degrees_off() {
    let truth = Pose2 { x: 10.0, y: 10.0, yaw: 0.2 };
    let area = area_about(&truth, [4.0, 0.0], 20.0);
    let mut rng = Rng(3);
    let sensor = [-12.0, -5.0];
    let pts = scan(&truth, sensor, (-1.3, 1.3), 100, true, &area, &mut rng);
    let mut f = fitter();
    assert!(f.fit(&pts, truth.to_world(sensor), &area).valid);
    // The navigation's frame jumped (a GPS step, a heading error): the dock moved in it.
    let moved = Pose2 { x: truth.x + 0.4, y: truth.y - 0.3, yaw: truth.yaw + 3f64.to_radians() };
    let pts = scan(&moved, sensor, (-1.3, 1.3), 100, true, &area, &mut rng);
    let fit = f.fit(&pts, moved.to_world(sensor), &area);
    let (e, y) = errors(&fit.pose, &moved);
    assert!(fit.valid && fit.tracked && e < 0.05 && y < 0.3, "{e:.3} m {y:.2} deg, {fit:?}");
}

#[test]
fn the_boards_alone_are_ambiguous_and_not_taken() {
    // From afar only the boards show (the 0.4 m faces are between the beams): the dock turned
    // half a turn about them fits as well, so no fit is valid.
    let truth = Pose2 { x: 0.0, y: 0.0, yaw: 0.0 };
    let area = area_about(&truth, [4.0, 0.0], 20.0);
    let mut rng = Rng(4);
    let sensor = [-30.0, 3.0];
    let pts: Vec<[f64; 3]> =
        scan(&truth, sensor, (-0.4, 0.4), 0, false, &area, &mut rng).into_iter().filter(|p| p[2] > 1.0).collect();
    let fit = fitter().fit(&pts, truth.to_world(sensor), &area);
    assert!(!fit.valid && fit.check == FitCheck::Ambiguous, "{fit:?}");
}

#[test]
fn a_dock_outside_the_area_is_not_taken() {
    let truth = Pose2 { x: 0.0, y: 0.0, yaw: 0.0 };
    // An area that ends 1.5 m into the bays: the points are within its 5 m margin, the dock's
    // centre 2.5 m outside.
    let area = Region::from_corners(&[[-30.0, -15.0], [1.5, -15.0], [1.5, 15.0], [-30.0, 15.0]]);
    let mut rng = Rng(5);
    let sensor = [-10.0, 0.0];
    let pts = scan(&truth, sensor, (-1.3, 1.3), 0, false, &area, &mut rng);
    let fit = fitter().fit(&pts, truth.to_world(sensor), &area);
    assert!(!fit.valid && fit.check == FitCheck::OutsideArea, "{fit:?}");
}

#[test]
fn bad_inputs_give_invalid_fits_and_no_panic() {
    let truth = Pose2 { x: 0.0, y: 0.0, yaw: 0.0 };
    let area = area_about(&truth, [4.0, 0.0], 20.0);
    let mut f = fitter();
    let nan = f64::NAN;
    let inf = f64::INFINITY;
    let junk = vec![[nan, 0.0, 0.0], [0.0, inf, 0.0], [1.0, 1.0, nan], [1e300, -1e300, 0.0], [3.0, 3.0, -inf]];
    let mut rng = Rng(6);
    let noise: Vec<[f64; 3]> =
        (0..2000).map(|_| [40.0 * rng.uniform() - 16.0, 40.0 * rng.uniform() - 20.0, rng.uniform()]).collect();
    let good = scan(&truth, [-12.0, 0.0], (-1.2, 1.2), 0, false, &area, &mut rng);
    for (name, pts, sensor, area) in [
        ("no points", Vec::new(), [-12.0, 0.0], area),
        ("junk", junk.clone(), [-12.0, 0.0], area),
        ("noise", noise, [-12.0, 0.0], area),
        ("no area", good.clone(), [-12.0, 0.0], Region::default()),
        ("no sensor", good.clone(), [nan, 0.0], area),
        ("a point", vec![[1.0, 1.0, 0.2]], [-12.0, 0.0], area),
    ] {
        let fit = f.fit(&pts, sensor, &area);
        assert!(!fit.valid, "{name}: {fit:?}");
        assert!(fit.pose.x.is_finite() && fit.pose.y.is_finite() && fit.pose.yaw.is_finite(), "{name}: {fit:?}");
    }
    // Junk mixed into a good scan is ignored.
    let mut mixed = good;
    mixed.extend(junk);
    let fit = f.fit(&mixed, [-12.0, 0.0], &area);
    assert!(fit.valid && errors(&fit.pose, &truth).0 < 0.05, "{fit:?}");
}
