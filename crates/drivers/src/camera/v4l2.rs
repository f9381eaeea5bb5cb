//! The V4L2 source, through the `v4l` crate: a capture thread that owns the device, streams
//! memory-mapped buffers, converts each to RGB8 ([`super::convert`]) and hands it to the node.
//!
//! - **Open** (synchronously, so a wrong path or device is an error at start): the device must
//!   offer video capture and streaming; the first of RGB3, YUYV and GREY it lists is asked for
//!   at the configured size, and a device that gives another size is refused; the frame rate
//!   is asked for and a refusal only logged.
//! - **Stamps**: V4L2 stamps a buffer on `CLOCK_MONOTONIC`; its age on that clock is taken
//!   from the run clock's now, so the stamp is on the run clock whatever the host's UTC does.
//!   A stamp older than a second or from the future (a driver that does not stamp) falls back
//!   to the time the buffer was dequeued.
//! - **Losses**: a gap in the driver's sequence counter is counted (frames the driver
//!   dropped); a short buffer is refused and counted. The node publishes the newest frame
//!   waiting and counts the older ones as late; when two wait already (the node has stopped
//!   taking them) a new one is dropped and counted the same way.
//! - **Unplug**: a stream error closes the device; it is reopened every `reconnect_s` until it
//!   comes back or the driver is dropped. Each change is logged once.

use super::convert::{SourceFormat, to_rgb8};
use super::{CameraConfig, CameraStats, Frame};
use crossbeam_channel::{Receiver, Sender, TrySendError};
use robotx_bus::RunClock;
use robotx_msgs::Stamp;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;
use v4l::buffer::Type;
use v4l::capability::Flags;
use v4l::io::traits::CaptureStream;
use v4l::prelude::*;
use v4l::video::Capture;
use v4l::video::capture::Parameters;
use v4l::{Format, FourCC};

/// `V4L2_CID_EXPOSURE_ABSOLUTE`: exposure in units of 100 us.
const CID_EXPOSURE_ABSOLUTE: u32 = 0x009a_0902;
/// `V4L2_CID_GAIN`.
const CID_GAIN: u32 = 0x0098_0913;

/// Why the device could not be used.
#[derive(Debug, thiserror::Error)]
pub enum V4l2Error {
    /// Opening the device node failed.
    #[error("{path}: cannot open: {source}")]
    Open {
        /// The device node.
        path: PathBuf,
        /// The error.
        source: io::Error,
    },
    /// It answers no V4L2 capability query: not a V4L2 device.
    #[error("{path}: not a V4L2 device ({source})")]
    NotV4l2 {
        /// The device node.
        path: PathBuf,
        /// The query's error.
        source: io::Error,
    },
    /// It is a V4L2 device without streaming video capture (a metadata node, an output).
    #[error("{path}: {card} ({driver}) has no streaming video capture")]
    NotCapture {
        /// The device node.
        path: PathBuf,
        /// The card's name.
        card: String,
        /// The kernel driver.
        driver: String,
    },
    /// None of the formats it lists is one this driver converts.
    #[error("{path}: offers {offered}; this driver takes RGB3, YUYV or GREY")]
    Format {
        /// The device node.
        path: PathBuf,
        /// The formats it lists.
        offered: String,
    },
    /// It gives another size than the one asked for (the calibration's).
    #[error("{path}: asked for {want_w}x{want_h} {fourcc}, the device gives {got_w}x{got_h} {got_fourcc}")]
    Size {
        /// The device node.
        path: PathBuf,
        /// Format asked for.
        fourcc: String,
        /// Width asked for.
        want_w: u32,
        /// Height asked for.
        want_h: u32,
        /// Width given.
        got_w: u32,
        /// Height given.
        got_h: u32,
        /// Format given.
        got_fourcc: String,
    },
    /// Another ioctl failed.
    #[error("{path}: {what}: {source}")]
    Io {
        /// The device node.
        path: PathBuf,
        /// What was being done.
        what: &'static str,
        /// The error.
        source: io::Error,
    },
}

/// What [`open`] found and set.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Opened {
    /// The card's name.
    pub card: String,
    /// The kernel driver.
    pub driver: String,
    /// The format in use.
    pub format: SourceFormat,
    /// Bytes per row in the device's buffers.
    pub stride: u32,
}

fn fourcc_name(f: FourCC) -> String {
    f.repr.iter().map(|&b| if b.is_ascii_graphic() { b as char } else { '?' }).collect()
}

