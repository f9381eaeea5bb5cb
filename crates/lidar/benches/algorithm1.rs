//! Algorithm 1, the whole detector per scan, single-threaded: on the real HDL-32E capture's
//! first rotation (44.6k points) and on the peers' dense synthetic HDL-32E scan (72k points).
//! (Not run in CI: `cargo bench -p robotx-lidar`.)

mod keys;
mod scene;

use criterion::{Criterion, criterion_group, criterion_main};
use keys::largest_rotation;
use robotx_lidar::{Detector, LidarConfig};
use robotx_msgs::{LidarPoint, Mount, Stamp};
use robotx_nav::NavPose;
use std::hint::black_box;

/// The peers' parameters: a range and intensity cull, no height gate, a 0.6 m tolerance both
/// ways (where DBSCAN's is a 0.6 m sphere), no upper size limit.
fn no_height_gate(range_min_m: f32, range_max_m: f32, intensity_min: f32) -> LidarConfig {
    LidarConfig {
        range_min_m,
        range_max_m,
        intensity_min,
        z_min_m: -5.0,
        z_max_m: 50.0,
        tilt_margin_deg: 0.0,
        cluster_tolerance_m: 0.6,
        cluster_tolerance_z_m: 0.6,
        max_cluster_size: 1_000_000,
        ..Default::default()
    }
}

/// Times the whole detector under `config` on `points` from a sensor `mount_z` m up, and prints
/// what the scan came to.
fn time_detector(c: &mut Criterion, name: &str, config: LidarConfig, points: &[LidarPoint], mount_z: f32) {
    let Ok(mut d) = Detector::new(config) else { return };
    let mount = Mount { z: mount_z, ..Default::default() };
    let pose = NavPose::default();
    let mut k = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            k += 1;
            black_box(d.process(Stamp(k * 100_000_000), black_box(points), &mount, &pose))
        })
    });
    eprintln!("{name}, {} points: {:?}", points.len(), d.process(Stamp((k + 1) * 100_000_000), points, &mount, &pose));
}

fn bench(c: &mut Criterion) {
    let Some(points) = largest_rotation() else { return };
    // On land: the road plays the water, no intensity cull.
    let land = LidarConfig { intensity_min: 0.0, z_min_m: 0.3, max_cluster_size: 100_000, ..Default::default() };
    time_detector(c, "detector_hdl32e_rotation", land, &points, 1.8);
    // The same frame with the Open3D peer's parameters: range 1-60 m, intensity > 2, no height
    // gate (the road and all), voxel 0.2 m, tolerance 0.6 m.
    time_detector(c, "detector_hdl32e_rotation_peer_parameters", no_height_gate(1.0, 60.0, 2.0), &points, 1.8);
    // The dense scan with the marine defaults (the water by intensity and height, far shore by
    // range), the sensor 1 m above the water as in the peers' scene.
    let (dense, _) = scene::dense_hdl32(42);
    time_detector(c, "detector_dense_hdl32e_72k", LidarConfig::default(), &dense, 1.0);
    // The worst case, as the peers' "raw" rows: nothing culled, every point voxelled and
    // clustered (the water plane becomes one cluster of ~28k voxels).
    time_detector(c, "detector_dense_hdl32e_72k_nothing_culled", no_height_gate(0.0, 300.0, 0.0), &dense, 1.0);
}

criterion_group!(benches, bench);
criterion_main!(benches);
