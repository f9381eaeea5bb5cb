//! Algorithm 1's clustering on a real capture (an HDL-32E on a car at ~15 m/s, 5 full
//! rotations of a road scene): the large objects come out the same from one rotation to the
//! next.

use robotx_drivers::pcap::PcapReader;
use robotx_drivers::velodyne::{DATA_PORT, FrameAssembler, FrameConfig, VelodyneModel};
use robotx_lidar::cluster::Cluster;
use robotx_lidar::{Detector, LidarConfig};
use robotx_msgs::{LidarPoint, LidarScanMeta, Mount, Stamp};
use robotx_nav::NavPose;
use std::collections::{HashMap, HashSet};

const CAPTURE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data/lidar/hdl32_example.pcap");

/// The capture's full rotations (the partial first and last ones are left out) and their
/// stamps.
fn rotations() -> (Vec<Vec<LidarPoint>>, Vec<Stamp>) {
    let mut reader = PcapReader::open(CAPTURE).unwrap();
    let mut asm = FrameAssembler::new(FrameConfig::new(VelodyneModel::Hdl32e));
    let (mut frames, mut stamps) = (Vec::new(), Vec::new());
    let mut sink = |m: &LidarScanMeta, p: &[LidarPoint]| {
        frames.push(p.to_vec());
        stamps.push(m.stamp);
    };
    while let Some(d) = reader.next_udp().unwrap() {
        if d.dst.port() == DATA_PORT {
            let _ = asm.push(d.payload, d.time, &mut sink);
        }
    }
    (frames, stamps)
}

fn xy_cell(x: f32, y: f32, edge: f32) -> (i32, i32) {
    ((x / edge).floor() as i32, (y / edge).floor() as i32)
}

/// The horizontal shift that best carries `a`'s voxels onto `b`'s (occupancy of 0.25 m cells),
/// searched over +-3 m, then refined to 0.05 m.
fn register(a: &[[f32; 3]], b: &[[f32; 3]]) -> [f32; 2] {
    let score = |s: [f32; 2], e: f32, occ: &HashSet<(i32, i32)>| {
        a.iter().filter(|p| occ.contains(&xy_cell(p[0] + s[0], p[1] + s[1], e))).count()
    };
    let coarse: HashSet<(i32, i32)> = b.iter().map(|p| xy_cell(p[0], p[1], 0.25)).collect();
    let mut best = (0, [0.0f32; 2]);
    for i in -12..=12 {
        for j in -12..=12 {
            let s = [i as f32 * 0.25, j as f32 * 0.25];
            let n = score(s, 0.25, &coarse);
            if n > best.0 {
                best = (n, s);
            }
        }
    }
    let fine: HashSet<(i32, i32)> = b.iter().map(|p| xy_cell(p[0], p[1], 0.1)).collect();
    let c = best.1;
    let mut best = (0, c);
    for i in -5..=5 {
        for j in -5..=5 {
            let s = [c[0] + i as f32 * 0.05, c[1] + j as f32 * 0.05];
            let n = score(s, 0.1, &fine);
            if n > best.0 {
                best = (n, s);
            }
        }
    }
    best.1
}

/// One rotation's clustering: voxels (level frame), each voxel's cluster, the clusters.
struct Clustered {
    voxels: Vec<[f32; 3]>,
    labels: Vec<u32>,
    clusters: Vec<Cluster>,
}

type Grid = HashMap<(i32, i32, i32), Vec<u32>>;

fn grid_of(voxels: &[[f32; 3]]) -> Grid {
    let mut grid: Grid = HashMap::new();
    for (j, v) in voxels.iter().enumerate() {
        grid.entry(((v[0] / 0.3).floor() as i32, (v[1] / 0.3).floor() as i32, (v[2] / 0.3).floor() as i32))
            .or_default()
            .push(j as u32);
    }
    grid
}

/// For cluster `a` of `from`, shifted by `shift`: the cluster of `to` that holds the nearest
/// voxel (within 0.3 m) of most of its voxels, and the share of `a`'s voxels that go there.
fn counterpart(from: &Clustered, a: u32, to: &Clustered, grid: &Grid, shift: [f32; 2]) -> (u32, f32) {
    let mut votes: HashMap<u32, u32> = HashMap::new();
    let mut n = 0;
    for (p, _) in from.voxels.iter().zip(&from.labels).filter(|(_, l)| **l == a) {
        n += 1;
        let q = [p[0] + shift[0], p[1] + shift[1], p[2]];
        let c = [(q[0] / 0.3).floor() as i32, (q[1] / 0.3).floor() as i32, (q[2] / 0.3).floor() as i32];
        let mut best = (0.09f32, u32::MAX);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    for &j in grid.get(&(c[0] + dx, c[1] + dy, c[2] + dz)).into_iter().flatten() {
                        let v = to.voxels[j as usize];
                        let d2 = (v[0] - q[0]).powi(2) + (v[1] - q[1]).powi(2) + (v[2] - q[2]).powi(2);
                        if d2 < best.0 {
                            best = (d2, to.labels[j as usize]);
                        }
                    }
                }
            }
        }
        if best.1 != u32::MAX {
            *votes.entry(best.1).or_default() += 1;
        }
    }
    let (b, v) = votes.into_iter().max_by_key(|&(l, v)| (v, std::cmp::Reverse(l))).unwrap_or((u32::MAX, 0));
    (b, v as f32 / n.max(1) as f32)
}

