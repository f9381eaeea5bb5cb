//! The bus node: a Velodyne's UDP packets in, rotations out on `sensors/lidar`, written in
//! place into the loaned sample.
//!
//! Reading without blocking the executor: both sockets are non-blocking and the node ticks on
//! a short period (1 ms by default). Each tick drains the position socket, then the data
//! socket (at most [`VelodyneConfig::max_packets_per_tick`], so a flood cannot hold the
//! thread), and returns; the kernel's receive buffer holds what arrives between ticks (an
//! HDL-32E's 1808 packets a second are two or three a tick). No wait is ever made in the node,
//! so it runs the same under `LockStep` and `Realtime`, and the reference time of a packet is
//! the tick's `ctx.now()`, never the wall clock.
//!
//! Zero copy: the node keeps one open loan of `sensors/lidar` ([`Context::loan_slice`]; a
//! shared-memory sample under `Realtime`) and the [`FrameAssembler`] writes every point of the
//! open rotation straight into it ([`FrameAssembler::push_into`]); when the azimuth passes the
//! cut, the sample is sent with its count ([`Context::send_loan`]) and the next loan opened.
//! What is copied: each datagram from the kernel into the socket buffer (1206 bytes), and each
//! decoded packet's points (384 at most, from a 9 kB scratch that stays in cache) once into the
//! loan with their rotation-relative time. A rotation is never assembled elsewhere and never
//! copied whole.
//!
//! Losses go to the node's drop count on `system/health` ([`Context::count_dropped`]): packets
//! refused, missing (timestamp gaps) or out of order, open rotations discarded by a restart,
//! and rotations that could not be sent (no loan). Points past the loan's end (and those of a
//! rotation without a loan) are counted in [`FrameStats::overflow_points`] and warned about once.

use super::driver::{recv_buffer, set_recv_buffer};
use super::frame::{FrameAssembler, FrameConfig, FrameStats, RotationBuffer, TimeSync};
use super::model::VelodyneModel;
use super::{DATA_PORT, POSITION_PORT};
use robotx_bus::{BusError, Context, Node, NodeError, Setup, SliceOutput};
use robotx_msgs::{FixedStr, LidarPoint, LidarScanMeta, Mount, SliceTopic, topic};
use serde::Deserialize;
use std::io;
use std::net::{IpAddr, Ipv4Addr, SocketAddr, UdpSocket};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Largest datagram read: a longer one arrives cut to this and is refused for its length.
const RECV_LEN: usize = 2048;

/// The node's settings (the boat file's `velodyne` section).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VelodyneConfig {
    /// The sensor: `vlp16`, `vlp32c` or `hdl32e` (the packets' product byte is not trusted).
    pub model: VelodyneModel,
    /// Address the sockets bind to (an interface's address, or 0.0.0.0 for all).
    pub bind: IpAddr,
    /// Data packets' UDP port (0: any free port, for tests).
    pub data_port: u16,
    /// Position packets' UDP port; `None` listens to data only.
    pub position_port: Option<u16>,
    /// Only datagrams from this address are taken (two sensors on one port); `None`: all.
    pub sensor_ip: Option<IpAddr>,
    /// Where a rotation starts, degrees clockwise from forward (Velodyne's azimuth).
    pub cut_azimuth_deg: f32,
    /// Returns nearer than this are dropped (the hull, spray), m.
    pub min_range_m: f32,
    /// Where packet times come from: `auto`, `utc` or `free_running`.
    pub time_sync: TimeSync,
    /// The sensor on the hull.
    pub mount: Mount,
    /// Frame name written in each rotation (24 bytes at most).
    pub frame_id: FixedStr<24>,
    /// Receive buffer asked of the kernel for the data socket, bytes (granted up to
    /// `net.core.rmem_max`): what arrives while the node is not running.
    pub recv_buffer_bytes: usize,
    /// Tick period, µs: how long a packet may wait in the kernel before it is read.
    pub period_us: u64,
    /// Data packets read in one tick at most.
    pub max_packets_per_tick: usize,
    /// Points one rotation holds (the loan's length); more are dropped and counted. The
    /// default is the topic's reservation, 65,536: an HDL-32E at 10 Hz sends about 44,000.
    pub max_points: usize,
}

impl Default for VelodyneConfig {
    fn default() -> Self {
        VelodyneConfig {
            model: VelodyneModel::Vlp16,
            bind: IpAddr::V4(Ipv4Addr::UNSPECIFIED),
            data_port: DATA_PORT,
            position_port: Some(POSITION_PORT),
            sensor_ip: None,
            cut_azimuth_deg: 0.0,
            min_range_m: 0.3,
            time_sync: TimeSync::Auto,
            mount: Mount::default(),
            frame_id: FixedStr::truncated("velodyne"),
            recv_buffer_bytes: 4 << 20,
            period_us: 1000,
            max_packets_per_tick: 1024,
            max_points: topic::LidarScan::INITIAL_LEN,
        }
    }
}

