//! One ping's bearing (the snapshot's delay-and-sum scan, refinement and quality), and the
//! detector over one 0.1 s block of four channels at 250 kS/s, at a known frequency and
//! searching 25-40 kHz. Not run in CI: `cargo bench -p robotx-acoustic --bench bearing`.

use criterion::{Criterion, criterion_group, criterion_main};
use robotx_acoustic::{Beamformer, DetectorParams, PingDetector};
use robotx_calib::Calibration;
use robotx_sim::sensors::hydrophone::{HydrophoneParams, HydrophoneSim, NoiseLevel, PingerSource};
use robotx_sim::sensors::motion::{BodyPose3, BodyState};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let Ok(calib) = Calibration::wamv() else { return };
    let Ok(array) = calib.hydrophone_array("t_array") else { return };
    let params = HydrophoneParams {
        ping_period_s: 0.1,
        noise: NoiseLevel::Snr { snr_db: 0.0, reference_range_m: None },
        ..Default::default()
    };
    let Ok(mut sim) = HydrophoneSim::new(params, &array.elements_m, 1) else { return };
    let pinger = PingerSource { position_m: [20.0, 12.0, -2.0], frequency_hz: 30e3, first_ping_s: 0.03 };
    let body = BodyState { pose: BodyPose3 { yaw: 0.3, ..Default::default() }, ..Default::default() };
    let mut blocks = Vec::new();
    for _ in 0..4 {
        let mut b = Vec::new();
        let t = sim.block_start_s();
        let Ok(meta) = sim.next_block(Some(&pinger), &body, &mut b) else { return };
        blocks.push((t, meta.full_scale_pa as f64 / 32767.0, b));
    }
    let Ok(beam) = Beamformer::new(&array.elements_m, 1534.0) else { return };
    let known = DetectorParams { frequency_hz: Some(30e3), holdoff_s: 0.05, ..Default::default() };
    let Ok(mut det) = PingDetector::new(known.clone(), 250e3, 4) else { return };
    let mut pings = Vec::new();
    for (t, s, b) in &blocks {
        let _ = det.process(b, *s, *t, 0, &mut pings);
    }
    let Some(ping) = pings.first().copied() else { return };
    eprintln!("{} pings; the first: {:?}", pings.len(), beam.direction(&ping));
    c.bench_function("bearing_of_one_ping", |b| b.iter(|| beam.direction(black_box(&ping))));
    for (name, p) in
        [("known_30khz", known), ("search_25_40khz", DetectorParams { holdoff_s: 0.05, ..Default::default() })]
    {
        let Ok(mut det) = PingDetector::new(p, 250e3, 4) else { return };
        let mut k = 0usize;
        let mut t = 0.0;
        c.bench_function(&format!("detector_block_0.1s_4ch_{name}"), |bch| {
            bch.iter(|| {
                let (_, s, blk) = &blocks[k % blocks.len()];
                k += 1;
                pings.clear();
                let _ = det.process(black_box(blk), *s, t, 0, &mut pings);
                t += 0.1;
                pings.len()
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
