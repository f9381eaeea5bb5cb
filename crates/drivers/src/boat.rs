//! The boat file: which devices this boat carries and how to reach them. One TOML table per
//! device; a table left out means the boat has no such device (its topic then comes from
//! elsewhere: the simulator, or nothing). Read and refused like every config (file, line,
//! field: `robotx-config`).
//!
//! [`nodes`] starts every driver present and returns its bus node, for `robotx run`;
//! [`check_devices`] opens each one and reports what it hears, for `robotx run --check`,
//! without moving a motor: the Roboteq gets only its set-up and zeros, never `!MG`.

use crate::camera::{CameraConfig, CameraNode};
use crate::daq::{DaqConfig, DaqReceiver, HydrophoneNode};
use crate::gnss::{GnssConfig, GnssDriver, GpsNode};
use crate::ocu::{OcuConfig, OcuLink, OcuNode};
use crate::roboteq::{RoboteqConfig, RoboteqDriver, RoboteqNode};
use crate::velodyne::{DecoderConfig, PacketDecoder, PacketPoints, VelodyneConfig, VelodyneNode};
use robotx_bus::{Node, RunClock};
use robotx_config::{Checks, Config, Range};
use serde::Deserialize;
use std::fmt;
use std::net::UdpSocket;
use std::time::{Duration, Instant};

/// The boat file.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoatConfig {
    /// The boat's name, for logs.
    pub name: String,
    /// GPS/compass on a serial port (left out: none).
    #[serde(default)]
    pub gnss: Option<GnssConfig>,
    /// The motor controller (left out: none; nothing drives the motors).
    #[serde(default)]
    pub roboteq: Option<RoboteqConfig>,
    /// The lidar (left out: none).
    #[serde(default)]
    pub velodyne: Option<VelodyneConfig>,
    /// The hydrophone DAQ (left out: none).
    #[serde(default)]
    pub daq: Option<DaqConfig>,
    /// The operator control unit's radio (left out: none; the e-stop then comes from the
    /// shore console alone).
    #[serde(default)]
    pub ocu: Option<OcuConfig>,
    /// The camera: a V4L2 device or a directory of PNG files (left out: none).
    #[serde(default)]
    pub camera: Option<CameraConfig>,
}

/// Serial baud rates a device may be set to.
const BAUD: Range = Range::new(1_200.0, 4_000_000.0);

impl Config for BoatConfig {
    const NAME: &'static str = "boat file";

    fn check(&self, c: &mut Checks) {
        if self.name.trim().is_empty() {
            c.refuse("name", "the boat has no name");
        }
        if let Some(g) = &self.gnss {
            c.under("gnss", |c| {
                if g.port.is_empty() {
                    c.refuse("port", "no serial device named");
                }
                c.range("baud", g.baud, BAUD);
                c.range("stale_after_s", g.stale_after_s, Range::new(0.05, 60.0));
                c.range("jump_margin_m", g.jump_margin_m, Range::new(0.0, 1_000.0));
                c.range("max_speed_mps", g.max_speed_mps, Range::new(0.1, 100.0));
            });
        }
        if let Some(r) = &self.roboteq {
            c.under("roboteq", |c| r.check(c));
        }
        if let Some(v) = &self.velodyne {
            c.under("velodyne", |c| {
                c.range("period_us", v.period_us, Range::new(100.0, 100_000.0));
                c.range("max_points", v.max_points, Range::new(1.0, 1_048_576.0));
                c.range("max_packets_per_tick", v.max_packets_per_tick, Range::new(1.0, 65_536.0));
            });
        }
        if let Some(d) = &self.daq {
            c.under("daq", |c| {
                c.range("samples_per_block", d.samples_per_block, Range::new(1.0, 100_000.0));
                c.range("reorder_window", d.reorder_window, Range::new(1.0, 1_024.0));
                c.range("full_scale_pa", d.full_scale_pa, Range::new(1e-3, 1e9));
                c.range("idle_ms", d.idle_ms, Range::new(1.0, 10_000.0));
            });
        }
        if let Some(o) = &self.ocu {
            c.under("ocu", |c| {
                if o.port.is_empty() {
                    c.refuse("port", "no serial device named");
                }
                c.range("baud", o.baud, BAUD);
                c.range("heartbeat_timeout_s", o.heartbeat_timeout_s, Range::new(0.2, 5.0));
            });
        }
        if let Some(cam) = &self.camera {
            c.under("camera", |c| cam.check(c));
        }
    }
}

