//! The packed keys Algorithm 1 sorts, as `SortedKeys` builds them (`key << 32 | index`, with the
//! packer's bit count), for the sort bench and `tests/sort.rs`: the voxel step's keys of the
//! real HDL-32E capture's largest rotation (culled as on land, and nothing culled), of the
//! peers' dense 72k-point scan (nothing culled), and the clusterer's keys of that scan's voxels.
#![allow(dead_code)]

use crate::scene;
use robotx_drivers::pcap::PcapReader;
use robotx_drivers::velodyne::{DATA_PORT, FrameAssembler, FrameConfig, VelodyneModel};
use robotx_lidar::LidarConfig;
use robotx_lidar::cull::{CullParams, cull};
use robotx_lidar::grid::{Bounds, KeyPacker};
use robotx_lidar::math::{LevelPoint, Point3, Transform};
use robotx_lidar::voxel::VoxelGrid;
use robotx_msgs::{LidarPoint, LidarScanMeta, Mount};

/// The capture beside the repository (`shared/data/lidar`).
pub const CAPTURE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data/lidar/hdl32_example.pcap");

/// The capture's largest full rotation (44,590 points), or `None` without the capture.
pub fn largest_rotation() -> Option<Vec<LidarPoint>> {
    let mut reader = PcapReader::open(CAPTURE).ok()?;
    let mut asm = FrameAssembler::new(FrameConfig::new(VelodyneModel::Hdl32e));
    let mut frames = Vec::new();
    let mut sink = |_: &LidarScanMeta, p: &[LidarPoint]| frames.push(p.to_vec());
    while let Ok(Some(d)) = reader.next_udp() {
        if d.dst.port() == DATA_PORT {
            let _ = asm.push(d.payload, d.time, &mut sink);
        }
    }
    frames.into_iter().max_by_key(Vec::len)
}

/// One set of keys to sort.
pub struct Keys {
    pub name: &'static str,
    /// `key << 32 | index`, in index order (as `SortedKeys` fills them).
    pub packed: Vec<u64>,
    /// Bits in a key.
    pub bits: u32,
}

fn packed(name: &'static str, packer: &KeyPacker, points: impl Iterator<Item = Point3>) -> Keys {
    let packed = points.enumerate().map(|(i, p)| (packer.key(p) << 32) | i as u64).collect();
    Keys { name, packed, bits: packer.total_bits() }
}

/// The culled points of `scan` in the level frame, the sensor `mount_z` m up.
fn culled(scan: &[LidarPoint], config: &LidarConfig, mount_z: f32) -> Vec<LevelPoint> {
    let t = Transform::level_from_sensor(&Mount { z: mount_z, ..Default::default() }, 0.0, 0.0);
    let mut out = Vec::new();
    cull(scan, &CullParams::new(config), &t, &mut out);
    out
}

/// The voxel grid's keys of `points` (as `VoxelGrid` packs them, no padding).
fn voxel_keys(name: &'static str, points: &[LevelPoint], config: &LidarConfig) -> Keys {
    let bounds = Bounds::of(points.iter().map(|p| p.p));
    let packer = KeyPacker::new(&bounds, [1.0 / config.voxel_m; 3], 0);
    packed(name, &packer, points.iter().map(|p| p.p))
}

/// Every key set; the capture's two only when it is there.
pub fn key_sets() -> Vec<Keys> {
    let marine = LidarConfig::default();
    let everything = LidarConfig {
        range_min_m: 0.0,
        range_max_m: 300.0,
        intensity_min: 0.0,
        z_min_m: -5.0,
        z_max_m: 50.0,
        tilt_margin_deg: 0.0,
        ..Default::default()
    };
    let mut out = Vec::new();
    if let Some(rotation) = largest_rotation() {
        let land = LidarConfig { intensity_min: 0.0, z_min_m: 0.3, ..Default::default() };
        out.push(voxel_keys("hdl32e_rotation_voxels_culled", &culled(&rotation, &land, 1.8), &land));
        out.push(voxel_keys("hdl32e_rotation_voxels_all", &culled(&rotation, &everything, 1.8), &everything));
    }
    let (dense, _) = scene::dense_hdl32(42);
    let all = culled(&dense, &everything, 1.0);
    out.push(voxel_keys("dense_72k_voxels_all", &all, &everything));
    // The clusterer's keys: cells d_xy / sqrt(2) wide and d_z tall, two spare cells each side.
    let mut voxels = Vec::new();
    VoxelGrid::new(marine.voxel_m).downsample(&all, &mut voxels);
    let inv_xy = std::f32::consts::SQRT_2 / marine.cluster_tolerance_m;
    let inv = [inv_xy, inv_xy, 1.0 / marine.cluster_tolerance_z_m];
    let packer = KeyPacker::fit(voxels.iter().map(|v| v.p), inv, 2);
    out.push(packed("dense_72k_cluster_cells", &packer, voxels.iter().map(|v| v.p)));
    out
}
