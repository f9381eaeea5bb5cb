//! Raw sensor payloads: lidar scans, camera frames, hydrophone blocks.
//!
//! These are large, so they travel as a fixed metadata header plus a slice of elements (the
//! bus loans the slice in shared memory: zero copies between processes).

use crate::fixed::FixedStr;
use crate::time::Stamp;
use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// One lidar return in the sensor frame (x forward, y left, z up), m. 24 bytes, no padding.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
pub struct LidarPoint {
    /// Forward, m.
    pub x: f32,
    /// Left, m.
    pub y: f32,
    /// Up, m.
    pub z: f32,
    /// Calibrated reflectivity, 0..255.
    pub intensity: f32,
    /// Time of the firing after the scan's `stamp`, s.
    pub time: f32,
    /// Laser (ring) index, 0 = lowest beam.
    pub ring: u16,
    /// 0 = strongest (or only) return, 1 = last return.
    pub return_index: u8,
    /// Reserved, zero.
    pub flags: u8,
}

impl LidarPoint {
    /// Horizontal range, m.
    pub fn range_xy(&self) -> f32 {
        self.x.hypot(self.y)
    }
    /// Slant range, m.
    pub fn range(&self) -> f32 {
        (self.x * self.x + self.y * self.y + self.z * self.z).sqrt()
    }
    /// Azimuth in the sensor frame from +x, counter-clockwise, rad.
    pub fn azimuth(&self) -> f32 {
        self.y.atan2(self.x)
    }
}

/// Which lidar produced a scan.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub enum LidarModel {
    /// Unknown.
    #[default]
    Unknown,
    /// Velodyne VLP-16 (Puck).
    Vlp16,
    /// Velodyne VLP-32C.
    Vlp32c,
    /// Velodyne HDL-32E.
    Hdl32e,
    /// The simulator's lidar.
    Simulated,
}

/// Lidar return mode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub enum ReturnMode {
    /// Strongest return only.
    #[default]
    Strongest,
    /// Last return only.
    Last,
    /// Both (each point's `return_index` says which).
    Dual,
}

/// Mounting of a sensor on the body frame (x forward, y port, z up from the waterline): m, rad.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct Mount {
    /// Forward of the hull centre, m.
    pub x: f32,
    /// To port, m.
    pub y: f32,
    /// Above the waterline, m.
    pub z: f32,
    /// Roll, rad.
    pub roll: f32,
    /// Pitch, rad: right-handed about the body y axis (to port), so positive pitches the nose down.
    pub pitch: f32,
    /// Yaw, rad.
    pub yaw: f32,
}

/// Metadata of one full lidar rotation on `sensors/lidar`; the points follow as a slice.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct LidarScanMeta {
    /// Time of the first firing, ns.
    pub stamp: Stamp,
    /// Time of the last firing, ns.
    pub stamp_end: Stamp,
    /// Rotation counter.
    pub seq: u64,
    /// Sensor model.
    pub model: LidarModel,
    /// Return mode.
    pub return_mode: ReturnMode,
    /// Number of beams (rings).
    pub beams: u16,
    /// Points in the slice.
    pub points: u32,
    /// Packets lost or refused while this rotation was assembled.
    pub dropped_packets: u32,
    /// Sensor mounting on the body.
    pub mount: Mount,
    /// Sensor frame name.
    pub frame_id: FixedStr<24>,
}

/// Pixel encoding of a camera frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub enum PixelFormat {
    /// 8-bit red, green, blue, interleaved.
    #[default]
    Rgb8,
    /// 8-bit grey.
    Mono8,
}

impl PixelFormat {
    /// Bytes per pixel.
    pub fn bytes_per_pixel(self) -> usize {
        match self {
            PixelFormat::Rgb8 => 3,
            PixelFormat::Mono8 => 1,
        }
    }
}

/// Metadata of one camera image on `sensors/camera`; the pixel bytes follow as a slice.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct CameraFrameMeta {
    /// Mid-exposure time, ns.
    pub stamp: Stamp,
    /// Frame counter.
    pub seq: u64,
    /// Width, px.
    pub width: u32,
    /// Height, px.
    pub height: u32,
    /// Bytes per row.
    pub stride: u32,
    /// Pixel encoding.
    pub format: PixelFormat,
    /// Exposure time, s.
    pub exposure_s: f32,
    /// Analogue gain (1 = unity).
    pub gain: f32,
    /// Camera name (the calibration file's key).
    pub camera: FixedStr<24>,
}

/// Metadata of one block of hydrophone samples on `sensors/hydrophones`; interleaved int16
/// samples follow (`[t0c0, t0c1, .., t0c(n-1), t1c0, ..]`).
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct HydrophoneBlockMeta {
    /// Time of the first sample, ns.
    pub stamp: Stamp,
    /// Block counter.
    pub seq: u64,
    /// Samples per second per channel, Hz.
    pub sample_rate_hz: f64,
    /// Channels.
    pub channels: u16,
    /// Samples per channel in this block.
    pub samples_per_channel: u32,
    /// Acoustic pressure at int16 full scale (32767) after the front end, Pa.
    pub full_scale_pa: f32,
    /// Samples lost before this block (a gap in the stream), per channel.
    pub gap_samples: u32,
}
