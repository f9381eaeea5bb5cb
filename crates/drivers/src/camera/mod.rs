//! The camera: frames on `sensors/camera` exactly as the simulator publishes them (RGB8,
//! row-major, no padding, [`CameraFrameMeta`] with the calibration's camera name), from one of
//! two sources:
//!
//! - a V4L2 device ([`v4l2`]): a capture thread streams, converts and hands frames over; the
//!   node publishes the newest each tick;
//! - a directory of PNG files ([`files`]) for bench tests: the node decodes one file a frame
//!   period straight into the bus loan, stamped on the runtime's clock, so a recorded or dumped
//!   sequence replays the same under LockStep as on the boat.
//!
//! Every frame lost is counted on `system/health` (the node's drops): files skipped, frames
//! the V4L2 driver dropped (its sequence counter's gaps), buffers refused, frames the node was
//! too late for.

pub mod convert;
pub mod files;
#[cfg(feature = "v4l2")]
pub mod v4l2;

#[cfg(feature = "v4l2")]
use crossbeam_channel::{Receiver, Sender};
use robotx_bus::{BusError, Context, Node, NodeError, RunClock, Setup, SliceOutput};
use robotx_config::{Checks, Range};
use robotx_msgs::{CameraFrameMeta, FixedStr, PixelFormat, Stamp, topic};
use serde::Deserialize;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

pub use files::{FileCounts, FileError, FileSequence};
#[cfg(feature = "v4l2")]
pub use v4l2::{V4l2Capture, V4l2Error};

/// The camera's part of the boat file: one of `device` or `files`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraConfig {
    /// The calibration's name for this camera (`CameraFrameMeta::camera`).
    pub name: String,
    /// A V4L2 capture device (`/dev/v4l/by-id/...` keeps its name across replugs).
    pub device: Option<PathBuf>,
    /// A directory of PNG files played as the camera.
    pub files: Option<PathBuf>,
    /// Width, px: the calibration's.
    pub width: u32,
    /// Height, px: the calibration's.
    pub height: u32,
    /// Frames per second asked of the device; the file source's rate.
    pub fps: f64,
    /// The file source starts again after its last file.
    pub loop_files: bool,
    /// V4L2 buffers mapped.
    pub buffers: u32,
    /// Seconds between attempts to reopen a lost device.
    pub reconnect_s: f64,
}

impl Default for CameraConfig {
    /// The WAM-V's front camera: 1280x720 at 15 Hz.
    fn default() -> Self {
        Self {
            name: "front".into(),
            device: None,
            files: None,
            width: 1280,
            height: 720,
            fps: 15.0,
            loop_files: false,
            buffers: 4,
            reconnect_s: 1.0,
        }
    }
}

impl CameraConfig {
    /// The boat file's checks.
    pub fn check(&self, c: &mut Checks) {
        if self.name.trim().is_empty() || self.name.len() > 23 {
            c.refuse("name", "the calibration's camera name, 1 to 23 characters");
        }
        match (&self.device, &self.files) {
            (Some(_), Some(_)) => c.refuse("files", "a camera is either a device or files, not both"),
            (None, None) => c.refuse("device", "no device and no files: name one"),
            _ => {}
        }
        c.range("width", self.width, Range::new(16.0, 4096.0));
        c.range("height", self.height, Range::new(16.0, 3072.0));
        if self.width % 2 == 1 {
            c.refuse("width", "an even number of pixels (YUYV pairs them)");
        }
        c.range("fps", self.fps, Range::new(0.1, 120.0));
        c.range("buffers", self.buffers, Range::new(2.0, 32.0));
        c.range("reconnect_s", self.reconnect_s, Range::new(0.05, 60.0));
    }

    /// The frame period.
    pub fn period(&self) -> Duration {
        Duration::from_secs_f64(1.0 / self.fps)
    }
}

/// Why the camera did not start.
#[derive(Debug, thiserror::Error)]
pub enum CameraError {
    /// The V4L2 device.
    #[cfg(feature = "v4l2")]
    #[error(transparent)]
    V4l2(#[from] V4l2Error),
    /// A device camera in a build without V4L2.
    #[cfg(not(feature = "v4l2"))]
    #[error(
        "{0}: this build has no V4L2 support; build with `--features v4l2` (needs libclang: Debian's libclang-dev)"
    )]
    NoV4l2(PathBuf),
    /// The file source's directory.
    #[error("camera files: {0}")]
    Files(std::io::Error),
    /// Neither source is named.
    #[error("the camera names no device and no files")]
    NoSource,
}

/// One converted frame from the capture thread.
pub struct Frame {
    /// Run-clock stamp.
    pub stamp: Stamp,
    /// The device's frame counter.
    pub seq: u64,
    /// Exposure, s (0: not reported).
    pub exposure_s: f32,
    /// Gain (0: not reported).
    pub gain: f32,
    /// RGB8 pixels.
    pub pixels: Vec<u8>,
}

/// The camera's counters, shared with its capture thread.
#[derive(Debug, Default)]
pub struct CameraStats {
    /// Frames captured and converted (V4L2) or decoded (files).
    pub frames: AtomicU64,
    /// Frames published on `sensors/camera`.
    pub published: AtomicU64,
    /// Frames the V4L2 driver dropped (gaps in its sequence counter).
    pub lost: AtomicU64,
    /// Buffers or files refused (short, corrupt, wrong size, unreadable).
    pub refused: AtomicU64,
    /// Frames dropped because a newer one was ready before the node took them.
    pub late: AtomicU64,
    /// Waits for a frame that timed out.
    pub timeouts: AtomicU64,
    /// Times the device was lost and reopened.
    pub reconnects: AtomicU64,
}

