//! The pinger filter on synthetic bearings: the scenarios of the peers' benchmark
//! (`shared/peers/bearing_loc_bench.py`), its estimators side by side, issue 7's targets, and
//! bad input.
//!
//! The pinger is uniform in a 40 x 40 m box centred on the origin (also the boundary). Paths:
//! `line`, a 40 m transect along y = -35 from x = -20 to 20; `circle`, one lap of radius 30 round
//! the centre. Bearings get Gaussian noise; with outliers, each is replaced by a uniform one in
//! (-pi, pi) with that probability. Observers are exact. `cargo test -p robotx-acoustic --test
//! fusion -- --nocapture` prints the tables in the peers' format.

use robotx_acoustic::fusion::least_squares::{gauss_newton, pseudo_linear, stansfield};
use robotx_acoustic::fusion::rng::Rng;
use robotx_acoustic::fusion::{BearingObs, FusionError, FusionParams, Likelihood, ParticleFilter, Rejection};
use std::f64::consts::{PI, TAU};

const HALF: f64 = 20.0;
const BOX: [[f64; 2]; 4] = [[-HALF, -HALF], [HALF, -HALF], [HALF, HALF], [-HALF, HALF]];
/// Trials per row at 5 deg: the RMSE of 300 (the peers' count) still moves by about 0.2 m with
/// the seed on a straight pass, more than the margin to the targets, so 1000 there. The 2 deg
/// rows, far from the targets, take 300.
fn trials(sigma_deg: f64) -> usize {
    if sigma_deg > 3.0 { 1000 } else { 300 }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Path {
    Line,
    Circle,
}

/// The observer positions of `bearing_loc_bench.py`'s `path_points`.
fn path(kind: Path, n: usize) -> Vec<[f64; 2]> {
    match kind {
        Path::Line => (0..n)
            .map(|i| {
                let f = if n > 1 { i as f64 / (n - 1) as f64 } else { 0.0 };
                [-HALF + 2.0 * HALF * f, -HALF - 15.0]
            })
            .collect(),
        Path::Circle => (0..n)
            .map(|i| {
                let a = TAU * i as f64 / n as f64;
                [(HALF + 10.0) * a.cos(), (HALF + 10.0) * a.sin()]
            })
            .collect(),
    }
}

fn bearings(rng: &mut Rng, obs: &[[f64; 2]], target: [f64; 2], sigma: f64, outliers: f64) -> Vec<BearingObs> {
    obs.iter()
        .map(|o| {
            let mut az = (target[1] - o[1]).atan2(target[0] - o[0]) + sigma * rng.normal();
            if rng.uniform() < outliers {
                az = rng.uniform_in(-PI, PI);
            }
            BearingObs { observer: *o, azimuth: az, sigma }
        })
        .collect()
}

/// `sqrt(trace J^-1)`, `J = sum u_perp u_perp^T / (sigma^2 r^2)`.
fn crb(obs: &[[f64; 2]], t: [f64; 2], sigma: f64) -> f64 {
    let mut j = [0.0; 3];
    for o in obs {
        let (dx, dy) = (t[0] - o[0], t[1] - o[1]);
        let r2 = dx * dx + dy * dy;
        let th = dy.atan2(dx);
        let (px, py) = (-th.sin(), th.cos());
        let iv = 1.0 / (sigma * sigma * r2);
        j[0] += iv * px * px;
        j[1] += iv * px * py;
        j[2] += iv * py * py;
    }
    let det = j[0] * j[2] - j[1] * j[1];
    ((j[0] + j[2]) / det).sqrt()
}

const NAMES: [&str; 6] = ["ple", "wls", "ml", "pf_dist", "pf_ang", "pf_rob"];

/// One row of the table: RMSE and median error per estimator, and the CRB's RMS.
struct Row {
    sigma_deg: f64,
    n: usize,
    crb: f64,
    rmse: [f64; 6],
    median: [f64; 6],
    update_us: f64,
}

impl Row {
    fn print(&self) {
        let mut s = format!("{:>4.0} {:>4} {:>7.2} ", self.sigma_deg, self.n, self.crb);
        for k in 0..6 {
            s += &format!("{:>12.2} {:>11.2} ", self.rmse[k], self.median[k]);
        }
        println!("{s} pf_us/update(rob)={:.0}", self.update_us);
    }

    fn get(&self, name: &str) -> f64 {
        self.rmse[NAMES.iter().position(|n| *n == name).unwrap_or(0)]
    }
}

fn header(kind: Path, outliers: f64, trials: usize) {
    println!("path={kind:?} box=40 m outliers={outliers} trials={trials} particles=5000");
    let cols: Vec<String> =
        NAMES.iter().map(|n| format!("{:>12} {:>11}", format!("{n}_rmse"), format!("{n}_med"))).collect();
    println!("{:>4} {:>4} {:>7} {}", "sig", "N", "crb_m", cols.join(" "));
}

fn filter(likelihood: Likelihood, eps: f64, seed: u64) -> ParticleFilter {
    let p = FusionParams { likelihood, outlier_share: eps, seed, ..FusionParams::default() };
    ParticleFilter::new(p, &BOX).unwrap()
}

/// The peers' three filters: distance (sigma_r = max(0.5, 30 m sigma)), angular, angular with
/// the 10 % outlier mixture.
fn filters(sigma: f64, seed: u64) -> [ParticleFilter; 3] {
    [
        filter(Likelihood::Distance { sigma_m: (30.0 * sigma).max(0.5) }, 0.0, seed),
        filter(Likelihood::Angular, 0.0, seed + 1),
        filter(Likelihood::Angular, 0.1, seed + 2),
    ]
}

fn run_pf(f: &mut ParticleFilter, obs: &[BearingObs]) -> [f64; 2] {
    f.reset();
    for o in obs {
        let _ = f.update(o);
    }
    f.estimate().map_or([0.0, 0.0], |e| e.position)
}

fn run(kind: Path, sigma_deg: f64, n: usize, outliers: f64) -> Row {
    let sigma = sigma_deg.to_radians();
    let mut rng = Rng::new(7 + n as u64 + (10.0 * sigma_deg) as u64 + (100.0 * outliers) as u64 * 1000);
    let mut pfs = filters(sigma, 11 + n as u64);
    let obs_at = path(kind, n);
    let trials = trials(sigma_deg);
    let mut err: Vec<Vec<f64>> = (0..6).map(|_| Vec::with_capacity(trials)).collect();
    let (mut crb2, mut pf_time) = (0.0, 0.0);
    for _ in 0..trials {
        let t = [rng.uniform_in(-HALF, HALF), rng.uniform_in(-HALF, HALF)];
        let obs = bearings(&mut rng, &obs_at, t, sigma, outliers);
        crb2 += crb(&obs_at, t, sigma).powi(2);
        let fail = [1e3, 1e3];
        let mut est = [
            pseudo_linear(&obs).unwrap_or(fail),
            stansfield(&obs, 1e-6).unwrap_or(fail),
            gauss_newton(&obs, 1e-6).map_or(fail, |e| e.position),
            [0.0; 2],
            [0.0; 2],
            [0.0; 2],
        ];
        for (k, f) in pfs.iter_mut().enumerate() {
            let start = std::time::Instant::now();
            est[3 + k] = run_pf(f, &obs);
            if k == 2 {
                pf_time += start.elapsed().as_secs_f64() / n as f64;
            }
        }
        for (k, e) in est.iter().enumerate() {
            let d = (e[0] - t[0]).hypot(e[1] - t[1]);
            err[k].push(if d.is_finite() { d } else { 1e3 });
        }
    }
    let mut rmse = [0.0; 6];
    let mut median = [0.0; 6];
    for k in 0..6 {
        rmse[k] = (err[k].iter().map(|e| e * e).sum::<f64>() / trials as f64).sqrt();
        err[k].sort_by(f64::total_cmp);
        median[k] = 0.5 * (err[k][trials / 2 - 1] + err[k][trials / 2]);
    }
    let row = Row {
        sigma_deg,
        n,
        crb: (crb2 / trials as f64).sqrt(),
        rmse,
        median,
        update_us: 1e6 * pf_time / trials as f64,
    };
    row.print();
    row
}

fn table(kind: Path, sigma_deg: f64, outliers: f64) -> Vec<Row> {
    header(kind, outliers, trials(sigma_deg));
    [3, 10, 40].iter().map(|&n| run(kind, sigma_deg, n, outliers)).collect()
}

/// Issue 7: at most 1.5 m after 10 bearings on a circle round the field.
#[test]
fn circle_10_bearings_within_1_5_m() {
    for sigma_deg in [5.0, 2.0] {
        let rows = table(Path::Circle, sigma_deg, 0.0);
        let r = rows[1].get("pf_rob");
        assert!(r <= 1.5, "circle, 10 bearings, sigma {sigma_deg} deg: PF RMSE {r:.2} m");
        // More bearings help.
        assert!(rows[2].get("pf_rob") < r);
    }
}

/// The Bayes posterior mean (the least-squares-optimal estimate) under the true model, by
/// quadrature on a 0.2 m grid over the box: uniform prior, Gaussian bearing errors.
fn posterior_mean(obs: &[BearingObs]) -> [f64; 2] {
    const STEP: f64 = 0.2;
    let cells = (2.0 * HALF / STEP) as usize;
    let (mut sw, mut sx, mut sy) = (0.0, 0.0, 0.0);
    let mut log_l = vec![0.0; cells * cells];
    let mut best = f64::NEG_INFINITY;
    for i in 0..cells {
        for j in 0..cells {
            let (x, y) = (-HALF + (i as f64 + 0.5) * STEP, -HALF + (j as f64 + 0.5) * STEP);
            let l: f64 = obs
                .iter()
                .map(|o| {
                    let e = robotx_msgs::wrap_pi((y - o.observer[1]).atan2(x - o.observer[0]) - o.azimuth);
                    -0.5 * (e / o.sigma).powi(2)
                })
                .sum();
            log_l[i * cells + j] = l;
            best = best.max(l);
        }
    }
    for i in 0..cells {
        for j in 0..cells {
            let w = (log_l[i * cells + j] - best).exp();
            sw += w;
            sx += w * (-HALF + (i as f64 + 0.5) * STEP);
            sy += w * (-HALF + (j as f64 + 0.5) * STEP);
        }
    }
    [sx / sw, sy / sw]
}

/// Issue 7: at most 3.5 m after one straight pass of 10 bearings. At 5 deg that is barely above
/// the Bayes-optimal RMSE (3.4 m), which no estimator beats on average, so the filter is also
/// held to within 3 % of the exact posterior mean's RMSE on the same trials.
#[test]
fn straight_pass_10_bearings_within_3_5_m() {
    for sigma_deg in [5.0, 2.0] {
        let rows = table(Path::Line, sigma_deg, 0.0);
        let r = rows[1].get("pf_rob");
        // The paper's distance likelihood loses to the angular one as bearings accumulate.
        assert!(rows[2].get("pf_ang") < rows[2].get("pf_dist"));
        assert!(r <= 3.5, "line, 10 bearings, sigma {sigma_deg} deg: PF RMSE {r:.2} m");
    }
    let sigma = 5f64.to_radians();
    let mut rng = Rng::new(77);
    let mut f = filter(Likelihood::Angular, 0.1, 13);
    let at = path(Path::Line, 10);
    let (mut pf2, mut bayes2) = (0.0, 0.0);
    let trials = 300;
    for _ in 0..trials {
        let t = [rng.uniform_in(-HALF, HALF), rng.uniform_in(-HALF, HALF)];
        let obs = bearings(&mut rng, &at, t, sigma, 0.0);
        let p = run_pf(&mut f, &obs);
        let b = posterior_mean(&obs);
        pf2 += (p[0] - t[0]).powi(2) + (p[1] - t[1]).powi(2);
        bayes2 += (b[0] - t[0]).powi(2) + (b[1] - t[1]).powi(2);
    }
    let (pf, bayes) = ((pf2 / trials as f64).sqrt(), (bayes2 / trials as f64).sqrt());
    println!("line, 10 bearings, 5 deg, {trials} trials: PF {pf:.2} m, Bayes posterior mean {bayes:.2} m");
    assert!(pf <= 1.03 * bayes, "PF {pf:.2} m, posterior mean {bayes:.2} m");
}

/// Issue 7: at most 2.5 m with 10 % outlier bearings, on a straight pass of 40 bearings; the
/// outlier mixture beats the paper's likelihood.
#[test]
fn straight_pass_40_bearings_with_outliers_within_2_5_m() {
    for sigma_deg in [5.0, 2.0] {
        let rows = table(Path::Line, sigma_deg, 0.1);
        let r = rows[2].get("pf_rob");
        assert!(r <= 2.5, "line, 40 bearings, 10 % outliers, sigma {sigma_deg} deg: PF RMSE {r:.2} m");
        for row in &rows[1..] {
            assert!(
                row.get("pf_rob") < row.get("pf_dist") && row.get("pf_rob") < row.get("pf_ang"),
                "outliers, {} bearings: mixture {:.2}, distance {:.2}, angular {:.2}",
                row.n,
                row.get("pf_rob"),
                row.get("pf_dist"),
                row.get("pf_ang")
            );
        }
    }
}

fn circle_obs(rng: &mut Rng, n: usize, t: [f64; 2], sigma: f64) -> Vec<BearingObs> {
    bearings(rng, &path(Path::Circle, n), t, sigma, 0.0)
}

/// The Gauss-Newton cross-check and the filter agree on a circle of 10 bearings.
#[test]
fn gauss_newton_agrees_with_the_filter_on_the_circle() {
    let mut rng = Rng::new(21);
    let mut f = filter(Likelihood::Angular, 0.1, 5);
    let mut gaps = Vec::new();
    for _ in 0..100 {
        let t = [rng.uniform_in(-HALF, HALF), rng.uniform_in(-HALF, HALF)];
        let obs = circle_obs(&mut rng, 10, t, 5f64.to_radians());
        let pf = run_pf(&mut f, &obs);
        let Ok(gn) = gauss_newton(&obs, 1e-3) else { panic!("no fix for {t:?}") };
        gaps.push((pf[0] - gn.position[0]).hypot(pf[1] - gn.position[1]));
    }
    gaps.sort_by(f64::total_cmp);
    let (median, p95, worst) = (gaps[50], gaps[95], gaps[99]);
    println!("PF vs GN on the circle, 10 bearings: median {median:.2} m, 95th {p95:.2} m, worst {worst:.2} m");
    // A few metres at worst: the filter has the boundary prior, GN does not.
    assert!(median < 0.5 && p95 < 2.0 && worst < 5.0, "median {median:.2}, 95th {p95:.2}, worst {worst:.2}");
}

/// Converged stays false after one bearing and becomes true on the circle.
#[test]
fn converged_after_enough_bearings_not_after_one() {
    let mut rng = Rng::new(3);
    let mut f = filter(Likelihood::Angular, 0.1, 9);
    let mut converged_at = Vec::new();
    for _ in 0..20 {
        let t = [rng.uniform_in(-15.0, 15.0), rng.uniform_in(-15.0, 15.0)];
        let obs = circle_obs(&mut rng, 40, t, 5f64.to_radians());
        f.reset();
        assert!(f.estimate().is_none());
        let mut first = None;
        for (i, o) in obs.iter().enumerate() {
            assert!(f.update(o).is_ok());
            let Some(e) = f.estimate() else { panic!("no estimate after a bearing") };
            if i == 0 {
                assert!(!e.converged, "converged after one bearing: {e:?}");
                assert!(e.semi_major_95_m > 5.0, "{e:?}");
            }
            if e.converged && first.is_none() {
                first = Some(i + 1);
            }
        }
        let Some(e) = f.estimate() else { panic!("no estimate") };
        assert!(e.converged, "not converged after 40 bearings: {e:?}");
        assert!((e.position[0] - t[0]).hypot(e.position[1] - t[1]) < 3.0, "{e:?} vs {t:?}");
        converged_at.push(first.unwrap_or(0));
    }
    println!("converged after {converged_at:?} bearings");
}

/// The first bearing puts every particle inside the boundary, and most near its ray, ahead of
/// the observer; the defensive share is spread over the box.
#[test]
fn first_bearing_fills_the_ray_inside_the_boundary() {
    let mut f = filter(Likelihood::Angular, 0.1, 1);
    let sigma = 2f64.to_radians();
    let o = [-30.0, -35.0];
    let az = 50f64.to_radians();
    let Ok(r) = f.update(&BearingObs { observer: o, azimuth: az, sigma }) else { panic!("refused") };
    assert!(r.initialised && f.bearings() == 1);
    let (xs, ys, ws) = f.particles();
    let (mut near, mut near_weight) = (0, 0.0);
    for ((x, y), w) in xs.iter().zip(ys).zip(ws) {
        assert!(f.boundary().contains(*x, *y), "({x}, {y}) outside");
        let e = ((y - o[1]).atan2(x - o[0]) - az).abs();
        if e < 4.0 * sigma {
            near += 1;
            near_weight += w;
        }
    }
    let n = xs.len();
    println!("first bearing: {near} of {n} particles within 4 sigma, carrying {near_weight:.3} of the weight");
    assert!(near as f64 > 0.88 * n as f64 && (near as f64) < 0.97 * n as f64, "{near}");
    assert!(near_weight > 0.95);
    // The cloud lies along the ray: its long axis is the bearing.
    let Some(e) = f.estimate() else { panic!("no estimate") };
    let [a, b, c] = e.covariance;
    let axis = 0.5 * (2.0 * b).atan2(a - c);
    assert!((axis - az).abs() < 5f64.to_radians(), "axis {} deg", axis.to_degrees());
}

/// Bad input is refused and counted; nothing panics and nothing turns NaN.
#[test]
fn bad_input_is_refused_and_counted() {
    for b in [&BOX[..2], &[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]][..], &[[0.0, 0.0], [1.0, f64::NAN], [2.0, 0.0]][..]] {
        assert!(matches!(ParticleFilter::new(FusionParams::default(), b), Err(FusionError::Boundary(_))), "{b:?}");
    }
    let bad = FusionParams { outlier_share: 1.5, ..FusionParams::default() };
    assert!(matches!(ParticleFilter::new(bad, &BOX), Err(FusionError::Param { field: "outlier_share", .. })));

    let mut f = filter(Likelihood::Angular, 0.1, 2);
    let good = BearingObs { observer: [0.0, -35.0], azimuth: PI / 2.0, sigma: 0.05 };
    for o in [
        BearingObs { azimuth: f64::NAN, ..good },
        BearingObs { observer: [f64::INFINITY, 0.0], ..good },
        BearingObs { sigma: f64::NAN, ..good },
    ] {
        assert_eq!(f.update(&o), Err(Rejection::NonFinite));
    }
    // Pointing away from the box: misses it.
    assert_eq!(f.update(&BearingObs { azimuth: -PI / 2.0, ..good }), Err(Rejection::MissesBoundary));
    assert_eq!((f.rejected(), f.bearings()), (4, 0));
    assert!(f.estimate().is_none());
    // A good one starts the cloud; a later miss is just an unlikely bearing, and a negative
    // sigma is raised to the floor.
    assert!(f.update(&good).is_ok());
    assert!(f.update(&BearingObs { azimuth: -PI / 2.0, ..good }).is_ok());
    assert!(f.update(&BearingObs { observer: [35.0, 0.0], azimuth: PI, sigma: -1.0 }).is_ok());
    assert_eq!(f.update(&BearingObs { azimuth: f64::NAN, ..good }), Err(Rejection::NonFinite));
    assert_eq!((f.rejected(), f.bearings()), (5, 3));
    let Some(e) = f.estimate() else { panic!("no estimate") };
    assert!(e.position.iter().chain(&e.covariance).all(|v| v.is_finite()), "{e:?}");
    assert!((e.position[0]).abs() < 2.0 && (e.position[1]).abs() < 2.0, "{e:?}");

    // The paper's likelihood with a tight sigma, and a bearing far from the whole cloud: the
    // weights stay finite and the cloud where it was.
    let mut d = filter(Likelihood::Distance { sigma_m: 0.05 }, 0.0, 4);
    assert!(d.update(&good).is_ok());
    assert!(d.update(&BearingObs { observer: [35.0, 0.0], azimuth: PI, sigma: 0.01 }).is_ok());
    let Some(before) = d.estimate() else { panic!("no estimate") };
    let _ = d.update(&BearingObs { observer: [35.0, 19.0], azimuth: PI, sigma: 0.01 });
    let Some(after) = d.estimate() else { panic!("no estimate") };
    assert!(after.position.iter().chain(&after.covariance).all(|v| v.is_finite()), "{after:?}");
    assert!((after.position[0] - before.position[0]).hypot(after.position[1] - before.position[1]) < 1.0);
    assert!(d.particles().2.iter().all(|w| w.is_finite() && *w >= 0.0));
}

