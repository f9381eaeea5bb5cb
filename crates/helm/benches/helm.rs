//! One helm tick with N obstacles: the obstacle list reconciled, every function built (the
//! waypoint's and N avoidance behaviors'), summed, vetoed and solved on 360 x 21, and the
//! inner loop; `50_routed` also searches a route round a buoy on the line every tick. Targets: 2 ms at 50 obstacles, 8 ms at 200. Not run in CI:
//! `cargo bench -p robotx-helm --bench helm`.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use robotx_helm::{BoatState, Helm, HelmConfig};
use robotx_msgs::{HelmCommand, HelmGoal, HelmMode, Obstacle, ObstacleList, Point2, Stamp};
use std::hint::black_box;

/// `n` buoys' 16-gons (1.3 m buffered radius) scattered within 6-38 m of the boat, all
/// relevant, leaving a 10 m lane east open (so the tick ends in a choice, not a stop); with
/// `blocked`, one more buoy sits in the lane 20 m ahead, so a route is searched every tick.
fn field(n: usize, blocked: bool) -> ObstacleList {
    let mut l = ObstacleList::default();
    let mut seed = 7u64;
    let mut uniform = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    while l.obstacles.len() < n {
        let (r, a) = (6.0 + 32.0 * uniform(), std::f64::consts::TAU * uniform());
        let c = [r * a.cos(), r * a.sin()];
        if c[0] > 0.0 && c[1].abs() < 5.0 {
            continue;
        }
        let mut o = Obstacle { id: l.obstacles.len() as u32 + 1, buffer_m: 1.0, ..Default::default() };
        for k in 0..16 {
            let t = (k as f64 + 0.5) * std::f64::consts::TAU / 16.0;
            let _ = o.polygon.push(Point2 { x: c[0] + 1.3 * t.cos(), y: c[1] + 1.3 * t.sin() });
        }
        let _ = l.obstacles.push(o);
    }
    if blocked {
        let mut o = Obstacle { id: 10_000, buffer_m: 1.0, ..Default::default() };
        for k in 0..16 {
            let t = (k as f64 + 0.5) * std::f64::consts::TAU / 16.0;
            let _ = o.polygon.push(Point2 { x: 20.0 + 1.3 * t.cos(), y: 1.3 * t.sin() });
        }
        let _ = l.obstacles.push(o);
    }
    l
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("helm_tick");
    for (n, blocked) in [(50usize, false), (200, false), (50, true)] {
        let list = field(n, blocked);
        let name = if blocked { format!("{n}_routed") } else { n.to_string() };
        let mut helm = Helm::new(HelmConfig::default()).expect("default domain");
        let boat = BoatState { position: [0.0, 0.0], yaw: 0.0, velocity: [1.4, 0.0], ..Default::default() };
        let mut cmd = HelmCommand { seq: 1, goal: HelmGoal::Waypoints, avoid: true, ..Default::default() };
        let _ = cmd.waypoints.push(Point2 { x: 200.0, y: 0.0 });
        helm.on_command(&cmd, Stamp::ZERO, Some(&boat));
        let mut t = 0i64;
        group.bench_with_input(BenchmarkId::from_parameter(&name), &n, |b, _| {
            b.iter(|| {
                t += 100_000_000;
                let now = Stamp(t);
                let boat = BoatState { stamp: now, ..boat };
                helm.on_command(&cmd, now, Some(&boat));
                helm.on_obstacles(black_box(&list), now);
                let out = helm.tick(now, Some(&boat));
                (out.decision.heading, out.thrust.left)
            })
        });
        // What was timed: autonomy with every obstacle's behavior active.
        let now = Stamp(t + 100_000_000);
        let boat = BoatState { stamp: now, ..boat };
        helm.on_command(&cmd, now, Some(&boat));
        helm.on_obstacles(&list, now);
        let out = helm.tick(now, Some(&boat));
        assert_eq!(out.decision.mode, HelmMode::Autonomy, "{}", out.decision.reason.as_str());
        assert_eq!(helm.avoiding().count(), n + blocked as usize);
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
