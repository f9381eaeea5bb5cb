//! Physics-only stepping: the WAM-V among the robotx2014 course's moored buoys (42 floating
//! bodies) in gusty wind and current, one core, no sensors. One iteration is one 10 ms step;
//! real-time factor = 10 ms / time per step.

use criterion::{Criterion, criterion_group, criterion_main};
use robotx_bus::testing::pin_to_one_core;
use robotx_sim::{Course, Environment, SimWorld, Wind};
use std::hint::black_box;

fn physics(c: &mut Criterion) {
    pin_to_one_core();
    let course = Course::robotx2014().expect("embedded course");
    let env = Environment {
        wind: Wind { mean_speed_m_s: 5.0, toward_rad: 0.7, gust_sigma_m_s: 1.5, gust_tau_s: 2.0 },
        current_m_s: [0.2, -0.1],
        seed: 7,
    };
    let mut world = SimWorld::robotx(&course, env).expect("world");
    let moored = world.objects().iter().filter(|o| o.drag.is_some()).count();
    println!("robotx2014: {moored} moored bodies, {} objects", world.objects().len());
    let mut k = 0u64;
    c.bench_function("step_10ms_robotx2014_moored_buoys", |b| {
        b.iter(|| {
            k += 1;
            // A slow weave, so the boat moves among the objects and contacts are looked up.
            let turn = ((k / 500) % 2) as f64 * 0.6;
            world.boat_mut().set_command(0.8, 0.8 - turn);
            world.step();
            black_box(world.boat().pose())
        })
    });
}

criterion_group!(benches, physics);
criterion_main!(benches);
