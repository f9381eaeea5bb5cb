//! The pinger's position from bearings measured on the simulator's hydrophone data, as in the
//! peers' bearing-fusion benchmark (`shared/peers/bearing_loc_bench.py`): the pinger anywhere
//! in a 40 x 40 m field, 2 m deep, at a random frequency of the RobotX band; the boat stops at
//! each of 10 points of its path, hears one ping (the simulator's noise: 0 dB per-sample SNR
//! at 30 m, falling with range) and turns it into a bearing with the compass's 0.3 deg error.
//! Paths: a circle of radius 30 m around the field; one straight pass 15 m south of it; the
//! same pass with a tenth of the bearings replaced by uniform ones (multipath ghosts).

use robotx_acoustic::fusion::{BearingObs, FusionParams, ParticleFilter, gauss_newton};
use robotx_acoustic::{Beamformer, DetectorParams, PingDetector};
use robotx_calib::Calibration;
use robotx_sim::sensors::hydrophone::{HydrophoneParams, HydrophoneSim, PingerSource};
use robotx_sim::sensors::motion::{BodyPose3, BodyState};
use std::f64::consts::{PI, TAU};

/// xorshift, uniform in [0, 1).
struct Rng(u64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    fn normal(&mut self) -> f64 {
        let u = self.uniform().max(1e-300);
        (-2.0 * u.ln()).sqrt() * (TAU * self.uniform()).cos()
    }
}

#[derive(Clone, Copy)]
enum Path {
    Circle,
    Line,
}

fn stops(path: Path, n: usize) -> Vec<[f64; 2]> {
    match path {
        Path::Circle => (0..n)
            .map(|i| {
                let a = TAU * i as f64 / n as f64;
                [30.0 * a.cos(), 30.0 * a.sin()]
            })
            .collect(),
        Path::Line => (0..n).map(|i| [-20.0 + 40.0 * i as f64 / (n - 1) as f64, -35.0]).collect(),
    }
}

/// RMSE of the filter (and of the Gauss-Newton fix) over `trials` pingers, and the bearings
/// left out for their quality.
fn run(path: Path, n: usize, outliers: f64, trials: usize, seed: u64) -> (f64, f64, usize) {
    let calib = Calibration::wamv().unwrap();
    let el = calib.hydrophone_array("t_array").unwrap().elements_m.clone();
    let beam = Beamformer::new(&el, 1534.0).unwrap();
    let field = [[-20.0, -20.0], [20.0, -20.0], [20.0, 20.0], [-20.0, 20.0]];
    let mut rng = Rng(seed | 1);
    let (mut se, mut se_gn, mut dropped) = (0.0, 0.0, 0);
    for trial in 0..trials {
        let p = [rng.uniform() * 40.0 - 20.0, rng.uniform() * 40.0 - 20.0];
        let f = 25e3 + 500.0 * (rng.uniform() * 30.0).floor();
        let pinger = PingerSource { position_m: [p[0], p[1], -2.0], frequency_hz: f, first_ping_s: 0.02 };
        let params = HydrophoneParams { ping_period_s: 0.1, ..Default::default() };
        let mut sim = HydrophoneSim::new(params, &el, seed ^ trial as u64).unwrap();
        let dp = DetectorParams { frequency_hz: Some(f), holdoff_s: 0.05, ..Default::default() };
        let mut det = PingDetector::new(dp, 250e3, 4).unwrap();
        let mut pf =
            ParticleFilter::new(FusionParams { seed: seed ^ (trial as u64) << 8, ..Default::default() }, &field)
                .unwrap();
        let mut obs = Vec::new();
        let (mut block, mut pings) = (Vec::new(), Vec::new());
        for o in stops(path, n) {
            let yaw = TAU * rng.uniform() - PI;
            let body =
                BodyState { pose: BodyPose3 { x: o[0], y: o[1], yaw, ..Default::default() }, ..Default::default() };
            pings.clear();
            while pings.is_empty() {
                let t = sim.block_start_s();
                let meta = sim.next_block(Some(&pinger), &body, &mut block).unwrap();
                det.process(&block, meta.full_scale_pa as f64 / 32767.0, t, meta.gap_samples, &mut pings).unwrap();
            }
            let Some(d) = beam.direction(&pings[0]) else { continue };
            if d.quality < 0.1 {
                dropped += 1;
                continue;
            }
            let heading_err = 0.3f64.to_radians() * rng.normal();
            let mut azimuth = yaw + heading_err + d.azimuth;
            if rng.uniform() < outliers {
                azimuth = TAU * rng.uniform() - PI;
            }
            let b = BearingObs { observer: o, azimuth, sigma: d.sigma.hypot(0.3f64.to_radians()) };
            let _ = pf.update(&b);
            obs.push(b);
        }
        let est = pf.estimate().expect("an estimate");
        se += (est.position[0] - p[0]).powi(2) + (est.position[1] - p[1]).powi(2);
        let gn = gauss_newton(&obs, 1f64.to_radians()).map_or(est.position, |g| g.position);
        se_gn += (gn[0] - p[0]).powi(2) + (gn[1] - p[1]).powi(2);
    }
    ((se / trials as f64).sqrt(), (se_gn / trials as f64).sqrt(), dropped)
}

#[test]
fn ten_bearings_on_a_circle_locate_the_pinger_within_1_5_m() {
    let (rmse, gn, dropped) = run(Path::Circle, 10, 0.0, 60, 11);
    eprintln!("circle, 10 bearings: RMSE {rmse:.2} m (Gauss-Newton {gn:.2} m), {dropped} bearings left out");
    assert!(rmse <= 1.5, "{rmse}");
}

#[test]
fn one_straight_pass_locates_the_pinger_within_3_5_m() {
    let (rmse, gn, dropped) = run(Path::Line, 10, 0.0, 60, 12);
    eprintln!("straight pass, 10 bearings: RMSE {rmse:.2} m (Gauss-Newton {gn:.2} m), {dropped} bearings left out");
    assert!(rmse <= 3.5, "{rmse}");
}

#[test]
fn a_tenth_of_outlier_bearings_leaves_the_pinger_within_2_5_m() {
    let (rmse, gn, dropped) = run(Path::Line, 10, 0.1, 60, 13);
    eprintln!(
        "straight pass, 10 bearings, 10 % outliers: RMSE {rmse:.2} m (Gauss-Newton {gn:.2} m), {dropped} left out"
    );
    assert!(rmse <= 2.5, "{rmse}");
}
