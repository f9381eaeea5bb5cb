//! The simulated hydrophone array against the physics it claims: geometry of the delays, ping
//! timing, spreading, noise level, multipath, the front end's response, block continuity, faults.

use robotx_calib::Calibration;
use robotx_msgs::wrap_pi;
use robotx_sim::sensors::hydrophone::{
    FrontEnd, HydrophoneError, HydrophoneParams, HydrophoneSim, Multipath, NoiseLevel, PingerSource,
};
use robotx_sim::sensors::motion::{BodyPose3, BodyState};
use std::f64::consts::{PI, TAU};

fn elements() -> Vec<[f64; 3]> {
    Calibration::wamv().unwrap().hydrophone_array("t_array").unwrap().elements_m.clone()
}

/// Default parameters without noise.
fn quiet(fs: f64) -> HydrophoneParams {
    HydrophoneParams {
        sample_rate_hz: fs,
        noise: NoiseLevel::Absolute { sigma_pa: 0.0 },
        ..HydrophoneParams::default()
    }
}

/// A boat at rest, a little rolled, pitched and heaved.
fn still_body() -> BodyState {
    BodyState {
        pose: BodyPose3 { x: 5.0, y: -3.0, z: 0.05, roll: 0.03, pitch: -0.02, yaw: 0.7 },
        ..BodyState::default()
    }
}

fn element_world(body: &BodyState, dt: f64) -> Vec<[f64; 3]> {
    let iso = body.advanced(dt).world_from_body();
    elements().iter().map(|e| iso.apply(*e)).collect()
}