impl CameraStats {
    fn get(a: &AtomicU64) -> u64 {
        a.load(Ordering::Relaxed)
    }

    /// Frames lost for any reason.
    pub fn dropped(&self) -> u64 {
        Self::get(&self.lost) + Self::get(&self.refused) + Self::get(&self.late)
    }
}

enum Source {
    Files(FileSequence),
    #[cfg(feature = "v4l2")]
    Device {
        frames: Receiver<Frame>,
        pool: Sender<Vec<u8>>,
        _capture: V4l2Capture,
    },
}

/// The `camera` node: `sensors/camera`.
pub struct CameraNode {
    cfg: CameraConfig,
    name: FixedStr<24>,
    source: Source,
    out: Option<SliceOutput<topic::CameraFrame>>,
    stats: Arc<CameraStats>,
    dropped_reported: u64,
    finished_logged: bool,
}

impl CameraNode {
    /// The camera of `cfg`: its device opened and streaming, or its files listed. Device
    /// frames are stamped on `clock`; file frames on the executor's clock at their tick.
    pub fn start(cfg: &CameraConfig, clock: RunClock) -> Result<Self, CameraError> {
        let stats = Arc::new(CameraStats::default());
        let source = match (&cfg.device, &cfg.files) {
            #[cfg(feature = "v4l2")]
            (Some(d), _) => {
                let (capture, frames, pool) = V4l2Capture::start(cfg, d, clock, stats.clone())?;
                Source::Device { frames, pool, _capture: capture }
            }
            #[cfg(not(feature = "v4l2"))]
            (Some(d), _) => {
                let _ = clock;
                return Err(CameraError::NoV4l2(d.clone()));
            }
            (None, Some(dir)) => Source::Files(
                FileSequence::open(dir, cfg.width, cfg.height, cfg.loop_files).map_err(CameraError::Files)?,
            ),
            (None, None) => return Err(CameraError::NoSource),
        };
        Ok(Self {
            cfg: cfg.clone(),
            name: FixedStr::truncated(&cfg.name),
            source,
            out: None,
            stats,
            dropped_reported: 0,
            finished_logged: false,
        })
    }

    /// The counters.
    pub fn stats(&self) -> Arc<CameraStats> {
        self.stats.clone()
    }
}

/// A frame's metadata: the simulator's layout (RGB8, no padding).
fn meta(cfg: &CameraConfig, name: FixedStr<24>, stamp: Stamp, seq: u64, exposure_s: f32, gain: f32) -> CameraFrameMeta {
    CameraFrameMeta {
        stamp,
        seq,
        width: cfg.width,
        height: cfg.height,
        stride: cfg.width * 3,
        format: PixelFormat::Rgb8,
        exposure_s,
        gain,
        camera: name,
    }
}

impl Node for CameraNode {
    fn name(&self) -> &str {
        "camera"
    }

    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        self.out = Some(s.publish_slice::<topic::CameraFrame>()?);
        // Files: one a frame period. A device: twice as often, so a frame waits at most half
        // a period for its tick.
        s.period(match self.source {
            Source::Files(_) => self.cfg.period(),
            #[cfg(feature = "v4l2")]
            Source::Device { .. } => self.cfg.period() / 2,
        });
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let Some(out) = self.out else { return Err("camera node not set up".into()) };
        let len = self.cfg.width as usize * self.cfg.height as usize * 3;
        match &mut self.source {
            Source::Files(seq) => {
                if seq.finished() {
                    if !self.finished_logged {
                        tracing::info!(
                            frames = seq.counts().frames,
                            skipped = seq.counts().skipped(),
                            "camera files: the sequence is over"
                        );
                        self.finished_logged = true;
                    }
                } else if let Some(buf) = ctx.loan_slice(&out, len) {
                    match seq.next_into(buf) {
                        Some(Ok(index)) => {
                            self.stats.frames.fetch_add(1, Ordering::Relaxed);
                            let meta = meta(&self.cfg, self.name, ctx.now(), index, 0.0, 0.0);
                            ctx.send_loan(&out, &meta, len);
                            self.stats.published.fetch_add(1, Ordering::Relaxed);
                        }
                        Some(Err(e)) => {
                            self.stats.refused.fetch_add(1, Ordering::Relaxed);
                            tracing::warn!(error = %e, "camera file skipped");
                        }
                        None => {}
                    }
                }
            }
            #[cfg(feature = "v4l2")]
            Source::Device { frames, pool, .. } => {
                let mut newest: Option<Frame> = None;
                while let Ok(f) = frames.try_recv() {
                    if let Some(old) = newest.replace(f) {
                        self.stats.late.fetch_add(1, Ordering::Relaxed);
                        let _ = pool.try_send(old.pixels);
                    }
                }
                if let Some(f) = newest {
                    let meta = meta(&self.cfg, self.name, f.stamp, f.seq, f.exposure_s, f.gain);
                    if f.pixels.len() >= len {
                        ctx.publish_slice(&out, &meta, &f.pixels[..len]);
                        self.stats.published.fetch_add(1, Ordering::Relaxed);
                    }
                    let _ = pool.try_send(f.pixels);
                }
            }
        }
        let dropped = self.stats.dropped();
        ctx.count_dropped(dropped - self.dropped_reported);
        self.dropped_reported = dropped;
        Ok(())
    }
}