impl VelodyneConfig {
    /// The assembler's settings.
    pub fn frame(&self) -> FrameConfig {
        let mut f = FrameConfig::new(self.model);
        f.decoder.min_range_m = self.min_range_m;
        f.cut_azimuth_deg = self.cut_azimuth_deg;
        f.time_sync = self.time_sync;
        f.mount = self.mount;
        f.frame_id = self.frame_id;
        f.max_points = self.max_points;
        f
    }
}

/// The node's counters.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct VelodyneStats {
    /// The assembler's.
    pub frame: FrameStats,
    /// Data datagrams read.
    pub data_datagrams: u64,
    /// Position datagrams read.
    pub position_datagrams: u64,
    /// Datagrams from another address than `sensor_ip`, ignored.
    pub foreign: u64,
    /// Rotations published.
    pub published: u64,
    /// Rotations finished but not published (the loan failed).
    pub unsent: u64,
    /// Socket errors other than "nothing to read".
    pub socket_errors: u64,
}

impl VelodyneStats {
    /// What counts as dropped on `system/health`.
    fn losses(&self) -> u64 {
        let f = &self.frame;
        f.refused + f.lost + f.out_of_order + f.restarts + self.unsent
    }
}

/// The node's counters as of its last tick, readable from another thread (a test, the boat's
/// diagnostics) while the executor owns the node.
#[derive(Clone, Debug, Default)]
pub struct StatsHandle(Arc<Mutex<VelodyneStats>>);

impl StatsHandle {
    /// The counters after the node's last tick.
    pub fn get(&self) -> VelodyneStats {
        *self.0.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn set(&self, s: VelodyneStats) {
        *self.0.lock().unwrap_or_else(|e| e.into_inner()) = s;
    }
}

/// The Velodyne node, writer of `sensors/lidar`; see the module docs.
pub struct VelodyneNode {
    cfg: VelodyneConfig,
    data: UdpSocket,
    position: Option<UdpSocket>,
    assembler: FrameAssembler,
    buf: Box<[u8; RECV_LEN]>,
    out: Option<SliceOutput<topic::LidarScan>>,
    stats: VelodyneStats,
    /// Losses already added to the drop count.
    reported: u64,
    /// The open rotation has no loan: its points are dropped, the rotation counted unsent.
    no_loan: bool,
    warned_overflow: bool,
    shared: StatsHandle,
}

impl VelodyneNode {
    /// Binds the sockets (non-blocking), so a wrong address fails here, before the run.
    pub fn bind(cfg: VelodyneConfig) -> io::Result<Self> {
        let data = UdpSocket::bind(SocketAddr::new(cfg.bind, cfg.data_port))?;
        data.set_nonblocking(true)?;
        if let Err(e) = set_recv_buffer(&data, cfg.recv_buffer_bytes) {
            tracing::warn!(error = %e, "velodyne: the receive buffer could not be set; the kernel's default stays");
        }
        let position = match cfg.position_port {
            Some(port) => {
                let s = UdpSocket::bind(SocketAddr::new(cfg.bind, port))?;
                s.set_nonblocking(true)?;
                Some(s)
            }
            None => None,
        };
        Ok(VelodyneNode {
            assembler: FrameAssembler::new(cfg.frame()),
            cfg,
            data,
            position,
            buf: Box::new([0; RECV_LEN]),
            out: None,
            stats: VelodyneStats::default(),
            reported: 0,
            no_loan: false,
            warned_overflow: false,
            shared: StatsHandle::default(),
        })
    }

    /// The data socket's address (the port chosen when bound to port 0).
    pub fn data_addr(&self) -> io::Result<SocketAddr> {
        self.data.local_addr()
    }

    /// The position socket's address, if listening.
    pub fn position_addr(&self) -> io::Result<Option<SocketAddr>> {
        self.position.as_ref().map(UdpSocket::local_addr).transpose()
    }

    /// The data socket's receive buffer as granted, bytes.
    pub fn recv_buffer_bytes(&self) -> io::Result<usize> {
        recv_buffer(&self.data)
    }

    /// Counters.
    pub fn stats(&self) -> VelodyneStats {
        VelodyneStats { frame: self.assembler.stats(), ..self.stats }
    }

    /// A handle on the counters, updated at the end of every tick.
    pub fn stats_handle(&self) -> StatsHandle {
        self.shared.clone()
    }

