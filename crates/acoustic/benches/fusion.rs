//! The pinger filter's cost per bearing with 5000 particles (issue 7: at most 100 us), and the
//! Gauss-Newton cross-check on 10 bearings. (Not run in CI: `cargo bench -p robotx-acoustic`.)

use criterion::{Criterion, criterion_group, criterion_main};
use robotx_acoustic::fusion::least_squares::gauss_newton;
use robotx_acoustic::fusion::{BearingObs, FusionParams, Likelihood, ParticleFilter};
use std::f64::consts::TAU;
use std::hint::black_box;

const BOX: [[f64; 2]; 4] = [[-20.0, -20.0], [20.0, -20.0], [20.0, 20.0], [-20.0, 20.0]];
const PINGER: [f64; 2] = [6.0, -3.0];
const SIGMA: f64 = 0.0873; // 5 deg

/// Exact bearings to the pinger from `n` points on a lap of radius 30 (as in the tests, but
/// noise-free so every run does the same work).
fn lap(n: usize) -> Vec<BearingObs> {
    (0..n)
        .map(|i| {
            let a = TAU * i as f64 / n as f64;
            let o = [30.0 * a.cos(), 30.0 * a.sin()];
            BearingObs { observer: o, azimuth: (PINGER[1] - o[1]).atan2(PINGER[0] - o[0]), sigma: SIGMA }
        })
        .collect()
}

fn warmed(likelihood: Likelihood, obs: &[BearingObs], resample_share: f64) -> Option<ParticleFilter> {
    let params = FusionParams { likelihood, resample_share, ..FusionParams::default() };
    let mut f = ParticleFilter::new(params, &BOX).ok()?;
    for o in &obs[..2] {
        f.update(o).ok()?;
    }
    Some(f)
}

fn bench(c: &mut Criterion) {
    let obs = lap(40);
    let angular = Likelihood::Angular;
    let distance = Likelihood::Distance { sigma_m: 2.6 };
    // Resampling at N_eff < N/2 (the default; on these exact bearings about one in 250 does),
    // and at every bearing (the worst case: reweighting, resampling and roughening).
    for (name, lik, share) in [
        ("angular", angular, 0.5),
        ("distance", distance, 0.5),
        ("angular_resampling_every_time", angular, 1.0),
        ("distance_resampling_every_time", distance, 1.0),
    ] {
        let Some(mut f) = warmed(lik, &obs, share) else { return };
        // The lap's bearings in turn, on one filter: the work per bearing does not depend on
        // the weights (the loops have no data-dependent branch), only on whether it resamples.
        c.bench_function(&format!("pf_update_5000_{name}"), |b| {
            let mut k = 2;
            b.iter(|| {
                k = (k + 1) % obs.len();
                black_box(f.update(black_box(&obs[k])))
            })
        });
        eprintln!("{name}: {} bearings fused, {} resamplings", f.bearings(), f.resamples());
    }
    let Ok(mut f) = ParticleFilter::new(FusionParams::default(), &BOX) else { return };
    c.bench_function("pf_first_bearing_5000", |b| {
        b.iter(|| {
            f.reset();
            black_box(f.update(black_box(&obs[0])))
        })
    });
    let Some(f) = warmed(angular, &obs, 0.5) else { return };
    c.bench_function("pf_estimate_5000", |b| b.iter(|| black_box(f.estimate())));
    let ten = lap(10);
    c.bench_function("gauss_newton_10", |b| b.iter(|| black_box(gauss_newton(black_box(&ten), 1e-3))));
}

criterion_group!(benches, bench);
criterion_main!(benches);