/// Why a driver did not start.
#[derive(Debug, thiserror::Error)]
pub enum BoatError {
    /// The named device's driver refused to start.
    #[error("{device}: {reason}")]
    Start {
        /// `gnss`, `roboteq`, ...
        device: &'static str,
        /// Its error.
        reason: String,
    },
}

fn start<T, E: fmt::Display>(device: &'static str, r: Result<T, E>) -> Result<T, BoatError> {
    r.map_err(|e| BoatError::Start { device, reason: e.to_string() })
}

/// Starts every driver in the boat file and returns their nodes (stamped on `clock`). A
/// serial device that is not there yet is retried by its driver; a socket that cannot be
/// bound is an error.
pub fn nodes(boat: &BoatConfig, clock: &RunClock) -> Result<Vec<Box<dyn Node>>, BoatError> {
    let mut out: Vec<Box<dyn Node>> = Vec::new();
    if let Some(g) = &boat.gnss {
        let c = clock.clone();
        let d = start("gnss", GnssDriver::start(g, move || c.now()))?;
        out.push(Box::new(GpsNode::new(d)));
    }
    if let Some(r) = &boat.roboteq {
        let timeout = r.command_timeout();
        let d = start("roboteq", RoboteqDriver::spawn(r.clone()))?;
        out.push(Box::new(RoboteqNode::new(d, timeout)));
    }
    if let Some(v) = &boat.velodyne {
        out.push(Box::new(start("velodyne", VelodyneNode::bind(v.clone()))?));
    }
    if let Some(d) = &boat.daq {
        let (rx, blocks) = start("daq", DaqReceiver::start(d, clock.clone()))?;
        out.push(Box::new(HydrophoneNode::new(blocks, Duration::from_millis(10)).owning(rx)));
    }
    if let Some(o) = &boat.ocu {
        let (link, ch) = start("ocu", OcuLink::start(o))?;
        out.push(Box::new(OcuNode::new(ch, o.heartbeat_timeout_s).owning(link)));
    }
    if let Some(cam) = &boat.camera {
        out.push(Box::new(start("camera", CameraNode::start(cam, clock.clone()))?));
    }
    Ok(out)
}

/// One device's state as `--check` found it.
#[derive(Clone, Debug, PartialEq)]
pub struct DeviceReport {
    /// `gnss`, `roboteq`, ...
    pub device: &'static str,
    /// Opened and heard from.
    pub ok: bool,
    /// What was seen.
    pub detail: String,
}

impl fmt::Display for DeviceReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:<9} {:<4} {}", self.device, if self.ok { "ok" } else { "FAIL" }, self.detail)
    }
}