/// Opens `path`, checks it is a streaming capture device and sets the format and rate.
pub fn open(path: &Path, cfg: &CameraConfig) -> Result<(Device, Opened), V4l2Error> {
    let p = || path.to_path_buf();
    let dev = Device::with_path(path).map_err(|source| V4l2Error::Open { path: p(), source })?;
    let caps = dev.query_caps().map_err(|source| V4l2Error::NotV4l2 { path: p(), source })?;
    if !caps.capabilities.contains(Flags::VIDEO_CAPTURE | Flags::STREAMING) {
        return Err(V4l2Error::NotCapture { path: p(), card: caps.card, driver: caps.driver });
    }
    let listed = dev.enum_formats().map_err(|source| V4l2Error::Io { path: p(), what: "listing formats", source })?;
    let format = SourceFormat::ALL
        .into_iter()
        .find(|f| listed.iter().any(|d| d.fourcc.repr == f.fourcc()))
        .ok_or_else(|| V4l2Error::Format {
            path: p(),
            offered: listed.iter().map(|d| fourcc_name(d.fourcc)).collect::<Vec<_>>().join(", "),
        })?;
    let want = Format::new(cfg.width, cfg.height, FourCC::new(&format.fourcc()));
    let got =
        dev.set_format(&want).map_err(|source| V4l2Error::Io { path: p(), what: "setting the format", source })?;
    if (got.width, got.height, got.fourcc.repr) != (cfg.width, cfg.height, format.fourcc()) {
        return Err(V4l2Error::Size {
            path: p(),
            fourcc: fourcc_name(want.fourcc),
            want_w: cfg.width,
            want_h: cfg.height,
            got_w: got.width,
            got_h: got.height,
            got_fourcc: fourcc_name(got.fourcc),
        });
    }
    let fps = cfg.fps.round().max(1.0) as u32;
    if let Err(e) = dev.set_params(&Parameters::with_fps(fps)) {
        tracing::warn!(device = %path.display(), fps, error = %e, "the camera refused the frame rate; it keeps its own");
    }
    let stride = got.stride.max(cfg.width * format.bytes_per_pixel() as u32);
    Ok((dev, Opened { card: caps.card, driver: caps.driver, format, stride }))
}

/// `CLOCK_MONOTONIC` now, ns.
#[allow(clippy::unnecessary_cast)] // time_t and c_long are 32 bits on 32-bit targets.
fn monotonic_ns() -> i64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes one timespec through a valid pointer.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as i64 * 1_000_000_000 + ts.tv_nsec as i64
}

/// The run-clock stamp of a buffer stamped `buffer_ns` on `CLOCK_MONOTONIC`, seen at `now`
/// (run clock) and `mono_now` (monotonic).
pub fn buffer_stamp(now: Stamp, mono_now: i64, buffer_ns: i64) -> Stamp {
    let age = mono_now - buffer_ns;
    if (0..1_000_000_000).contains(&age) { Stamp(now.0 - age) } else { now }
}

/// A buffer's stamp, ns.
#[allow(clippy::unnecessary_cast)] // time_t is 32 bits on 32-bit targets.
fn timeval_ns(ts: v4l::timestamp::Timestamp) -> i64 {
    ts.sec as i64 * 1_000_000_000 + ts.usec as i64 * 1_000
}

/// Exposure (s) and gain as the camera reports them, 0 where it has no such control.
fn exposure_and_gain(dev: &Device) -> (f32, f32) {
    let int = |id| match dev.control(id) {
        Ok(c) => match c.value {
            v4l::control::Value::Integer(v) => Some(v),
            _ => None,
        },
        Err(_) => None,
    };
    (int(CID_EXPOSURE_ABSOLUTE).map_or(0.0, |v| v as f32 * 1e-4), int(CID_GAIN).map_or(0.0, |v| v as f32))
}

/// A started capture: its handle, the frames, and the way their buffers go back.
pub type Started = (V4l2Capture, Receiver<Frame>, Sender<Vec<u8>>);

/// The capture thread's handle; dropping it stops the thread and closes the device.
pub struct V4l2Capture {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
    opened: Opened,
}

impl V4l2Capture {
    /// Opens the device (an error here is final) and starts streaming on a thread. Frames
    /// arrive on the returned channel; their buffers go back through the returned sender.
    pub fn start(
        cfg: &CameraConfig,
        device: &Path,
        clock: RunClock,
        stats: Arc<CameraStats>,
    ) -> Result<Started, V4l2Error> {
        let (dev, opened) = open(device, cfg)?;
        tracing::info!(device = %device.display(), card = opened.card.as_str(), format = ?opened.format,
            width = cfg.width, height = cfg.height, "camera opened");
        let (tx, rx) = crossbeam_channel::bounded::<Frame>(2);
        let (pool_tx, pool_rx) = crossbeam_channel::bounded::<Vec<u8>>(4);
        let stop = Arc::new(AtomicBool::new(false));
        let (s, c, p, o) = (stop.clone(), cfg.clone(), device.to_path_buf(), opened.clone());
        let thread = std::thread::Builder::new()
            .name("camera-v4l2".into())
            .spawn(move || capture_loop(dev, o, &c, &p, &clock, &stats, &tx, &pool_rx, &s))
            .map_err(|source| V4l2Error::Io {
                path: device.to_path_buf(),
                what: "starting the capture thread",
                source,
            })?;
        Ok((Self { stop, thread: Some(thread), opened }, rx, pool_tx))
    }