fn centre(body: &BodyState) -> [f64; 3] {
    let w = element_world(body, 0.0);
    let n = w.len() as f64;
    [0, 1, 2].map(|k| w.iter().map(|e| e[k]).sum::<f64>() / n)
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// A pinger `horizontal` m from the array centre at `bearing` (ENU, rad), `depth` m under the
/// surface, pinging at `f` Hz from `first` s.
fn pinger_at(body: &BodyState, bearing: f64, horizontal: f64, depth: f64, f: f64, first: f64) -> PingerSource {
    let c = centre(body);
    PingerSource {
        position_m: [c[0] + horizontal * bearing.cos(), c[1] + horizontal * bearing.sin(), -depth],
        frequency_hz: f,
        first_ping_s: first,
    }
}

/// Runs `blocks` blocks on a still body; returns the output and the input tap, concatenated.
fn run(
    sim: &mut HydrophoneSim,
    pinger: Option<&PingerSource>,
    body: &BodyState,
    blocks: usize,
) -> (Vec<i16>, Vec<f32>) {
    sim.set_input_tap(true);
    let (mut out, mut tap, mut buf) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..blocks {
        sim.next_block_at(pinger, body, 0.0, &mut buf).unwrap();
        out.extend_from_slice(&buf);
        tap.extend_from_slice(sim.input_tap());
    }
    (out, tap)
}

fn channel<T: Copy + Into<f64>>(data: &[T], m: usize, channels: usize) -> Vec<f64> {
    data.iter().skip(m).step_by(channels).map(|&v| v.into()).collect()
}

/// Hann-windowed demodulation at `f` over samples `lo..hi` (absolute indices, sample `n` at
/// `n / fs`): `X = sum w x[n] e^{-j 2 pi f n / fs}`. Returns the amplitude of the tone at `f`
/// and the phase of `X` (for `a sin(2 pi f (t - T))`, `-2 pi f T - pi / 2`).
fn demod(x: &[f64], f: f64, fs: f64, lo: usize, hi: usize) -> (f64, f64) {
    let (mut re, mut im, mut ws) = (0.0, 0.0, 0.0);
    for (n, &v) in x.iter().enumerate().take(hi).skip(lo) {
        let w = 0.5 - 0.5 * (TAU * (n - lo) as f64 / (hi - lo) as f64).cos();
        let ph = TAU * f * n as f64 / fs;
        re += w * v * ph.cos();
        im -= w * v * ph.sin();
        ws += w;
    }
    (2.0 * (re * re + im * im).sqrt() / ws, im.atan2(re))
}

fn p0(p: &HydrophoneParams) -> f64 {
    1e-6 * 10f64.powf(p.source_level_db / 20.0)
}

#[test]
fn inter_channel_hydrophone_delays_match_the_geometry_to_a_fraction_of_a_sample() {
    let body = still_body();
    let world = element_world(&body, 0.0);
    let c = HydrophoneParams::default().sound_speed_m_s;
    for fs in [250e3, 1e6] {
        let mut worst: f64 = 0.0;
        let mut i = 0;
        for bearing_deg in (0..360).step_by(30) {
            for (horizontal, depth) in [(5.0, 1.5), (20.0, 3.0), (60.0, 8.0)] {
                let f = [25e3, 32.5e3, 40e3][i % 3];
                i += 1;
                let pinger = pinger_at(&body, (bearing_deg as f64).to_radians(), horizontal, depth, f, 0.01);
                let mut sim = HydrophoneSim::new(quiet(fs), &elements(), 1).unwrap();
                let (out, _) = run(&mut sim, Some(&pinger), &body, 1);
                let r: Vec<f64> = world.iter().map(|e| dist(pinger.position_m, *e)).collect();
                // The same window on every channel, inside the ping's steady part on all.
                let t_a = 0.01 + r[1] / c;
                let (lo, hi) = (((t_a + 0.8e-3) * fs) as usize, ((t_a + 3.2e-3) * fs) as usize);
                let ch: Vec<Vec<f64>> = (0..4).map(|m| channel(&out, m, 4)).collect();
                let (_, phi1) = demod(&ch[1], f, fs, lo, hi);
                for m in [0, 2, 3] {
                    let (_, phi) = demod(&ch[m], f, fs, lo, hi);
                    let measured = -wrap_pi(phi - phi1) / (TAU * f);
                    let geometric = (r[m] - r[1]) / c;
                    let err = (measured - geometric).abs() * fs;
                    worst = worst.max(err);
                    assert!(
                        err < 0.02,
                        "fs {fs} bearing {bearing_deg} range {horizontal} depth {depth} ch {m}: \
                         {measured:e} vs {geometric:e} s ({err} samples)"
                    );
                }
            }
        }
        println!("fs {fs}: worst TDOA error {worst:.5} samples");
    }
}

#[test]
fn pings_last_4_ms_every_2_s_and_arrive_at_the_propagation_delay() {
    let fs = 250e3;
    let body = still_body();
    let params = quiet(fs);
    let pinger = pinger_at(&body, 2.0, 25.0, 2.0, 30e3, 0.3);
    let mut sim = HydrophoneSim::new(params, &elements(), 1).unwrap();
    let (out, tap) = run(&mut sim, Some(&pinger), &body, 50);
    let c = params.sound_speed_m_s;
    for (m, e) in element_world(&body, 0.0).iter().enumerate() {
        let x = channel(&tap, m, 4);
        let nonzero: Vec<usize> = (0..x.len()).filter(|&n| x[n] != 0.0).collect();
        let mut bursts: Vec<(usize, usize)> = Vec::new();
        for &n in &nonzero {
            match bursts.last_mut() {
                Some(b) if n - b.1 < 1000 => b.1 = n,
                _ => bursts.push((n, n)),
            }
        }
        assert_eq!(bursts.len(), 3, "channel {m}: {bursts:?}");
        for (k, &(first, last)) in bursts.iter().enumerate() {
            let t_a = 0.3 + 2.0 * k as f64 + dist(pinger.position_m, *e) / c;
            let want_first = (t_a * fs).floor() as usize + 1;
            let want_last = ((t_a + 4e-3) * fs).ceil() as usize - 1;
            assert!(first.abs_diff(want_first) <= 1, "ch {m} ping {k}: starts at {first}, want {want_first}");
            assert!(last.abs_diff(want_last) <= 1, "ch {m} ping {k}: ends at {last}, want {want_last}");
        }
        // The output is silent except for each ping and the front end's ringing after it.
        let y = channel(&out, m, 4);
        for (n, &v) in y.iter().enumerate() {
            if v != 0.0 {
                let inside = bursts.iter().any(|&(a, b)| n + 2 >= a && n <= b + (0.002 * fs) as usize);
                assert!(inside, "ch {m}: output {v} at sample {n} away from any ping");
            }
        }
    }
}

#[test]
fn amplitude_falls_as_one_over_range() {
    let fs = 250e3;
    let body = still_body();
    let params = quiet(fs);
    let c = params.sound_speed_m_s;
    // Along one slant direction from the array centre, at 8 and 16 m.
    let dir = [0.6, -0.7, -0.3];
    let norm = dist(dir, [0.0; 3]);
    let ctr = centre(&body);
    let mut amp_in = Vec::new();
    let mut amp_out = Vec::new();
    for range in [8.0, 16.0] {
        let q = [0, 1, 2].map(|k| ctr[k] + range * dir[k] / norm);
        let pinger = PingerSource { position_m: q, frequency_hz: 30e3, first_ping_s: 0.01 };
        let mut sim = HydrophoneSim::new(params, &elements(), 1).unwrap();
        let (out, tap) = run(&mut sim, Some(&pinger), &body, 1);
        let r1 = dist(q, element_world(&body, 0.0)[1]);
        let t_a = 0.01 + r1 / c;
        let (lo, hi) = (((t_a + 0.5e-3) * fs) as usize, ((t_a + 3.5e-3) * fs) as usize);
        let a_in = demod(&channel(&tap, 1, 4), 30e3, fs, lo, hi).0;
        assert!((a_in / (p0(&params) / r1) - 1.0).abs() < 2e-3, "range {range}: {a_in} vs p0/r");
        amp_in.push(a_in);
        amp_out.push(demod(&channel(&out, 1, 4), 30e3, fs, lo, hi).0);
    }
    // Each element's own range differs from the centre's by < 2 cm: ratio within 0.3 %.
    assert!((amp_in[1] / amp_in[0] - 0.5).abs() < 1.5e-3, "{amp_in:?}");
    assert!((amp_out[1] / amp_out[0] - 0.5).abs() < 2e-3, "{amp_out:?}");
}

/// The noise power gain of the front end over white noise: mean of |H|^2 over 0..fs/2.
fn noise_power_gain(fe: &FrontEnd, fs: f64) -> f64 {
    let n = 200_000;
    (0..n)
        .map(|i| {
            let f = (i as f64 + 0.5) / n as f64 * 0.5 * fs;
            let w = (PI * f / fs).tan();
            let (h, l) = (w / (PI * fe.highpass_hz / fs).tan(), w / (PI * fe.lowpass_hz / fs).tan());
            fe.gain.powi(2) * h.powi(4) / (1.0 + h.powi(4)) / (1.0 + l.powi(4))
        })
        .sum::<f64>()
        / n as f64
}

fn variance(x: &[f64]) -> f64 {
    let m = x.iter().sum::<f64>() / x.len() as f64;
    x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / x.len() as f64
}

#[test]
fn noise_before_the_front_end_matches_the_set_snr() {
    let fs = 250e3;
    let body = still_body();
    for (snr_db, reference) in [(-5.0, None), (10.0, None), (0.0, Some(30.0))] {
        let params = HydrophoneParams { noise: NoiseLevel::Snr { snr_db, reference_range_m: reference }, ..quiet(fs) };
        let mut sigmas = Vec::new();
        for horizontal in [40.0, 80.0] {
            // First ping at 1 s: blocks 0..10 are noise only; the ping lands in block 10.
            let pinger = pinger_at(&body, 1.0, horizontal, 2.0, 30e3, 1.0);
            let range = dist(pinger.position_m, centre(&body));
            let mut sim = HydrophoneSim::new(params, &elements(), 5).unwrap();
            let (out, tap) = run(&mut sim, Some(&pinger), &body, 11);
            let a = p0(&params) / reference.unwrap_or(range);
            let want = a * a / 2.0 / 10f64.powf(snr_db / 10.0);
            let n_quiet = 10 * sim.samples_per_block();
            let chans: Vec<Vec<f64>> = (0..4).map(|m| channel(&tap, m, 4)).collect();
            for (m, x) in chans.iter().enumerate() {
                let v = variance(&x[..n_quiet]);
                assert!((v / want - 1.0).abs() < 0.02, "snr {snr_db} ch {m}: variance {v} vs {want}");
                // After the front end: sigma^2 times the filters' noise power gain, in counts.
                let y = channel(&out, m, 4);
                let counts_per_pa = 32767.0 / params.full_scale_pa as f64;
                let want_out = want * noise_power_gain(&params.front_end, fs) * counts_per_pa.powi(2) + 1.0 / 12.0;
                let v_out = variance(&y[1000..n_quiet]);
                assert!((v_out / want_out - 1.0).abs() < 0.03, "snr {snr_db} ch {m}: output {v_out} vs {want_out}");
            }
            // Independent channels.
            for m in 1..4 {
                let cov: f64 = chans[0][..n_quiet].iter().zip(&chans[m][..n_quiet]).map(|(a, b)| a * b).sum::<f64>()
                    / n_quiet as f64;
                assert!(cov.abs() / want < 0.01, "channels 0 and {m} correlate: {}", cov / want);
            }
            // The ping's own amplitude against the noise: the difference from a twin whose
            // pinger stays silent (same seed, same noise) is the signal alone.
            let silent = PingerSource { first_ping_s: 100.0, ..pinger };
            let mut twin = HydrophoneSim::new(params, &elements(), 5).unwrap();
            let (_, twin_tap) = run(&mut twin, Some(&silent), &body, 11);
            let signal: Vec<f64> = chans[1].iter().zip(channel(&twin_tap, 1, 4)).map(|(a, b)| a - b).collect();
            let r1 = dist(pinger.position_m, element_world(&body, 0.0)[1]);
            let t_a = 1.0 + r1 / params.sound_speed_m_s;
            let (lo, hi) = ((t_a * fs) as usize + 200, ((t_a + 4e-3) * fs) as usize - 200);
            let sig = demod(&signal, 30e3, fs, lo, hi).0;
            let snr_seen = 10.0 * ((sig * sig / 2.0) / variance(&chans[1][..n_quiet])).log10();
            let snr_want = snr_db - 20.0 * (range / reference.unwrap_or(range)).log10();
            assert!((snr_seen - snr_want).abs() < 0.2, "snr {snr_db}: {snr_seen} dB seen, {snr_want} dB wanted");
            sigmas.push(sim.noise_sigma_pa());
        }
        // Held SNR: the noise follows the range; a reference range: the noise is fixed.
        let ratio = sigmas[1] / sigmas[0];
        let want_ratio = if reference.is_some() { 1.0 } else { 0.5 };
        assert!((ratio - want_ratio).abs() < 0.01, "snr {snr_db} {reference:?}: sigma ratio {ratio}");
    }
}

#[test]
fn multipath_adds_an_inverted_arrival_at_the_image_path_delay() {
    let fs = 250e3;
    let body = still_body();
    let pinger = pinger_at(&body, -0.5, 10.0, 3.0, 30e3, 0.01);
    let base = quiet(fs);
    let with = HydrophoneParams { multipath: Some(Multipath { reflection: -0.9 }), ..base };
    let (_, direct) = run(&mut HydrophoneSim::new(base, &elements(), 1).unwrap(), Some(&pinger), &body, 1);
    let (_, both) = run(&mut HydrophoneSim::new(with, &elements(), 1).unwrap(), Some(&pinger), &body, 1);
    let c = base.sound_speed_m_s;
    let [x, y, z] = pinger.position_m;
    for (m, e) in element_world(&body, 0.0).iter().enumerate() {
        let d = channel(&direct, m, 4);
        let b = channel(&both, m, 4);
        let image: Vec<f64> = b.iter().zip(&d).map(|(b, d)| b - d).collect();
        let (r, r_img) = (dist(pinger.position_m, *e), dist([x, y, -z], *e));
        let (t_dir, t_img) = (0.01 + r / c, 0.01 + r_img / c);
        assert!(t_img - t_dir > 1e-4, "the image path is longer");
        let first = image.iter().position(|v| *v != 0.0).unwrap();
        let last = image.iter().rposition(|v| *v != 0.0).unwrap();
        assert!(first.abs_diff((t_img * fs).floor() as usize + 1) <= 1, "ch {m}: image starts at {first}");
        assert!(last.abs_diff(((t_img + 4e-3) * fs).ceil() as usize - 1) <= 1, "ch {m}: image ends at {last}");
        // Amplitude 0.9 p0 / r' and phase pi - omega (r' - r) / c against the direct path.
        let (lo, hi) = (((t_img + 0.3e-3) * fs) as usize, ((t_dir + 3.7e-3) * fs) as usize);
        let (a_img, ph_img) = demod(&image, 30e3, fs, lo, hi);
        let (_, ph_dir) = demod(&d, 30e3, fs, lo, hi);
        assert!((a_img / (0.9 * p0(&base) / r_img) - 1.0).abs() < 3e-3, "ch {m}: image amplitude {a_img}");
        let want = wrap_pi(PI - TAU * 30e3 * (r_img - r) / c);
        assert!(wrap_pi(ph_img - ph_dir - want).abs() < 5e-3, "ch {m}: image phase {} vs {want}", ph_img - ph_dir);
    }
}

#[test]
fn front_end_magnitude_matches_the_butterworth_formula() {
    let body = still_body();
    for fs in [250e3, 1e6] {
        for f in [5e3, 30e3, 80e3] {
            // A long tone, so the front end reaches its steady state.
            let params = HydrophoneParams { ping_length_s: 0.05, ping_period_s: 1.0, ..quiet(fs) };
            let pinger = pinger_at(&body, 0.3, 10.0, 2.0, f, 0.01);
            let mut sim = HydrophoneSim::new(params, &elements(), 1).unwrap();
            let (out, _) = run(&mut sim, Some(&pinger), &body, 1);
            let r1 = dist(pinger.position_m, element_world(&body, 0.0)[1]);
            let t_a = 0.01 + r1 / params.sound_speed_m_s;
            let (lo, hi) = (((t_a + 0.01) * fs) as usize, ((t_a + 0.045) * fs) as usize);
            let a_out = demod(&channel(&out, 1, 4), f, fs, lo, hi).0 * params.full_scale_pa as f64 / 32767.0;
            let gain = a_out / (p0(&params) / r1);
            // The design: Butterworth sections, prewarped (the bilinear transform's frequency map).
            let w = |fc: f64| (PI * f / fs).tan() / (PI * fc / fs).tan();
            let (h, l) = (w(10e3), w(50e3));
            let digital = 2.0 * (h.powi(4) / (1.0 + h.powi(4))).sqrt() / (1.0 + l.powi(4)).sqrt();
            assert!((gain / digital - 1.0).abs() < 5e-3, "fs {fs} f {f}: gain {gain} vs {digital}");
            // The paper's analog board: the same within 0.3 dB in band at 250 kS/s, and within
            // 3 % everywhere at 1 MS/s where the warping is small.
            let (ha, la) = (f / 10e3, f / 50e3);
            let analog = 2.0 * (ha.powi(4) / (1.0 + ha.powi(4))).sqrt() / (1.0 + la.powi(4)).sqrt();
            let db = 20.0 * (gain / analog).log10();
            if fs > 500e3 {
                assert!((gain / analog - 1.0).abs() < 0.03, "fs {fs} f {f}: {gain} vs analog {analog}");
            } else if f < 50e3 {
                assert!(db.abs() < 0.3, "fs {fs} f {f}: {db} dB from the analog board");
            }
        }
    }
}

#[test]
fn a_ping_straddling_a_block_boundary_equals_the_same_ping_in_one_block() {
    let fs = 250e3;
    let body = still_body();
    let c = 1534.0;
    let probe = pinger_at(&body, 1.2, 15.0, 2.0, 35e3, 0.0);
    let r = dist(probe.position_m, centre(&body));
    // Arrival 2 ms before the 0.1 s boundary: the ping runs 2 ms into the next block.
    let pinger = PingerSource { first_ping_s: 0.1 - r / c - 2e-3, ..probe };
    let noisy = HydrophoneParams {
        noise: NoiseLevel::Snr { snr_db: 10.0, reference_range_m: Some(20.0) },
        multipath: Some(Multipath { reflection: -0.9 }),
        full_scale_pa: 100.0,
        ..HydrophoneParams::default()
    };
    let long = HydrophoneParams { block_s: 0.2, ..noisy };
    let mut one = HydrophoneSim::new(long, &elements(), 9).unwrap();
    let mut two = HydrophoneSim::new(noisy, &elements(), 9).unwrap();
    let (a, _) = run(&mut one, Some(&pinger), &body, 1);
    let (b, _) = run(&mut two, Some(&pinger), &body, 2);
    assert_eq!(a.len(), b.len());
    let mid = 4 * two.samples_per_block();
    assert!(b[mid - 1000..mid + 1000].iter().any(|&v| v.abs() > 2000), "the ping spans the boundary");
    assert!(a == b, "block partition changed the output");

    // A moving, turning, rolling boat, given its state at each block's start as a node would.
    let moving = BodyState { velocity: [1.5, -0.6], yaw_rate: 0.2, attitude_rate: [0.05, -0.03, 0.1], ..body };
    let quiet_short = HydrophoneParams { full_scale_pa: 100.0, ..quiet(fs) };
    let quiet_long = HydrophoneParams { block_s: 0.2, ..quiet_short };
    let mut one = HydrophoneSim::new(quiet_long, &elements(), 9).unwrap();
    let mut two = HydrophoneSim::new(quiet_short, &elements(), 9).unwrap();
    let (mut a, mut b, mut buf) = (Vec::new(), Vec::new(), Vec::new());
    one.next_block(Some(&pinger), &moving, &mut a).unwrap();
    for _ in 0..2 {
        let at_start = BodyState { pose: moving.advanced(two.block_start_s()), ..moving };
        let meta = two.next_block(Some(&pinger), &at_start, &mut buf).unwrap();
        assert!((meta.stamp.secs_f64() - (two.block_start_s() - 0.1)).abs() < 1e-9);
        b.extend_from_slice(&buf);
    }
    let worst = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).max().unwrap();
    assert!(b.iter().any(|&v| v.abs() > 2000) && worst <= 1, "moving boat: blocks differ by {worst} counts");
}