    /// The settings.
    pub fn config(&self) -> &VelodyneConfig {
        &self.cfg
    }
}

/// The open loan of `sensors/lidar` as the assembler's rotation buffer, for one tick.
struct Loaned<'c, 'a> {
    ctx: &'c mut Context<'a>,
    out: SliceOutput<topic::LidarScan>,
    len: usize,
    no_loan: &'c mut bool,
    stats: &'c mut VelodyneStats,
}

impl RotationBuffer for Loaned<'_, '_> {
    fn points_mut(&mut self) -> &mut [LidarPoint] {
        if *self.no_loan {
            return &mut [];
        }
        match self.ctx.loan_slice(&self.out, self.len) {
            Some(s) => s,
            None => {
                // Counted by the context; this rotation is lost, the next one tries again.
                *self.no_loan = true;
                &mut []
            }
        }
    }

    fn rotation(&mut self, meta: &LidarScanMeta) {
        if std::mem::take(self.no_loan) {
            self.stats.unsent += 1;
            tracing::warn!(seq = meta.seq, "velodyne: a rotation had no loan and is not published");
            return;
        }
        self.ctx.send_loan(&self.out, meta, meta.points as usize);
        self.stats.published += 1;
    }
}

impl Node for VelodyneNode {
    fn name(&self) -> &str {
        "velodyne"
    }

    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        self.out = Some(s.publish_slice::<topic::LidarScan>()?);
        s.period(Duration::from_micros(self.cfg.period_us.max(1)));
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let Some(out) = self.out else { return Err("velodyne node not set up".into()) };
        let now = ctx.now();
        let mut failure: Option<io::Error> = None;
        if let Some(pos) = &self.position {
            loop {
                match pos.recv_from(&mut self.buf[..]) {
                    Ok((n, from)) => {
                        if self.cfg.sensor_ip.is_some_and(|ip| ip != from.ip()) {
                            self.stats.foreign += 1;
                            continue;
                        }
                        self.stats.position_datagrams += 1;
                        // A corrupt packet is counted by the assembler.
                        let _ = self.assembler.push_position(&self.buf[..n]);
                    }
                    Err(e) if e.kind() == io::ErrorKind::WouldBlock => break,
                    Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                    Err(e) => {
                        self.stats.socket_errors += 1;
                        failure = Some(e);
                        break;
                    }
                }
            }
        }
        let mut rot = Loaned { ctx, out, len: self.cfg.max_points, no_loan: &mut self.no_loan, stats: &mut self.stats };
        let mut read = 0;
        while read < self.cfg.max_packets_per_tick {
            match self.data.recv_from(&mut self.buf[..]) {
                Ok((n, from)) => {
                    read += 1;
                    if self.cfg.sensor_ip.is_some_and(|ip| ip != from.ip()) {
                        rot.stats.foreign += 1;
                        continue;
                    }
                    rot.stats.data_datagrams += 1;
                    if let Err(e) = self.assembler.push_into(&self.buf[..n], now, &mut rot) {
                        // Counted by the assembler (refused), reported below as a drop.
                        tracing::debug!(error = %e, len = n, "velodyne: packet refused");
                    }
                }
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => break,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => {
                    rot.stats.socket_errors += 1;
                    failure = Some(e);
                    break;
                }
            }
        }
        let stats = self.stats();
        let losses = stats.losses();
        ctx.count_dropped(losses - self.reported);
        self.reported = losses;
        self.shared.set(stats);
        if stats.frame.overflow_points > 0 && !self.warned_overflow {
            self.warned_overflow = true;
            tracing::warn!(
                max_points = self.cfg.max_points,
                "velodyne: a rotation has more points than max_points; the excess is dropped and counted"
            );
        }
        match failure {
            // An error on a UDP socket (an ICMP report, say) is the tick's error; the socket
            // stays and the next tick reads on.
            Some(e) => Err(Box::new(e)),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_config_reads_from_toml_with_defaults_and_refuses_unknown_keys() {
        assert_eq!(toml::from_str::<VelodyneConfig>("").unwrap(), VelodyneConfig::default());
        let c: VelodyneConfig = toml::from_str(
            "model = \"hdl32e\"\nsensor_ip = \"192.168.1.201\"\ncut_azimuth_deg = 180.0\n\
             time_sync = \"free_running\"\nframe_id = \"lidar_top\"\n\
             [mount]\nx = 1.2\ny = 0.0\nz = 1.9\nroll = 0.0\npitch = 0.01\nyaw = 0.0\n",
        )
        .unwrap();
        assert_eq!(c.model, VelodyneModel::Hdl32e);
        assert_eq!(c.sensor_ip, Some("192.168.1.201".parse().unwrap()));
        assert_eq!((c.data_port, c.position_port, c.max_points), (2368, Some(8308), 65_536));
        let f = c.frame();
        assert_eq!((f.cut_azimuth_deg, f.time_sync, f.mount.z), (180.0, TimeSync::FreeRunning, 1.9));
        assert_eq!(f.frame_id.as_str(), "lidar_top");
        assert!(toml::from_str::<VelodyneConfig>("modle = \"vlp16\"").is_err());
        assert!(toml::from_str::<VelodyneConfig>("model = \"vlp64\"").is_err());
    }
}
