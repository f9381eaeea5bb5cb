//! Bearings on the simulator's hydrophone data: the T of `data/calib`, its front end and int16
//! DAQ, a pinger 25 m off and 2 m deep, the boat turned to a random heading for every ping.
//! The azimuth's RMSE is held against the Cramér-Rao bound of the signal as sent (its raised-
//! cosine edges included), at 25, 30 and 35 kHz from -10 dB per-sample SNR up; at 40 kHz,
//! where the spacing is half a wavelength, the four elements make no mirror errors where the
//! line of three alone does.

use robotx_acoustic::{Beamformer, DetectorParams, Ping, PingDetector};
use robotx_calib::Calibration;
use robotx_msgs::wrap_pi;
use robotx_sim::sensors::hydrophone::{HydrophoneParams, HydrophoneSim, NoiseLevel, PingerSource};
use robotx_sim::sensors::motion::{BodyPose3, BodyState};
use std::f64::consts::{PI, TAU};

const C: f64 = 1534.0;

fn elements() -> Vec<[f64; 3]> {
    Calibration::wamv().unwrap().hydrophone_array("t_array").unwrap().elements_m.clone()
}

/// `pings` pings at `f` and per-sample SNR `snr_db`, each with the boat at a random heading:
/// (true body azimuth, the detected ping, the true elevation) for each.
fn pings(f: f64, snr_db: f64, pings: usize, seed: u64, known: bool) -> Vec<(f64, Ping, f64)> {
    let params = HydrophoneParams {
        ping_period_s: 0.1,
        noise: NoiseLevel::Snr { snr_db, reference_range_m: None },
        full_scale_pa: 5000.0,
        ..Default::default()
    };
    let el = elements();
    let mut sim = HydrophoneSim::new(params, &el, seed).unwrap();
    let pinger = PingerSource { position_m: [25.0, 0.0, -2.0], frequency_hz: f, first_ping_s: 0.03 };
    let dp = DetectorParams { frequency_hz: known.then_some(f), holdoff_s: 0.05, ..Default::default() };
    let mut det = PingDetector::new(dp, 250e3, 4).unwrap();
    let mut out = Vec::new();
    let mut found = Vec::new();
    let mut block = Vec::new();
    let mut state = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
    let mut uniform = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    // The array's centre in the body frame (the truth's origin).
    let c: [f64; 3] = std::array::from_fn(|k| el.iter().map(|e| e[k]).sum::<f64>() / el.len() as f64);
    while found.len() < pings {
        let yaw = TAU * uniform() - PI;
        let body = BodyState { pose: BodyPose3 { yaw, ..Default::default() }, ..Default::default() };
        let t = sim.block_start_s();
        let meta = sim.next_block(Some(&pinger), &body, &mut block).unwrap();
        out.clear();
        det.process(&block, meta.full_scale_pa as f64 / 32767.0, t, meta.gap_samples, &mut out).unwrap();
        // The truth at this heading: the pinger from the array's centre, in the body frame.
        let (s, co) = yaw.sin_cos();
        let centre = [co * c[0] - s * c[1], s * c[0] + co * c[1], c[2]];
        let d = [pinger.position_m[0] - centre[0], pinger.position_m[1] - centre[1], pinger.position_m[2] - centre[2]];
        let az = d[1].atan2(d[0]) - yaw;
        let elev = (-d[2]).atan2(d[0].hypot(d[1]));
        found.extend(out.iter().map(|p| (az, *p, elev)));
        assert!(t < 10_000.0, "no pings detected at {f} Hz, {snr_db} dB");
    }
    found
}

/// The Cramér-Rao bound on azimuth for the simulator's ping: `1 / (eta sum_n w_n^2 sum_m
/// (g_m - mean g)^2)` with `w` its envelope (4 ms, 0.2 ms raised-cosine edges) at 250 kS/s.
fn crb(f: f64, snr_db: f64, az: f64, el: f64) -> f64 {
    let fs = 250e3;
    let (len, rise) = (4e-3, 0.2e-3);
    let energy: f64 = (0..(len * fs) as usize)
        .map(|n| {
            let t = n as f64 / fs;
            let w = if t < rise {
                0.5 - 0.5 * (PI * t / rise).cos()
            } else if t > len - rise {
                0.5 - 0.5 * (PI * (len - t) / rise).cos()
            } else {
                1.0
            };
            w * w
        })
        .sum();
    let k = TAU * f / C;
    let e = elements();
    let g: Vec<f64> = e.iter().map(|p| k * el.cos() * (-p[0] * az.sin() + p[1] * az.cos())).collect();
    let mean = g.iter().sum::<f64>() / g.len() as f64;
    let spread: f64 = g.iter().map(|v| (v - mean).powi(2)).sum();
    let eta = 10f64.powf(snr_db / 10.0);
    (1.0 / (eta * energy * spread)).sqrt()
}