#[test]
fn a_moving_array_hears_the_ping_where_it_is_at_the_arrival_with_its_doppler() {
    let fs = 1e6;
    let body = BodyState { velocity: [3.0, 0.0], ..BodyState::default() };
    let pinger = PingerSource { position_m: [30.0, 0.0, -2.0], frequency_hz: 30e3, first_ping_s: 0.02 };
    let params = quiet(fs);
    let c = params.sound_speed_m_s;
    let mut sim = HydrophoneSim::new(params, &elements(), 1).unwrap();
    let (_, tap) = run(&mut sim, Some(&pinger), &body, 1);
    let range = |m: usize, t: f64| dist(pinger.position_m, element_world(&body, t)[m]);
    for m in 0..4 {
        // Arrival: t = t_e + r(t) / c, by bisection.
        let (mut lo, mut hi) = (0.02, 0.1);
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if mid - 0.02 - range(m, mid) / c > 0.0 { hi = mid } else { lo = mid }
        }
        let x = channel(&tap, m, 4);
        let first = x.iter().position(|v| *v != 0.0).unwrap();
        assert!(first.abs_diff((lo * fs).floor() as usize + 1) <= 1, "ch {m}: arrival at {first}");
        // Closing at v_r: the received frequency is f (1 + v_r / c); the phase at f drifts.
        let v_r = (range(m, lo) - range(m, lo + 1e-3)) / 1e-3;
        let (w0, w1) = (((lo + 0.5e-3) * fs) as usize, ((lo + 2.5e-3) * fs) as usize);
        let n = (1e-3 * fs) as usize;
        let (_, ph0) = demod(&x, 30e3, fs, w0, w0 + n);
        let (_, ph1) = demod(&x, 30e3, fs, w1, w1 + n);
        let shift = wrap_pi(ph1 - ph0) / (TAU * 2e-3);
        let want = 30e3 * v_r / c;
        assert!(want > 50.0 && (shift - want).abs() < 1.0, "ch {m}: Doppler {shift} Hz vs {want} Hz");
    }
}

