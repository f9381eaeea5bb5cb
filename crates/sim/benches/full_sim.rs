//! The whole simulator with every sensor at its nominal rate (lidar 10 Hz, camera 10 Hz, GPS
//! compass 20 Hz, hydrophones continuous at 250 kS/s) under LockStep, the boat driven around the
//! course. One iteration is 10 s of simulated time; real-time factor = 10 s / time per iteration.
//! Target: at least 10x on 2 cores (the camera renders on two threads).

use criterion::{Criterion, criterion_group, criterion_main};
use robotx_bus::LockStep;
use robotx_calib::Calibration;
use robotx_msgs::topic;
use robotx_sim::sensors::config::SensorConfig;
use robotx_sim::{Course, Environment, Helmsman, SimNode, Wind};
use std::cell::Cell;
use std::rc::Rc;
use std::time::Duration;

fn full_sim(c: &mut Criterion) {
    let course = Course::robotx2014().expect("embedded course");
    let calib = Calibration::wamv().expect("calibration");
    let env = Environment {
        wind: Wind { mean_speed_m_s: 3.0, toward_rad: 0.6, gust_sigma_m_s: 0.9, gust_tau_s: 2.0 },
        current_m_s: [0.0, 0.0],
        seed: 1,
    };
    let config = SensorConfig::robotx().expect("sensor config");
    let (sim, _) = SimNode::with_sensors(&course, env, config, &calib, 1).expect("simulator");
    let mut ls = LockStep::new();
    // A slow weave, so the scene changes under the sensors.
    ls.add(Helmsman::new(|t| {
        let turn = if ((t / 8.0) as u64).is_multiple_of(2) { 0.35 } else { -0.35 };
        Some((0.8 + turn, 0.8 - turn))
    }))
    .expect("weave");
    ls.add(robotx_drivers::estop::EStopChain::new(robotx_drivers::estop::ChainParams::default())).expect("chain");
    ls.add(sim).expect("sim");
    let counts = Rc::new([Cell::new(0u64), Cell::new(0), Cell::new(0), Cell::new(0)]);
    let k = counts.clone();
    ls.tap_slice::<topic::LidarScan>(move |_, _, _| k[0].set(k[0].get() + 1)).expect("tap");
    let k = counts.clone();
    ls.tap_slice::<topic::CameraFrame>(move |_, _, _| k[1].set(k[1].get() + 1)).expect("tap");
    let k = counts.clone();
    ls.tap_slice::<topic::Hydrophones>(move |_, m, _| k[2].set(k[2].get() + m.samples_per_channel as u64))
        .expect("tap");
    let k = counts.clone();
    ls.tap::<topic::Fix>(move |_, _| k[3].set(k[3].get() + 1)).expect("tap");
    ls.run_for(Duration::from_secs(10));
    println!(
        "first 10 s: {} lidar turns, {} camera frames, {} hydrophone samples per channel, {} fixes",
        counts[0].get(),
        counts[1].get(),
        counts[2].get(),
        counts[3].get()
    );
    let mut g = c.benchmark_group("full_sim");
    g.sample_size(10);
    g.bench_function("robotx2014_all_sensors_10s", |b| b.iter(|| ls.run_for(Duration::from_secs(10))));
    g.finish();
}

criterion_group!(benches, full_sim);
criterion_main!(benches);
