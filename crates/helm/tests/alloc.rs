//! A steady-state helm tick allocates nothing: 50 obstacles reconciled and avoided, the
//! waypoint function, the sum, the veto, the argmax and the inner loop, 200 ticks, counted by
//! a global allocator. (One test per binary: the count is process-wide.)

use robotx_bus::testing::CountingAlloc;
use robotx_helm::{BoatState, Helm, HelmConfig};
use robotx_msgs::{HelmCommand, HelmGoal, HelmMode, Obstacle, ObstacleList, Point2, Stamp};

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc::new();

#[test]
fn a_steady_state_tick_allocates_nothing() {
    let mut list = Box::new(ObstacleList::default());
    for k in 0..50u32 {
        let c = [10.0 + 6.0 * (k % 10) as f64, -12.0 + 6.0 * (k / 10) as f64 + 3.0];
        let mut o = Obstacle { id: k + 1, ..Default::default() };
        for s in 0..16 {
            let t = (s as f64 + 0.5) * std::f64::consts::TAU / 16.0;
            o.polygon.push(Point2 { x: c[0] + 1.3 * t.cos(), y: c[1] + 1.3 * t.sin() }).unwrap();
        }
        list.obstacles.push(o).unwrap();
    }
    let mut cmd = HelmCommand { seq: 1, goal: HelmGoal::Waypoints, avoid: true, ..Default::default() };
    cmd.waypoints.push(Point2 { x: 100.0, y: 0.0 }).unwrap();
    let mut helm = Helm::new(HelmConfig::default()).unwrap();
    let boat = |k: i64| BoatState {
        stamp: Stamp(k * 100_000_000),
        position: [0.05 * k as f64, 0.0],
        yaw: 0.01 * (k % 7) as f64,
        velocity: [1.2, 0.0],
        yaw_rate: 0.0,
    };
    // Warm-up: the behaviors spawn (their grids are made here).
    for k in 0..3 {
        let b = boat(k);
        helm.on_command(&cmd, b.stamp, Some(&b));
        helm.on_obstacles(&list, b.stamp);
        helm.tick(b.stamp, Some(&b));
    }
    let before = ALLOC.allocations();
    let mut modes = 0;
    for k in 3..203 {
        let b = boat(k);
        helm.on_command(&cmd, b.stamp, Some(&b));
        helm.on_obstacles(&list, b.stamp);
        let out = helm.tick(b.stamp, Some(&b));
        modes += (out.decision.mode == HelmMode::Autonomy) as u32;
    }
    let allocations = ALLOC.allocations() - before;
    assert_eq!(modes, 200, "every tick in autonomy");
    assert_eq!(helm.avoiding().count(), 50);
    assert_eq!(allocations, 0, "{allocations} allocations in 200 ticks");
}