/// The shift within 2 m (0.25 m steps) that lands most of cluster `a`'s voxels on occupied
/// cells of the next rotation: each object's own motion (the car's, plus its own if it moves).
fn local_shift(from: &Clustered, a: u32, occ: &HashSet<(i32, i32)>) -> [f32; 2] {
    let mine: Vec<[f32; 3]> = from.voxels.iter().zip(&from.labels).filter(|(_, l)| **l == a).map(|(p, _)| *p).collect();
    let mut best = (0, [0.0f32; 2]);
    for i in -8..=8 {
        for j in -8..=8 {
            let s = [i as f32 * 0.25, j as f32 * 0.25];
            let n = mine.iter().filter(|p| occ.contains(&xy_cell(p[0] + s[0], p[1] + s[1], 0.25))).count();
            if n > best.0 || (n == best.0 && s[0].hypot(s[1]) < best.1[0].hypot(best.1[1])) {
                best = (n, s);
            }
        }
    }
    best.1
}

#[test]
fn large_objects_are_the_same_clusters_rotation_to_rotation() {
    let (frames, stamps) = rotations();
    assert_eq!(frames.len(), 5, "full rotations");
    // On land, its mount unknown: the ground (the 10th percentile of z near the sensor)
    // plays the water, and there is no water to cull by intensity. Clustering as configured
    // for the water.
    let mut near: Vec<f32> = frames[0].iter().filter(|p| p.range_xy() < 15.0).map(|p| p.z).collect();
    near.sort_by(f32::total_cmp);
    let ground = near[near.len() / 10];
    let mount = Mount { z: -ground, ..Default::default() };
    let config = LidarConfig {
        intensity_min: 0.0,
        range_min_m: 2.0,
        range_max_m: 60.0,
        z_min_m: 0.3,
        z_max_m: 4.0,
        tilt_margin_deg: 0.0,
        max_cluster_size: 100_000,
        ..Default::default()
    };
    let mut d = Detector::new(config).unwrap();
    let pose = NavPose::default();
    let mut rot: Vec<Clustered> = Vec::new();
    for (f, &t) in frames.iter().zip(&stamps) {
        let stats = d.process(t, f, &mount, &pose);
        assert!(stats.culled > 10_000 && stats.voxels < stats.culled / 2 && stats.clusters > 100, "{stats:?}");
        let mut labels = Vec::new();
        d.voxel_labels(&mut labels);
        assert_eq!(labels.len(), d.voxels().len());
        rot.push(Clustered {
            voxels: d.voxels().iter().map(|v| v.p).collect(),
            labels,
            clusters: d.clusters().to_vec(),
        });
    }
    for (k, w) in rot.windows(2).enumerate() {
        // The car's motion (no pose is recorded): ~1.4 m a rotation, the speed its $GPRMC
        // gives (28.8-29.5 knots) within 15 %.
        let shift = register(&w[0].voxels, &w[1].voxels);
        let speed = shift[0].hypot(shift[1]) as f64 / stamps[k + 1].secs_since(stamps[k]);
        assert!((speed / (29.0 * 1852.0 / 3600.0) - 1.0).abs() < 0.15, "rotation {k}: {speed} m/s from {shift:?}");
        // Each large cluster (30 voxels or more, some 20 a rotation: cars, walls, trees, the
        // kerb-side clutter) is found again when most of its voxels, moved by its own best
        // shift within 2 m (the car's motion, plus its own if it moves), land nearest to the
        // voxels of one cluster of the next rotation of half to twice its size.
        let grid = grid_of(&w[1].voxels);
        let occupied: HashSet<(i32, i32)> = w[1].voxels.iter().map(|p| xy_cell(p[0], p[1], 0.25)).collect();
        let (mut found, mut large, mut found_voxels, mut large_voxels) = (0, 0, 0, 0);
        for (a, c) in w[0].clusters.iter().enumerate().filter(|(_, c)| c.voxels >= 30) {
            let own = local_shift(&w[0], a as u32, &occupied);
            let (b, share) = counterpart(&w[0], a as u32, &w[1], &grid, own);
            let size = w[1].clusters.get(b as usize).map_or(0, |c| c.voxels);
            large += 1;
            large_voxels += c.voxels;
            if share >= 0.5 && size * 2 >= c.voxels && size <= c.voxels * 2 {
                found += 1;
                found_voxels += c.voxels;
            }
        }
        let by_voxels = found_voxels as f64 / large_voxels as f64;
        eprintln!(
            "rotation {k} -> {}: shift {shift:?}, {found} of {large} large clusters found again, {by_voxels:.2} of their voxels",
            k + 1
        );
        assert!(large >= 15, "rotation {k}: {large} large clusters");
        // Merges and splits among the small ones happen (a pole touching a hedge); most of
        // what is large stays itself.
        assert!(found * 2 >= large, "rotation {k}: {found} of {large} found again");
        assert!(by_voxels >= 0.85, "rotation {k}: {by_voxels:.2} of the large clusters' voxels found again");
    }
}