#[test]
fn bearing_rmse_is_within_115_percent_of_the_cramer_rao_bound() {
    let beam = Beamformer::new(&elements(), C).unwrap();
    let mut worst: f64 = 0.0;
    let mut failures = Vec::new();
    for f in [25e3, 30e3, 35e3] {
        for snr in [-10.0, -5.0, 0.0, 10.0] {
            let n = 400;
            let found = pings(f, snr, n, (f as u64) ^ ((snr + 50.0) as u64), true);
            let (mut se, mut crb2, mut sig2) = (0.0, 0.0, 0.0);
            for (az, p, el) in &found {
                let d = beam.direction(p).expect("a direction");
                se += wrap_pi(d.azimuth - az).powi(2);
                crb2 += crb(f, snr, *az, *el).powi(2);
                sig2 += d.sigma.powi(2);
            }
            let m = found.len() as f64;
            let (rmse, bound, sigma) = ((se / m).sqrt(), (crb2 / m).sqrt(), (sig2 / m).sqrt());
            eprintln!(
                "{:.0} kHz, {snr:+.0} dB: RMSE {:.3} deg, CRB {:.3} deg ({:.2}x), reported sigma {:.3} deg, {} pings",
                f / 1e3,
                rmse.to_degrees(),
                bound.to_degrees(),
                rmse / bound,
                sigma.to_degrees(),
                found.len()
            );
            worst = worst.max(rmse / bound);
            if rmse > 1.15 * bound {
                failures.push(format!("{f} Hz {snr} dB: RMSE {rmse} vs CRB {bound}"));
            }
            // The reported sigma is the bound at the measured SNR: within a third of the truth.
            if (sigma / bound - 1.0).abs() >= 0.35 {
                failures.push(format!("{f} Hz {snr} dB: sigma {sigma} vs CRB {bound}"));
            }
        }
    }
    eprintln!("worst ratio {worst:.3}");
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn at_40_khz_the_fourth_element_removes_the_mirror_errors() {
    let beam = Beamformer::new(&elements(), C).unwrap();
    let line = beam.subset(&[0, 1, 2]).unwrap();
    let found = pings(40e3, 0.0, 200, 40, true);
    // Errors over 30 deg among the bearings it stands by (quality 0.1 and up), and the
    // bearings it flags as ambiguous.
    let tally = |b: &Beamformer| {
        let (mut gross, mut flagged, mut gross_flagged) = (0, 0, 0);
        for (az, p, _) in &found {
            let d = b.direction(p).expect("a direction");
            let wrong = wrap_pi(d.azimuth - az).abs() > 30f64.to_radians();
            if d.quality < 0.1 {
                flagged += 1;
                gross_flagged += wrong as usize;
            } else {
                gross += wrong as usize;
            }
        }
        (gross, flagged, gross_flagged)
    };
    let (four, three) = (tally(&beam), tally(&line));
    eprintln!(
        "40 kHz, 0 dB, {} pings: (errors over 30 deg it stands by, bearings flagged, errors among those): four elements {four:?}, the line of three {three:?}",
        found.len()
    );
    assert_eq!(four.0, 0, "four elements: a mirror error not flagged");
    assert!(four.1 as f64 <= 0.2 * found.len() as f64, "four elements flag {} of {}", four.1, found.len());
    assert!(four.2 > 0, "the test shows no bearing near the bow or stern, where the stem is ambiguous");
    // The line alone cannot tell front from back: it flags most, and half of those are wrong.
    assert!(three.1 as f64 > 0.8 * found.len() as f64, "{three:?}");
    assert!(three.2 as f64 > 0.3 * found.len() as f64, "{three:?}");
}

#[test]
fn an_unknown_frequency_is_found_by_the_search_and_noise_alone_gives_no_ping() {
    let beam = Beamformer::new(&elements(), C).unwrap();
    // On the bank's grid, and 40 Hz off it (a pinger's oscillator error).
    for f in [27_500.0, 33_540.0] {
        let found = pings(f, -5.0, 40, 7, false);
        let worst_f = found.iter().map(|(_, p, _)| (p.frequency_hz - f).abs()).fold(0.0, f64::max);
        let rmse = (found
            .iter()
            .map(|(az, p, _)| wrap_pi(beam.direction(p).map_or(PI, |d| d.azimuth) - az).powi(2))
            .sum::<f64>()
            / found.len() as f64)
            .sqrt();
        eprintln!("{f} Hz unknown: frequency off by {worst_f:.1} Hz at most, RMSE {:.2} deg", rmse.to_degrees());
        assert!(worst_f < 60.0, "{worst_f}");
        assert!(rmse < 3f64.to_radians(), "{rmse}");
    }
    // Two minutes of noise at the level of a 0 dB pinger 30 m off, searching the band.
    let params = HydrophoneParams {
        noise: NoiseLevel::Snr { snr_db: 0.0, reference_range_m: Some(30.0) },
        ..Default::default()
    };
    let mut sim = HydrophoneSim::new(params, &elements(), 3).unwrap();
    let mut det = PingDetector::new(DetectorParams::default(), 250e3, 4).unwrap();
    let (mut block, mut out) = (Vec::new(), Vec::new());
    for _ in 0..1200 {
        let t = sim.block_start_s();
        let meta = sim.next_block(None, &BodyState::default(), &mut block).unwrap();
        det.process(&block, meta.full_scale_pa as f64 / 32767.0, t, meta.gap_samples, &mut out).unwrap();
    }
    assert!(out.is_empty(), "false pings: {out:?}");
}