/// Polls `f` until it gives `Some` or `wait` passes.
fn within<T>(wait: Duration, mut f: impl FnMut() -> Option<T>) -> Option<T> {
    let t0 = Instant::now();
    loop {
        if let Some(v) = f() {
            return Some(v);
        }
        if t0.elapsed() >= wait {
            return None;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn check_gnss(g: &GnssConfig, wait: Duration) -> DeviceReport {
    let r = |ok, detail| DeviceReport { device: "gnss", ok, detail };
    let d = match GnssDriver::start(g, robotx_bus::wall_clock) {
        Ok(d) => d,
        Err(e) => return r(false, format!("{}: {e}", g.port)),
    };
    let heard = within(wait, || {
        let c = d.counts();
        (c.fixes > 0 || c.headings > 0).then_some(c)
    });
    let c = d.counts();
    match heard {
        Some(_) => r(
            true,
            format!("{} at {} baud: {} lines, {} fixes, {} headings", g.port, g.baud, c.lines, c.fixes, c.headings),
        ),
        None => r(
            false,
            format!(
                "{} at {} baud: no fix or heading in {:.1} s ({} lines)",
                g.port,
                g.baud,
                wait.as_secs_f64(),
                c.lines
            ),
        ),
    }
}

fn check_roboteq(cfg: &RoboteqConfig, wait: Duration) -> DeviceReport {
    let r = |ok, detail| DeviceReport { device: "roboteq", ok, detail };
    // Set-up and zeros only: the driver never sends !MG, and no command is handed to it.
    let d = match RoboteqDriver::spawn(cfg.clone()) {
        Ok(d) => d,
        Err(e) => return r(false, format!("{}: {e}", cfg.port)),
    };
    let t = within(wait, || d.telemetry().try_iter().filter(|t| t.connected && t.valid).last());
    match t {
        Some(t) => r(
            true,
            format!(
                "{}: battery {:.1} V, amps {:.1}/{:.1}, fault flags {:#06x}{}",
                cfg.port,
                t.battery_v,
                t.amps[0],
                t.amps[1],
                t.fault_flags,
                if t.malformed > 0 { format!(", {} malformed replies", t.malformed) } else { String::new() }
            ),
        ),
        None => r(false, format!("{}: no valid telemetry in {:.1} s", cfg.port, wait.as_secs_f64())),
    }
}

/// Listens on `bind` for `wait`: datagrams counted, and those `valid` takes (the driver's own
/// decoder) counted apart, so a wrong model or a stranger on the port fails the check.
fn check_udp(
    device: &'static str,
    bind: std::net::SocketAddr,
    wait: Duration,
    mut valid: impl FnMut(&[u8]) -> bool,
) -> DeviceReport {
    let r = |ok, detail| DeviceReport { device, ok, detail };
    let s = match UdpSocket::bind(bind) {
        Ok(s) => s,
        Err(e) => return r(false, format!("{bind}: {e}")),
    };
    let _ = s.set_read_timeout(Some(Duration::from_millis(50)));
    let mut buf = vec![0u8; 65_536];
    let (mut n, mut good) = (0u64, 0u64);
    let t0 = Instant::now();
    while t0.elapsed() < wait {
        if let Ok((len, _)) = s.recv_from(&mut buf) {
            n += 1;
            good += u64::from(valid(&buf[..len]));
        }
    }
    r(good > 0, format!("{bind}: {n} datagrams, {good} decoded, in {:.1} s", wait.as_secs_f64()))
}

fn check_ocu(o: &OcuConfig, wait: Duration) -> DeviceReport {
    let r = |ok, detail| DeviceReport { device: "ocu", ok, detail };
    let (link, _ch) = match OcuLink::start(o) {
        Ok(l) => l,
        Err(e) => return r(false, format!("{}: {e}", o.port)),
    };
    let s = link.stats().clone();
    let heard = within(wait, || (s.sentences.load(std::sync::atomic::Ordering::Relaxed) > 0).then_some(()));
    let (n, bad) =
        (s.sentences.load(std::sync::atomic::Ordering::Relaxed), s.refused.load(std::sync::atomic::Ordering::Relaxed));
    r(heard.is_some(), format!("{} at {} baud: {n} sentences, {bad} refused", o.port, o.baud))
}

fn check_camera(cam: &CameraConfig, wait: Duration) -> DeviceReport {
    let r = |ok, detail| DeviceReport { device: "camera", ok, detail };
    let (w, h) = (cam.width, cam.height);
    if let Some(dir) = &cam.files {
        let mut seq = match crate::camera::FileSequence::open(dir, w, h, false) {
            Ok(s) => s,
            Err(e) => return r(false, e.to_string()),
        };
        let n = seq.files().len();
        let mut buf = vec![0u8; w as usize * h as usize * 3];
        return match seq.next_into(&mut buf) {
            Some(Ok(_)) => r(true, format!("{}: {n} PNG files, the first {w}x{h}", dir.display())),
            Some(Err(e)) => r(false, format!("{n} PNG files; the first: {e}")),
            None => r(false, format!("{}: no frame", dir.display())),
        };
    }
    let Some(dev) = &cam.device else { return r(false, "no device and no files".into()) };
    check_v4l2(cam, dev, wait)
}

#[cfg(not(feature = "v4l2"))]
fn check_v4l2(_cam: &CameraConfig, dev: &std::path::Path, _wait: Duration) -> DeviceReport {
    let e = crate::camera::CameraError::NoV4l2(dev.to_path_buf());
    DeviceReport { device: "camera", ok: false, detail: e.to_string() }
}

#[cfg(feature = "v4l2")]
fn check_v4l2(cam: &CameraConfig, dev: &std::path::Path, wait: Duration) -> DeviceReport {
    use std::sync::atomic::Ordering::Relaxed;
    let r = |ok, detail| DeviceReport { device: "camera", ok, detail };
    let (w, h) = (cam.width, cam.height);
    let stats = std::sync::Arc::new(crate::camera::CameraStats::default());
    let (cap, frames, _pool) = match crate::camera::V4l2Capture::start(cam, dev, RunClock::wall(), stats.clone()) {
        Ok(x) => x,
        Err(e) => return r(false, e.to_string()),
    };
    let o = cap.opened().clone();
    let got = frames.recv_timeout(wait).is_ok();
    drop(cap);
    r(
        got,
        format!(
            "{}: {} ({}), {w}x{h} {:?}: {}",
            dev.display(),
            o.card,
            o.driver,
            o.format,
            if got {
                format!("{} frames in the wait, {} lost", stats.frames.load(Relaxed), stats.lost.load(Relaxed))
            } else {
                format!("no frame in {:.1} s", wait.as_secs_f64())
            }
        ),
    )
}

/// Opens every device in the boat file at once and reports what each gave within `wait`.
pub fn check_devices(boat: &BoatConfig, wait: Duration) -> Vec<DeviceReport> {
    std::thread::scope(|s| {
        let mut jobs = Vec::new();
        if let Some(g) = &boat.gnss {
            jobs.push(s.spawn(move || check_gnss(g, wait)));
        }
        if let Some(r) = &boat.roboteq {
            jobs.push(s.spawn(move || check_roboteq(r, wait)));
        }
        if let Some(v) = &boat.velodyne {
            let bind = std::net::SocketAddr::new(v.bind, v.data_port);
            let dec = PacketDecoder::new(DecoderConfig { model: v.model, min_range_m: v.min_range_m });
            let mut points = PacketPoints::new();
            jobs.push(s.spawn(move || check_udp("velodyne", bind, wait, |d| dec.decode(d, &mut points).is_ok())));
        }
        if let Some(d) = &boat.daq {
            jobs.push(s.spawn(move || check_udp("daq", d.bind, wait, |b| crate::daq::wire::decode(b).is_ok())));
        }
        if let Some(o) = &boat.ocu {
            jobs.push(s.spawn(move || check_ocu(o, wait)));
        }
        if let Some(c) = &boat.camera {
            jobs.push(s.spawn(move || check_camera(c, wait)));
        }
        jobs.into_iter()
            .map(|j| match j.join() {
                Ok(r) => r,
                Err(_) => DeviceReport { device: "?", ok: false, detail: "the check panicked".into() },
            })
            .collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_boat_file_is_read_and_refused_with_line_and_field() {
        let b = BoatConfig::from_toml_str(include_str!("../../../data/boats/wamv.toml")).unwrap();
        assert_eq!(b.name, "WAM-V");
        assert!(b.gnss.is_some() && b.roboteq.is_some() && b.velodyne.is_some() && b.daq.is_some() && b.ocu.is_some());
        assert!(b.camera.as_ref().is_some_and(|c| c.device.is_some() && (c.width, c.height) == (1280, 720)));
        let e = BoatConfig::from_toml_str("name = \"x\"\n[camera]\nwidth = 1280\n").unwrap_err().to_string();
        assert!(e.contains("camera.device"), "{e}");
        let e = BoatConfig::from_toml_str("name = \"x\"\n[ocu]\nport = \"/dev/ttyUSB1\"\nbaud = 9\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 4") && e.contains("ocu.baud"), "{e}");
        let e = BoatConfig::from_toml_str("name = \"x\"\n[roboteq]\nprot = \"/dev/x\"\n").unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("prot"), "{e}");
    }
}
