//! After construction, fusing bearings allocates nothing: counted by a global allocator.

use robotx_acoustic::fusion::{BearingObs, FusionParams, Likelihood, ParticleFilter};
use robotx_bus::testing::CountingAlloc;

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc::new();

#[test]
fn no_allocation_per_bearing_after_construction() {
    // An L-shaped boundary (six edges, two ray pieces possible) and a lap of bearings.
    let boundary = [[-20.0, -20.0], [20.0, -20.0], [20.0, 0.0], [0.0, 0.0], [0.0, 20.0], [-20.0, 20.0]];
    let pinger = [-8.0, 9.0];
    let obs: Vec<BearingObs> = (0..60)
        .map(|i| {
            let a = i as f64 * 0.2;
            let o = [30.0 * a.cos(), 30.0 * a.sin()];
            let az = (pinger[1] - o[1]).atan2(pinger[0] - o[0]) + 0.03 * (i as f64 * 1.7).sin();
            BearingObs { observer: o, azimuth: az, sigma: 0.05 }
        })
        .collect();
    for likelihood in [Likelihood::Angular, Likelihood::Distance { sigma_m: 1.5 }] {
        let Ok(mut f) = ParticleFilter::new(FusionParams { likelihood, ..FusionParams::default() }, &boundary) else {
            panic!("filter")
        };
        let before = GLOBAL.allocations();
        for o in &obs {
            let _ = f.update(o);
        }
        let _ = f.update(&BearingObs { azimuth: f64::NAN, ..obs[0] });
        f.reset();
        for o in &obs {
            let _ = f.update(o);
        }
        let e = f.estimate();
        let after = GLOBAL.allocations();
        assert!(f.resamples() > 0);
        let Some(e) = e else { panic!("no estimate") };
        assert!((e.position[0] - pinger[0]).hypot(e.position[1] - pinger[1]) < 2.0, "{likelihood:?}: {e:?}");
        assert_eq!(after - before, 0, "{likelihood:?}: allocations in 121 bearings");
    }
}
