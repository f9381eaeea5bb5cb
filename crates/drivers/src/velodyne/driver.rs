//! UDP: a receiver turning a live sensor's packets into rotations, and a pcap replayer.
//!
//! The receiver owns a data socket (2368) and, optionally, a position socket (8308), both plain
//! `std::net` sockets. Each [`VelodyneDriver::poll`] drains the position socket (it never
//! blocks on it) and waits up to the poll timeout for one data packet, which goes to the
//! [`FrameAssembler`] with the runtime's clock as reference; finished rotations go to the sink.
//! One thread, no allocation per packet. The data socket asks the kernel for a large receive
//! buffer: an HDL-32E sends 1808 packets a second, and the default buffer (about 200 kB, some
//! 90 packets) overflows in a 50 ms stall.

use super::frame::{FrameAssembler, FrameConfig, FrameSink};
use super::model::VelodyneModel;
use super::{DATA_PORT, POSITION_PORT};
use crate::pcap::{PcapError, PcapReader};
use robotx_msgs::Stamp;
use std::io::{self, Read};
use std::net::{IpAddr, Ipv4Addr, Ipv6Addr, SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};
use thiserror::Error;

/// Largest datagram read: a longer one arrives cut to this and is refused for its length.
const RECV_LEN: usize = 2048;

/// Where and how to listen.
#[derive(Clone, Debug, PartialEq)]
pub struct DriverConfig {
    /// Assembly.
    pub frame: FrameConfig,
    /// Data socket address (default 0.0.0.0:2368).
    pub data_addr: SocketAddr,
    /// Position socket address (default 0.0.0.0:8308); `None` listens to data only.
    pub position_addr: Option<SocketAddr>,
    /// Only datagrams from this address are taken (two sensors on one port); `None` takes all.
    pub sensor_ip: Option<IpAddr>,
    /// Receive buffer asked of the kernel for the data socket, bytes (it grants at most
    /// `net.core.rmem_max`).
    pub recv_buffer_bytes: usize,
    /// Longest wait in one poll.
    pub poll_timeout: Duration,
}

impl DriverConfig {
    /// Defaults for a model: the standard ports on all interfaces, a 4 MiB buffer, 100 ms polls.
    pub fn new(model: VelodyneModel) -> Self {
        let any = IpAddr::V4(Ipv4Addr::UNSPECIFIED);
        DriverConfig {
            frame: FrameConfig::new(model),
            data_addr: SocketAddr::new(any, DATA_PORT),
            position_addr: Some(SocketAddr::new(any, POSITION_PORT)),
            sensor_ip: None,
            recv_buffer_bytes: 4 << 20,
            poll_timeout: Duration::from_millis(100),
        }
    }
}

/// Socket counters (the assembler counts packets and rotations).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DriverStats {
    /// Data datagrams received.
    pub data_datagrams: u64,
    /// Position datagrams received.
    pub position_datagrams: u64,
    /// Datagrams from another address than `sensor_ip`, ignored.
    pub foreign: u64,
}

/// A live sensor's receiver.
#[derive(Debug)]
pub struct VelodyneDriver {
    data: UdpSocket,
    position: Option<UdpSocket>,
    sensor_ip: Option<IpAddr>,
    assembler: FrameAssembler,
    buf: Box<[u8; RECV_LEN]>,
    stats: DriverStats,
}

/// The host's UTC clock as a stamp (ns since the Unix epoch).
pub fn system_clock() -> Stamp {
    let ns = SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_nanos());
    Stamp(ns.min(i64::MAX as u128) as i64)
}

