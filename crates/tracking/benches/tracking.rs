//! One cycle of 200 features against 200 tracks, as the node runs it: association, the tracks'
//! message, the obstacle polygons with the passage checks, then the gates. Target 200 us. Not run in CI:
//! `cargo bench -p robotx-tracking --bench tracking`.

use criterion::{Criterion, criterion_group, criterion_main};
use robotx_msgs::{Colour, ColourVote, ColourVotes, FeatureList, GateList, ObstacleList, TrackList};
use robotx_tracking::{GateFinder, GateParams, ObstacleManager, ObstacleParams, Tracker, TrackerParams};
use std::hint::black_box;

/// The field (`scenes/mod.rs`, shared with the GJK bench): 200 buoys on a jittered 5 m grid.
mod scenes;
use scenes::grid_cycle as cycle;

/// The cycle, the tracker, manager and finder warmed up over 30 cycles (tracks with histories
/// and colours), then timed over the next 64 cycles. With `renumber`, the lidar gives every
/// feature a new id every cycle: nothing is found by id, and all 200 go through the nearest
/// first search.
fn run(c: &mut Criterion, name: &str, renumber: bool) {
    let mut tracker = Tracker::new(TrackerParams::default());
    let mut obstacles = ObstacleManager::new(ObstacleParams::default());
    let mut gates = GateFinder::new(GateParams::default());
    let (mut ol, mut gl, mut tl) = (ObstacleList::default(), GateList::default(), TrackList::default());
    let cycle = |k: u64| {
        let mut l = cycle(k);
        if renumber {
            for f in l.features.as_mut_slice() {
                f.id += 1000 * (k as u32 + 1);
            }
        }
        l
    };
    for k in 0..30 {
        tracker.update(&cycle(k));
    }
    let mut votes = ColourVotes::default();
    for t in tracker.tracks().iter().take(50) {
        let colour = if t.id % 2 == 0 { Colour::Red } else { Colour::Green };
        let _ = votes.votes.push(ColourVote { feature_id: t.lidar_id, colour, confidence: 0.9, u: 0.0, v: 0.0 });
    }
    tracker.on_colours(&votes);
    let lists: Vec<FeatureList> = (30..94).map(cycle).collect();
    let mut k = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            let l = &lists[k % lists.len()];
            k += 1;
            tracker.update(black_box(l));
            tracker.to_msg(l.stamp, &mut tl);
            obstacles.update(tracker.tracks(), tracker.ended(), l.stamp, &mut ol);
            gates.update(tracker.tracks(), l.stamp, &mut gl);
            (ol.obstacles.len(), gl.gates.len())
        })
    });
    // What was timed: 200 tracks, none lost or doubled, 200 polygons, and gates.
    assert_eq!((tracker.tracks().len(), ol.obstacles.len()), (200, 200), "{name}");
    assert!(!gl.gates.is_empty(), "{name}");
}

fn bench(c: &mut Criterion) {
    run(c, "tracking_cycle_200_features", false);
    run(c, "tracking_cycle_200_features_new_lidar_ids", true);
}

criterion_group!(benches, bench);
criterion_main!(benches);
