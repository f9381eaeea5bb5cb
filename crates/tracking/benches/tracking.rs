//! One cycle of 200 features against 200 tracks: association, then the obstacle polygons with
//! the passage checks, then the gates. Target 200 us. Not run in CI:
//! `cargo bench -p robotx-tracking --bench tracking`.

use criterion::{Criterion, criterion_group, criterion_main};
use robotx_msgs::{Colour, ColourVote, ColourVotes, Feature, FeatureList, GateList, ObstacleList, Point2, Stamp};
use robotx_tracking::{GateFinder, GateParams, ObstacleManager, ObstacleParams, Tracker, TrackerParams};
use std::hint::black_box;

/// 200 buoys on a jittered 5 m grid (an obstacle field and its neighbours), drifting, cycle `k`.
fn cycle(k: u64) -> FeatureList {
    let mut l = FeatureList { stamp: Stamp((k as i64) * 100_000_000), ..Default::default() };
    for i in 0..200u32 {
        let (gx, gy) = ((i % 20) as f64 * 5.0, (i / 20) as f64 * 5.0);
        let j = ((i as u64 * 7919 + k * 104_729) % 1000) as f64 / 1000.0 - 0.5;
        let drift = 0.3 * ((k as f64) * 0.01 + i as f64).sin();
        let f = Feature {
            id: i + 1,
            position: Point2 { x: gx + drift + 0.1 * j, y: gy + 0.1 * j },
            extent: [0.6, 0.6, 1.1],
            ..Default::default()
        };
        let _ = l.features.push(f);
    }
    l
}

fn bench(c: &mut Criterion) {
    let mut tracker = Tracker::new(TrackerParams::default());
    let mut obstacles = ObstacleManager::new(ObstacleParams::default());
    let mut gates = GateFinder::new(GateParams::default());
    let (mut ol, mut gl) = (ObstacleList::default(), GateList::default());
    // Warm up: tracks with histories and colours.
    for k in 0..30 {
        tracker.update(&cycle(k));
    }
    let mut votes = ColourVotes::default();
    for i in 0..50u32 {
        let colour = if i % 2 == 0 { Colour::Red } else { Colour::Green };
        let _ = votes.votes.push(ColourVote { feature_id: i + 1, colour, confidence: 0.9, u: 0.0, v: 0.0 });
    }
    tracker.on_colours(&votes);
    let lists: Vec<FeatureList> = (30..94).map(cycle).collect();
    let mut k = 0;
    eprintln!("{} tracks", tracker.tracks().len());
    c.bench_function("tracking_cycle_200_features", |b| {
        b.iter(|| {
            let l = &lists[k % lists.len()];
            k += 1;
            tracker.update(black_box(l));
            obstacles.update(tracker.tracks(), tracker.ended(), l.stamp, &mut ol);
            gates.update(tracker.tracks(), l.stamp, &mut gl);
            (ol.obstacles.len(), gl.gates.len())
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