/// Same seed and bearings, same particles; another seed, others.
#[test]
fn deterministic_for_a_seed() {
    let mut rng = Rng::new(5);
    let obs = circle_obs(&mut rng, 12, [3.0, 4.0], 0.05);
    let run = |seed| {
        let mut f = filter(Likelihood::Angular, 0.1, seed);
        for o in &obs {
            let _ = f.update(o);
        }
        f.estimate()
    };
    assert_eq!(run(1), run(1));
    assert_ne!(run(1), run(2));
}

/// The degenerate cloud does not stay degenerate: resampling keeps N_eff up as bearings come.
#[test]
fn resampling_keeps_the_cloud_alive() {
    let mut rng = Rng::new(8);
    let obs = circle_obs(&mut rng, 40, [-4.0, 7.0], 2f64.to_radians());
    let mut f = filter(Likelihood::Angular, 0.1, 3);
    for o in &obs {
        let _ = f.update(o);
    }
    let Some(e) = f.estimate() else { panic!("no estimate") };
    println!("after 40 bearings: {} resamplings, N_eff {:.0}, {e:?}", f.resamples(), e.n_eff);
    assert!(f.resamples() >= 3);
    assert!(e.n_eff > 0.3 * 5000.0, "{e:?}");
    assert!((e.position[0] + 4.0).hypot(e.position[1] - 7.0) < 1.0, "{e:?}");
}
