//! After warm-up, a scan allocates nothing: counted by a global allocator.

use robotx_bus::testing::CountingAlloc;
use robotx_lidar::{Detector, LidarConfig};
use robotx_msgs::{FeatureList, LidarPoint, Mount, Stamp};
use robotx_nav::NavPose;

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc::new();

/// A scan: water all around, a ring of buoys, a wall; `k` shifts everything a little.
fn scan(k: usize) -> Vec<LidarPoint> {
    let mut pts = Vec::new();
    let j = (k % 7) as f32 * 0.03;
    for i in 0..20_000 {
        let a = i as f32 * 0.000_314 * 1.0;
        let r = 4.0 + (i % 97) as f32 * 0.4 + j;
        pts.push(LidarPoint { x: r * a.cos(), y: r * a.sin(), z: -1.8, intensity: 5.0, ..Default::default() });
    }
    for b in 0..40 {
        let a = b as f32 * 0.157;
        let r = 10.0 + b as f32 + j;
        for n in 0..30 {
            let z = -1.6 + (n % 6) as f32 * 0.2;
            let da = (n / 6) as f32 * 0.004;
            pts.push(LidarPoint {
                x: r * (a + da).cos(),
                y: r * (a + da).sin(),
                z,
                intensity: 70.0,
                time: 0.05,
                ..Default::default()
            });
        }
    }
    for n in 0..3000 {
        pts.push(LidarPoint {
            x: 60.0,
            y: -20.0 + n as f32 * 0.013,
            z: -1.0 + (n % 9) as f32 * 0.3,
            intensity: 40.0,
            ..Default::default()
        });
    }
    pts
}

#[test]
fn no_allocation_per_scan_after_warm_up() {
    let scans: Vec<Vec<LidarPoint>> = (0..30).map(scan).collect();
    let mut d = Detector::new(LidarConfig::default()).unwrap();
    let mount = Mount { x: 0.7, z: 1.8, ..Default::default() };
    let mut list = Box::<FeatureList>::default();
    let pose = |k: usize| NavPose { x: k as f64 * 0.2, y: 3.0, yaw: 0.3, velocity: [2.0, 0.0], ..Default::default() };
    for (k, s) in scans.iter().enumerate().take(10) {
        let t = Stamp(k as i64 * 100_000_000);
        d.process(t, s, &mount, &pose(k));
        d.features(t, &mut list);
    }
    let before = GLOBAL.allocations();
    for (k, s) in scans.iter().enumerate().skip(10) {
        let t = Stamp(k as i64 * 100_000_000);
        d.process(t, s, &mount, &pose(k));
        d.features(t, &mut list);
    }
    let after = GLOBAL.allocations();
    assert!(list.features.len() >= 30, "{} features", list.features.len());
    assert_eq!(after - before, 0, "allocations in 20 scans after warm-up");
}