impl VelodyneDriver {
    /// Binds the sockets.
    pub fn bind(cfg: DriverConfig) -> io::Result<Self> {
        let data = UdpSocket::bind(cfg.data_addr)?;
        set_recv_buffer(&data, cfg.recv_buffer_bytes)?;
        data.set_read_timeout(Some(cfg.poll_timeout.max(Duration::from_millis(1))))?;
        let position = match cfg.position_addr {
            Some(a) => {
                let s = UdpSocket::bind(a)?;
                s.set_nonblocking(true)?;
                Some(s)
            }
            None => None,
        };
        Ok(VelodyneDriver {
            data,
            position,
            sensor_ip: cfg.sensor_ip,
            assembler: FrameAssembler::new(cfg.frame),
            buf: Box::new([0; RECV_LEN]),
            stats: DriverStats::default(),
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

    /// The assembler (its counters, its clock's anchor).
    pub fn assembler(&self) -> &FrameAssembler {
        &self.assembler
    }

    /// Socket counters.
    pub fn stats(&self) -> DriverStats {
        self.stats
    }

    /// Drains the position socket, then waits up to the poll timeout for a data packet and
    /// assembles it, `now` giving the reference time. True when a data packet came.
    pub fn poll<S: FrameSink + ?Sized>(&mut self, sink: &mut S, now: &mut dyn FnMut() -> Stamp) -> io::Result<bool> {
        if let Some(pos) = &self.position {
            loop {
                match pos.recv_from(&mut self.buf[..]) {
                    Ok((n, from)) => {
                        if self.sensor_ip.is_some_and(|ip| ip != from.ip()) {
                            self.stats.foreign += 1;
                            continue;
                        }
                        self.stats.position_datagrams += 1;
                        // A corrupt packet is counted by the assembler.
                        let _ = self.assembler.push_position(&self.buf[..n]);
                    }
                    Err(e) if e.kind() == io::ErrorKind::WouldBlock => break,
                    Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                    Err(e) => return Err(e),
                }
            }
        }
        match self.data.recv_from(&mut self.buf[..]) {
            Ok((n, from)) => {
                if self.sensor_ip.is_some_and(|ip| ip != from.ip()) {
                    self.stats.foreign += 1;
                    return Ok(false);
                }
                self.stats.data_datagrams += 1;
                // A refused packet is counted by the assembler.
                let _ = self.assembler.push(&self.buf[..n], now(), sink);
                Ok(true)
            }
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut | io::ErrorKind::Interrupted
                ) =>
            {
                Ok(false)
            }
            Err(e) => Err(e),
        }
    }

    /// Polls until `stop` is set (checked at least every poll timeout) or a socket fails.
    pub fn run<S: FrameSink + ?Sized>(
        &mut self,
        sink: &mut S,
        now: &mut dyn FnMut() -> Stamp,
        stop: &AtomicBool,
    ) -> io::Result<()> {
        while !stop.load(Ordering::Relaxed) {
            self.poll(sink, now)?;
        }
        Ok(())
    }
}

#[cfg(unix)]
pub(crate) fn set_recv_buffer(sock: &UdpSocket, bytes: usize) -> io::Result<()> {
    use std::os::fd::AsRawFd;
    let v = bytes.min(i32::MAX as usize) as libc::c_int;
    // SAFETY: setsockopt reads size_of::<c_int>() bytes from `v`, which lives across the call;
    // the descriptor belongs to `sock`, open for the call.
    let r = unsafe {
        libc::setsockopt(
            sock.as_raw_fd(),
            libc::SOL_SOCKET,
            libc::SO_RCVBUF,
            (&v as *const libc::c_int).cast(),
            size_of::<libc::c_int>() as libc::socklen_t,
        )
    };
    if r == 0 { Ok(()) } else { Err(io::Error::last_os_error()) }
}

#[cfg(unix)]
pub(crate) fn recv_buffer(sock: &UdpSocket) -> io::Result<usize> {
    use std::os::fd::AsRawFd;
    let mut v: libc::c_int = 0;
    let mut len = size_of::<libc::c_int>() as libc::socklen_t;
    // SAFETY: getsockopt writes at most `len` bytes into `v` and the written length into `len`,
    // both live across the call; the descriptor belongs to `sock`.
    let r = unsafe {
        libc::getsockopt(
            sock.as_raw_fd(),
            libc::SOL_SOCKET,
            libc::SO_RCVBUF,
            (&mut v as *mut libc::c_int).cast(),
            &mut len,
        )
    };
    if r == 0 { Ok(v.max(0) as usize) } else { Err(io::Error::last_os_error()) }
}

#[cfg(not(unix))]
pub(crate) fn set_recv_buffer(_: &UdpSocket, _: usize) -> io::Result<()> {
    Ok(())
}

#[cfg(not(unix))]
pub(crate) fn recv_buffer(_: &UdpSocket) -> io::Result<usize> {
    Err(io::Error::new(io::ErrorKind::Unsupported, "SO_RCVBUF is read on unix only"))
}

/// How fast a replay sends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Pacing {
    /// Back to back.
    AsFastAsPossible,
    /// At the capture's own timing divided by `speed` (1.0: real time). A speed that is not
    /// positive and finite sends back to back.
    Capture {
        /// Speed-up factor.
        speed: f64,
    },
}

/// Where a replay sends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReplayConfig {
    /// Destination of data packets.
    pub data_target: SocketAddr,
    /// Destination of position packets; `None` leaves them out.
    pub position_target: Option<SocketAddr>,
    /// Captured datagrams to this port are data packets.
    pub data_port: u16,
    /// Captured datagrams to this port are position packets.
    pub position_port: u16,
    /// Timing.
    pub pacing: Pacing,
}

