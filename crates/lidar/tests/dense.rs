//! The peers' dense synthetic scan (every one of 72,000 rays returns, most of them from the
//! water): Algorithm 1 with the marine defaults finds the buoys the beams hit and nothing on
//! the water.

#[path = "../benches/scene/mod.rs"]
mod scene;

use robotx_lidar::{Detector, LidarConfig};
use robotx_msgs::{FeatureList, Mount, Stamp};
use robotx_nav::NavPose;

#[test]
fn the_dense_scan_gives_its_buoys_and_nothing_from_the_water() {
    let (points, buoys) = scene::dense_hdl32(42);
    assert_eq!(points.len(), 72_000, "every ray returns");
    let water = points.iter().filter(|p| p.intensity < 8.0).count();
    assert!(water > 40_000, "{water} water returns");
    let mut d = Detector::new(LidarConfig::default()).unwrap();
    let mount = Mount { z: 1.0, ..Default::default() };
    let pose = NavPose::default();
    let mut list = FeatureList::default();
    for k in 0..4 {
        d.process(Stamp(k * 100_000_000), &points, &mount, &pose);
    }
    d.features(Stamp(300_000_000), &mut list);
    // Each buoy with at least two returns on it is a feature within 0.5 m of its centre (the
    // centroid of the half it shows).
    let mut hit = 0;
    for b in &buoys {
        let on = points
            .iter()
            .filter(|p| {
                let e = [p.x as f64 - b.centre[0], p.y as f64 - b.centre[1], p.z as f64 - b.centre[2]];
                (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt() < b.radius + 0.1 && p.intensity > 60.0
            })
            .count();
        // The scene places buoys at random: two that touch are one object to any clusterer.
        let touching = buoys.iter().any(|o| {
            !std::ptr::eq(o, b)
                && (o.centre[0] - b.centre[0]).hypot(o.centre[1] - b.centre[1]) < o.radius + b.radius + 0.5
        });
        if on < 2 || touching {
            continue;
        }
        hit += 1;
        let found = list.features.iter().any(|f| (f.position.x - b.centre[0]).hypot(f.position.y - b.centre[1]) < 0.5);
        assert!(found, "buoy at {:?} r {} with {on} returns: no feature", b.centre, b.radius);
    }
    assert!(hit >= 12, "only {hit} buoys hit");
    // Every feature is a buoy, the dock, a boat or the shore (70 m and beyond): none is water.
    let boxes = [([12.0, -20.0], [16.0, 10.0]), ([-25.0, 8.0], [-19.0, 10.5]), ([5.0, 30.0], [9.0, 32.0])];
    for f in list.features.iter() {
        let (x, y) = (f.position.x, f.position.y);
        let near_buoy = buoys.iter().any(|b| (x - b.centre[0]).hypot(y - b.centre[1]) < b.radius + 0.5);
        let near_box =
            boxes.iter().any(|(lo, hi)| x > lo[0] - 0.5 && x < hi[0] + 0.5 && y > lo[1] - 0.5 && y < hi[1] + 0.5);
        let shore = x.hypot(y) > 68.0;
        assert!(near_buoy || near_box || shore, "feature {f:?} is on open water");
        assert!(f.height > 0.15, "{f:?}");
    }
}