#[test]
fn bad_parameters_and_inputs_are_refused_naming_the_field() {
    let els = elements();
    let bad = |p: HydrophoneParams, field: &str| match HydrophoneSim::new(p, &els, 1) {
        Err(HydrophoneError::Params(msg)) => assert!(msg.contains(field), "{msg} should name {field}"),
        other => panic!("{field}: {other:?}"),
    };
    let d = HydrophoneParams::default();
    bad(HydrophoneParams { sample_rate_hz: 2e6, ..d }, "hydrophones.sample_rate_hz");
    bad(HydrophoneParams { sound_speed_m_s: 343.0, ..d }, "hydrophones.sound_speed_m_s");
    bad(HydrophoneParams { ping_length_s: 0.0, ..d }, "hydrophones.ping_length_s");
    bad(HydrophoneParams { full_scale_pa: f32::INFINITY, ..d }, "hydrophones.full_scale_pa");
    bad(HydrophoneParams { noise: NoiseLevel::Absolute { sigma_pa: -1.0 }, ..d }, "hydrophones.noise.sigma_pa");
    bad(HydrophoneParams { noise: NoiseLevel::Snr { snr_db: f64::NAN, reference_range_m: None }, ..d }, "noise.snr_db");
    let fe = FrontEnd { lowpass_hz: 70e3, ..FrontEnd::default() };
    bad(HydrophoneParams { sample_rate_hz: 150e3, front_end: fe, ..d }, "hydrophones.front_end.lowpass_hz");
    assert!(matches!(HydrophoneSim::new(d, &[], 1), Err(HydrophoneError::Elements(_))));
    assert!(matches!(HydrophoneSim::new(d, &[[0.0, f64::NAN, 0.0]], 1), Err(HydrophoneError::Elements(_))));

    let mut sim = HydrophoneSim::new(d, &els, 1).unwrap();
    let body = still_body();
    let mut out = Vec::new();
    let pinger = |position_m, frequency_hz| PingerSource { position_m, frequency_hz, first_ping_s: 0.0 };
    for (p, field) in [
        (pinger([10.0, 0.0, 2.0], 30e3), "position_m[2]"),
        (pinger([f64::NAN, 0.0, -2.0], 30e3), "position_m[0]"),
        (pinger([10.0, 0.0, -2.0], 125e3), "frequency_hz"),
    ] {
        match sim.next_block(Some(&p), &body, &mut out) {
            Err(HydrophoneError::Pinger(msg)) => assert!(msg.contains(field), "{msg}"),
            other => panic!("{field}: {other:?}"),
        }
    }
    let nan_body = BodyState { yaw_rate: f64::NAN, ..body };
    assert!(matches!(sim.next_block(None, &nan_body, &mut out), Err(HydrophoneError::Body(_))));
    assert!(matches!(sim.set_noise_gain(-1.0), Err(HydrophoneError::Fault(_))));
    assert_eq!(sim.block_start_s(), 0.0, "a refused call produces nothing");
}