impl ReplayConfig {
    /// Data packets to `data_target` in real time, position packets left out.
    pub fn new(data_target: SocketAddr) -> Self {
        ReplayConfig {
            data_target,
            position_target: None,
            data_port: DATA_PORT,
            position_port: POSITION_PORT,
            pacing: Pacing::Capture { speed: 1.0 },
        }
    }
}

/// What a replay sent.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ReplayStats {
    /// Data packets sent.
    pub data_sent: u64,
    /// Position packets sent.
    pub position_sent: u64,
    /// Datagrams to other ports (or position packets with no target), not sent.
    pub skipped: u64,
}

/// Why a replay stopped.
#[derive(Debug, Error)]
pub enum ReplayError {
    /// The capture could not be read on.
    #[error(transparent)]
    Pcap(#[from] PcapError),
    /// Sending failed.
    #[error("sending: {0}")]
    Io(#[from] io::Error),
}

/// Sends a capture's Velodyne datagrams to UDP addresses, from its current record to its end.
pub fn replay_pcap<R: Read>(reader: &mut PcapReader<R>, cfg: &ReplayConfig) -> Result<ReplayStats, ReplayError> {
    let unspecified = |a: SocketAddr| match a {
        SocketAddr::V4(_) => SocketAddr::new(IpAddr::V4(Ipv4Addr::UNSPECIFIED), 0),
        SocketAddr::V6(_) => SocketAddr::new(IpAddr::V6(Ipv6Addr::UNSPECIFIED), 0),
    };
    let socket = UdpSocket::bind(unspecified(cfg.data_target))?;
    let speed = match cfg.pacing {
        Pacing::Capture { speed } if speed.is_finite() && speed > 0.0 => Some(speed),
        _ => None,
    };
    let mut stats = ReplayStats::default();
    let mut start: Option<(Instant, Stamp)> = None;
    while let Some(d) = reader.next_udp()? {
        let port = d.dst.port();
        let target = if port == cfg.data_port {
            Some(cfg.data_target)
        } else if port == cfg.position_port {
            cfg.position_target
        } else {
            None
        };
        let Some(target) = target else {
            stats.skipped += 1;
            continue;
        };
        if let Some(speed) = speed {
            let (t0, c0) = *start.get_or_insert((Instant::now(), d.time));
            let due = t0 + Duration::from_secs_f64((d.time.secs_since(c0) / speed).max(0.0));
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            }
        }
        socket.send_to(d.payload, target)?;
        if port == cfg.data_port {
            stats.data_sent += 1;
        } else {
            stats.position_sent += 1;
        }
    }
    Ok(stats)
}
