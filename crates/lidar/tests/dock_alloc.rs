//! After warm-up the dock fitter allocates nothing, tracking or acquiring: counted by a global
//! allocator (a test binary of its own, so no other test's allocations are counted).

use robotx_bus::testing::CountingAlloc;
use robotx_lidar::dock::DockConfig;
use robotx_lidar::{DockFitter, DockModel};
use robotx_msgs::{Pose2, Region};

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc::new();

/// Points every 5 cm on the faces a sensor at dock-frame (-15, 2) faces, boards 2 m up, the
/// rest 0.2 m; `k` nudges the dock by a few centimetres.
fn scan(model: &DockModel, k: usize) -> (Vec<[f64; 3]>, Pose2) {
    let pose = Pose2 { x: 40.0 + 0.01 * (k % 5) as f64, y: -12.0, yaw: 0.4 + 0.001 * (k % 3) as f64 };
    let sensor = [-15.0, 2.0];
    let mut pts = Vec::new();
    for s in model.segments().iter().filter(|s| s.faces(sensor)) {
        let n = (s.length() / 0.05) as usize;
        for i in 0..=n {
            let w = pose.to_world(s.at(i as f64 / n as f64));
            pts.push([w[0], w[1], if s.top > 1.0 { 2.0 } else { 0.2 }]);
        }
    }
    (pts, pose)
}

#[test]
fn no_allocation_per_fit_after_warm_up() {
    let model = DockModel::default();
    let scans: Vec<(Vec<[f64; 3]>, Pose2)> = (0..20).map(|k| scan(&model, k)).collect();
    let sensor = |p: &Pose2| p.to_world([-15.0, 2.0]);
    let c = scans[0].1.to_world([4.0, 0.0]);
    let area = Region::from_corners(&[
        [c[0] - 25.0, c[1] - 25.0],
        [c[0] + 25.0, c[1] - 25.0],
        [c[0] + 25.0, c[1] + 25.0],
        [c[0] - 25.0, c[1] + 25.0],
    ]);
    let mut f = DockFitter::new(model, DockConfig::default().fit).unwrap();
    for (pts, pose) in scans.iter().take(5) {
        f.reset();
        assert!(f.fit(pts, sensor(pose), &area).valid);
        assert!(f.fit(pts, sensor(pose), &area).valid);
    }
    let before = GLOBAL.allocations();
    let mut valid = 0;
    for (k, (pts, pose)) in scans.iter().enumerate().skip(5) {
        if k % 3 == 0 {
            f.reset();
        }
        valid += usize::from(f.fit(pts, sensor(pose), &area).valid);
    }
    let after = GLOBAL.allocations();
    assert_eq!(valid, 15);
    assert_eq!(after - before, 0, "allocations in 15 fits after warm-up");
}