#[test]
fn same_seed_same_blocks_other_seed_other_noise() {
    let body = still_body();
    let pinger = pinger_at(&body, 0.4, 12.0, 2.0, 27e3, 0.05);
    let mut runs = Vec::new();
    for seed in [3, 3, 4] {
        let mut sim = HydrophoneSim::new(HydrophoneParams::default(), &elements(), seed).unwrap();
        runs.push(run(&mut sim, Some(&pinger), &body, 3).0);
    }
    assert!(runs[0] == runs[1]);
    assert!(runs[0] != runs[2]);
    assert!(runs[0].iter().zip(&runs[2]).filter(|(a, b)| a != b).count() > runs[0].len() / 2);
}

#[test]
fn dropouts_advance_time_and_noise_bursts_scale_the_noise() {
    let body = still_body();
    let pinger = pinger_at(&body, 2.5, 20.0, 2.0, 30e3, 0.25);
    let (mut a, mut b) = (Vec::new(), Vec::new());
    let mut dropped = HydrophoneSim::new(quiet(250e3), &elements(), 1).unwrap();
    let mut steady = HydrophoneSim::new(quiet(250e3), &elements(), 1).unwrap();
    dropped.next_block(Some(&pinger), &body, &mut a).unwrap();
    assert_eq!(dropped.skip_block(), 25_000);
    assert!((dropped.block_start_s() - 0.2).abs() < 1e-12);
    let meta = dropped.next_block(Some(&pinger), &body, &mut a).unwrap();
    assert_eq!((meta.seq, meta.gap_samples, meta.stamp.0, meta.samples_per_channel), (2, 25_000, 200_000_000, 25_000));
    for _ in 0..3 {
        steady.next_block(Some(&pinger), &body, &mut b).unwrap();
    }
    assert!(a.iter().any(|&v| v != 0) && a == b, "the ping after a dropout is where it would have been");
    let meta = dropped.next_block(None, &body, &mut a).unwrap();
    assert_eq!((meta.seq, meta.gap_samples, meta.channels), (3, 0, 4));

    let params = HydrophoneParams { noise: NoiseLevel::Absolute { sigma_pa: 2.0 }, ..HydrophoneParams::default() };
    let mut sim = HydrophoneSim::new(params, &elements(), 1).unwrap();
    let mut loud = HydrophoneSim::new(params, &elements(), 1).unwrap();
    sim.set_input_tap(true);
    loud.set_input_tap(true);
    loud.set_noise_gain(3.0).unwrap();
    let mut out = Vec::new();
    sim.next_block(None, &body, &mut out).unwrap();
    loud.next_block(None, &body, &mut out).unwrap();
    let (x, y) = (sim.input_tap(), loud.input_tap());
    let v = variance(&x.iter().map(|&v| v as f64).collect::<Vec<_>>());
    assert!((v / 4.0 - 1.0).abs() < 0.02, "sigma 2 Pa: variance {v}");
    assert!(x.iter().zip(y).all(|(a, b)| (3.0 * a - b).abs() <= 1e-5 * b.abs().max(1.0)), "a burst scales the noise");
    assert_eq!(loud.noise_sigma_pa(), 6.0);
    loud.set_noise_gain(1.0).unwrap();
    sim.next_block(None, &body, &mut out).unwrap();
    loud.next_block(None, &body, &mut out).unwrap();
    assert!(sim.input_tap() == loud.input_tap(), "the burst over, the noise is as before");
}

#[test]
fn loud_pings_saturate_and_are_counted() {
    let body = still_body();
    let params = HydrophoneParams { full_scale_pa: 20.0, ..quiet(250e3) };
    let pinger = pinger_at(&body, 0.0, 5.0, 1.0, 30e3, 0.01);
    let mut sim = HydrophoneSim::new(params, &elements(), 1).unwrap();
    let (out, _) = run(&mut sim, Some(&pinger), &body, 1);
    let at_rail = out.iter().filter(|v| v.abs() == 32767).count() as u64;
    assert!(at_rail > 100 && sim.clipped_samples() >= at_rail / 2 && sim.clipped_samples() <= at_rail);
    assert!(out.iter().all(|&v| v >= -32767));
}