    /// What was opened.
    pub fn opened(&self) -> &Opened {
        &self.opened
    }
}

impl Drop for V4l2Capture {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn capture_loop(
    mut dev: Device,
    mut opened: Opened,
    cfg: &CameraConfig,
    path: &Path,
    clock: &RunClock,
    stats: &CameraStats,
    tx: &Sender<Frame>,
    pool: &Receiver<Vec<u8>>,
    stop: &AtomicBool,
) {
    let (w, h) = (cfg.width as usize, cfg.height as usize);
    let timeout = Duration::from_secs_f64(1.0 + 2.0 / cfg.fps);
    loop {
        let r = stream(&dev, &opened, cfg, clock, stats, tx, pool, stop, (w, h), timeout);
        if stop.load(Ordering::Relaxed) {
            return;
        }
        if let Err(e) = r {
            tracing::warn!(device = %path.display(), error = %e, "camera stream lost; reopening");
        }
        stats.reconnects.fetch_add(1, Ordering::Relaxed);
        drop(dev);
        // Reopen until it is back.
        let mut logged = false;
        loop {
            let t = std::time::Instant::now();
            while t.elapsed().as_secs_f64() < cfg.reconnect_s {
                if stop.load(Ordering::Relaxed) {
                    return;
                }
                std::thread::sleep(Duration::from_millis(50));
            }
            match open(path, cfg) {
                Ok((d, o)) => {
                    tracing::info!(device = %path.display(), "camera back");
                    (dev, opened) = (d, o);
                    break;
                }
                Err(e) if !logged => {
                    tracing::warn!(device = %path.display(), error = %e, "camera not back yet");
                    logged = true;
                }
                Err(_) => {}
            }
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn stream(
    dev: &Device,
    opened: &Opened,
    cfg: &CameraConfig,
    clock: &RunClock,
    stats: &CameraStats,
    tx: &Sender<Frame>,
    pool: &Receiver<Vec<u8>>,
    stop: &AtomicBool,
    (w, h): (usize, usize),
    timeout: Duration,
) -> io::Result<()> {
    let mut s = MmapStream::with_buffers(dev, Type::VideoCapture, cfg.buffers)?;
    s.set_timeout(timeout);
    let mut last_seq: Option<u32> = None;
    let (mut exposure_s, mut gain) = exposure_and_gain(dev);
    let mut n = 0u64;
    while !stop.load(Ordering::Relaxed) {
        let (buf, meta) = match s.next() {
            Ok(x) => x,
            Err(e) if e.kind() == io::ErrorKind::TimedOut => {
                stats.timeouts.fetch_add(1, Ordering::Relaxed);
                continue;
            }
            Err(e) => return Err(e),
        };
        let (now, mono) = (clock.now(), monotonic_ns());
        if let Some(l) = last_seq {
            stats.lost.fetch_add(u64::from(meta.sequence.wrapping_sub(l).saturating_sub(1)), Ordering::Relaxed);
        }
        last_seq = Some(meta.sequence);
        let used = (meta.bytesused as usize).min(buf.len());
        let mut pixels = pool.try_recv().unwrap_or_default();
        pixels.resize(w * h * 3, 0);
        if let Err(e) = to_rgb8(opened.format, &buf[..used], opened.stride as usize, w, h, &mut pixels) {
            stats.refused.fetch_add(1, Ordering::Relaxed);
            tracing::debug!(error = %e, "camera buffer refused");
            continue;
        }
        n += 1;
        if n.is_multiple_of(30) {
            (exposure_s, gain) = exposure_and_gain(dev);
        }
        let stamp = buffer_stamp(now, mono, timeval_ns(meta.timestamp));
        let f = Frame { stamp, seq: u64::from(meta.sequence), exposure_s, gain, pixels };
        stats.frames.fetch_add(1, Ordering::Relaxed);
        match tx.try_send(f) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) => {
                stats.late.fetch_add(1, Ordering::Relaxed);
            }
            Err(TrySendError::Disconnected(_)) => return Ok(()),
        }
    }
    Ok(())
}
