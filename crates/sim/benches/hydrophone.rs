//! The hydrophone model's cost: one iteration is one second of 4-channel 250 kS/s audio (ten
//! 0.1 s blocks) with a ping and its surface reflection, noise, front end and int16 output, on
//! one core. Budget: 10 ms (about 10 ns per sample and channel).

use criterion::{Criterion, criterion_group, criterion_main};
use robotx_bus::testing::pin_to_one_core;
use robotx_calib::Calibration;
use robotx_sim::sensors::hydrophone::{HydrophoneParams, HydrophoneSim, Multipath, PingerSource};
use robotx_sim::sensors::motion::{BodyPose3, BodyState};
use std::hint::black_box;

fn hydrophone(c: &mut Criterion) {
    pin_to_one_core();
    let calib = Calibration::wamv().expect("embedded calibration");
    let elements = &calib.hydrophone_array("t_array").expect("t_array").elements_m;
    // One ping per simulated second, so every iteration synthesises one.
    let params =
        HydrophoneParams { ping_period_s: 1.0, multipath: Some(Multipath { reflection: -0.9 }), ..Default::default() };
    let mut sim = HydrophoneSim::new(params, elements, 7).expect("hydrophone parameters");
    let pinger = PingerSource { position_m: [20.0, 15.0, -2.0], frequency_hz: 30e3, first_ping_s: 0.05 };
    let body = BodyState {
        pose: BodyPose3 { yaw: 0.4, ..Default::default() },
        velocity: [1.5, 0.5],
        yaw_rate: 0.05,
        attitude_rate: [0.02, 0.01, 0.03],
    };
    let mut out = Vec::new();
    c.bench_function("hydrophones_1s_4ch_250ksps", |b| {
        b.iter(|| {
            for _ in 0..10 {
                // The boat about the origin, so the pinger's range stays in the tens of metres.
                let t = sim.block_start_s() % 10.0;
                let state = BodyState { pose: body.advanced(t), ..body };
                let meta = sim.next_block(Some(&pinger), &state, &mut out).expect("block");
                black_box((&meta, &out));
            }
        })
    });
}

criterion_group!(benches, hydrophone);
criterion_main!(benches);
