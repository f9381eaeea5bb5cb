//! The Velodyne bus node on real loopback sockets: the sample captures replayed through it
//! onto `sensors/lidar` (LockStep, its clock following the wall), the HDL-32E capture at wire
//! speed into the lidar perception node (Realtime, iceoryx2), and garbage on the socket.

mod common;

use common::*;
use robotx_bus::{
    BusConfig, BusError, CleanupGuard, Context, ExecConfig, LockStep, Node, NodeError, Output, Realtime, Setup,
};
use robotx_drivers::pcap::PcapReader;
use robotx_drivers::velodyne::{
    DATA_PORT, FrameConfig, Pacing, ReplayConfig, StatsHandle, VelodyneConfig, VelodyneModel, VelodyneNode, replay_pcap,
};
use robotx_lidar::{LidarConfig, LidarNode};
use robotx_msgs::{LidarPoint, LidarScanMeta, NavState, NodeHealth, Pose2, Stamp, topic};
use std::cell::RefCell;
use std::net::{SocketAddr, UdpSocket};
use std::rc::Rc;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// A node on loopback ports chosen by the kernel.
fn loopback(model: VelodyneModel) -> VelodyneConfig {
    VelodyneConfig {
        model,
        bind: "127.0.0.1".parse().unwrap(),
        data_port: 0,
        position_port: Some(0),
        ..VelodyneConfig::default()
    }
}

type Published = Rc<RefCell<Vec<(LidarScanMeta, Vec<LidarPoint>)>>>;

/// A LockStep run of `node` with the published rotations recorded; its clock follows the wall
/// (so free-running stamps stay near the reference), stepping 1 ms at a time while `feed` runs
/// in a thread, until it is done and the socket has been quiet for 300 ms.
fn run_lockstep(
    node: VelodyneNode,
    feed: impl FnOnce(SocketAddr, Option<SocketAddr>) + Send + 'static,
) -> (Published, robotx_bus::NodeStats, StatsHandle) {
    let (data, position) = (node.data_addr().unwrap(), node.position_addr().unwrap());
    let handle = node.stats_handle();
    let mut ls = LockStep::new();
    ls.add(node).unwrap();
    let got: Published = Rc::default();
    let g = got.clone();
    ls.tap_slice::<topic::LidarScan>(move |_, m, p| g.borrow_mut().push((*m, p.to_vec()))).unwrap();
    let sender = std::thread::spawn(move || feed(data, position));
    let t0 = Instant::now();
    let (mut seen, mut quiet_since) = (0, Instant::now());
    loop {
        ls.run_until(Stamp(1_000_000_000 + t0.elapsed().as_nanos() as i64));
        let s = handle.get();
        let n = s.data_datagrams + s.position_datagrams + s.foreign;
        if n != seen {
            (seen, quiet_since) = (n, Instant::now());
        } else if sender.is_finished() && quiet_since.elapsed() > Duration::from_millis(300) {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(60), "the replay did not finish");
        std::thread::sleep(Duration::from_micros(200));
    }
    sender.join().unwrap();
    let stats = ls.stats("velodyne").unwrap();
    (got, stats, handle)
}

fn replay(name: &'static str, speed: f64) -> impl FnOnce(SocketAddr, Option<SocketAddr>) + Send + 'static {
    move |data, position| {
        let mut reader = PcapReader::open(capture(name)).unwrap();
        let mut rc = ReplayConfig::new(data);
        rc.position_target = position;
        rc.pacing = Pacing::Capture { speed };
        replay_pcap(&mut reader, &rc).unwrap();
    }
}

/// Capture, model, cut (degrees), full rotations of the README's table, data packets,
/// position packets.
type Case = (&'static str, VelodyneModel, f32, &'static [u32], u64, u64);

#[test]
fn the_captures_replayed_through_the_node_give_the_tables_rotations() {
    let cases: [Case; 4] = [
        (HDL32, VelodyneModel::Hdl32e, 0.0, &[43_908, 44_157, 44_150, 44_590, 44_541], 876, 100),
        (VLP16, VelodyneModel::Vlp16, 270.0, &[17_952], 84, 16),
        (VLP16, VelodyneModel::Vlp16, 0.0, &[], 84, 16),
        (VLP32, VelodyneModel::Vlp32c, 0.0, &[], 91, 9),
    ];
    for (name, model, cut, full, packets, positions) in cases {
        let mut cfg = loopback(model);
        cfg.cut_azimuth_deg = cut;
        let node = VelodyneNode::bind(cfg.clone()).unwrap();
        let granted = node.recv_buffer_bytes().unwrap();
        // Half speed: a loaded machine's test thread keeps up.
        let (got, ns, handle) = run_lockstep(node, replay(name, 0.5));
        let s = handle.get();
        let what = format!("{name} cut {cut}: {s:?}, receive buffer {granted} B");
        assert_eq!((s.data_datagrams, s.position_datagrams, s.foreign), (packets, positions, 0), "{what}");
        assert_eq!((s.frame.refused, s.frame.lost, s.frame.out_of_order, s.frame.restarts), (0, 0, 0, 0), "{what}");
        assert_eq!((s.published, s.unsent, s.frame.overflow_points), (full.len() as u64, 0, 0), "{what}");
        assert_eq!((ns.dropped, ns.errors), (0, 0), "{what}");
        let got = got.borrow();
        let counts: Vec<u32> = got.iter().map(|(m, _)| m.points).collect();
        assert_eq!(counts, full, "{what}");

        // Point for point what the assembler gives decoding the file directly.
        let mut fc = FrameConfig::new(model);
        fc.cut_azimuth_deg = cut;
        fc.max_points = cfg.max_points;
        let direct = decode(name, fc);
        assert_eq!(direct.frames.len(), got.len());
        for ((m, points), f) in got.iter().zip(&direct.frames) {
            assert_eq!(points.len(), m.points as usize);
            assert_eq!(points, &f.points, "{what}");
            assert_eq!((m.seq, m.dropped_packets, m.beams), (f.meta.seq, 0, f.meta.beams));
            // The HDL-32E capture's $GPRMC anchors both to UTC: the same stamps.
            if name == HDL32 {
                assert_eq!((m.stamp, m.stamp_end), (f.meta.stamp, f.meta.stamp_end));
            }
        }
    }
}

/// Publishes a valid, still pose at 50 Hz (the lidar node needs one).
#[derive(Default)]
struct StillNav(Option<Output<topic::NavState>>);
impl Node for StillNav {
    fn name(&self) -> &str {
        "nav"
    }
    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        self.0 = Some(s.publish::<topic::NavState>()?);
        s.period(Duration::from_millis(20));
        Ok(())
    }
    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let Some(out) = self.0 else { return Err("not set up".into()) };
        let n = NavState { stamp: ctx.now(), pose: Pose2::default(), valid: true, ..NavState::default() };
        ctx.publish(&out, &n);
        Ok(())
    }
}

/// The lidar perception node, its processed-scan count and its longest and total tick time
/// (ns; it ticks on scans only) readable from the test thread.
struct CountedLidar {
    inner: LidarNode,
    processed: Arc<AtomicU64>,
    skipped: Arc<AtomicU64>,
    max_ns: Arc<AtomicU64>,
    sum_ns: Arc<AtomicU64>,
}
impl Node for CountedLidar {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        self.inner.setup(s)
    }
    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let t0 = Instant::now();
        let r = self.inner.tick(ctx);
        let ns = t0.elapsed().as_nanos() as u64;
        self.max_ns.fetch_max(ns, Ordering::Relaxed);
        self.sum_ns.fetch_add(ns, Ordering::Relaxed);
        let (scans, skipped) = self.inner.counts();
        self.processed.store(scans, Ordering::Relaxed);
        self.skipped.store(skipped, Ordering::Relaxed);
        r
    }
}

#[test]
fn the_hdl32_capture_at_wire_speed_reaches_the_lidar_node_with_no_rotation_lost() {
    let cfg = BusConfig::unique();
    let _clean = CleanupGuard(cfg.clone());
    let monitor = robotx_bus::Bus::new(&cfg, "monitor").unwrap();
    let mut health = monitor.subscriber::<topic::Health>().unwrap();
    let mut scans = monitor.slice_subscriber::<topic::LidarScan>().unwrap();

    let node = VelodyneNode::bind(loopback(VelodyneModel::Hdl32e)).unwrap();
    let (data, position) = (node.data_addr().unwrap(), node.position_addr().unwrap());
    let vstats = node.stats_handle();
    let counter = || Arc::new(AtomicU64::new(0));
    let (processed, skipped, max_ns, sum_ns) = (counter(), counter(), counter(), counter());
    let lidar = CountedLidar {
        inner: LidarNode::new(LidarConfig::default()).unwrap(),
        processed: processed.clone(),
        skipped: skipped.clone(),
        max_ns: max_ns.clone(),
        sum_ns: sum_ns.clone(),
    };
    let mut rt = Realtime::new(cfg.clone(), ExecConfig::default());
    rt.add(node);
    rt.add(StillNav::default());
    rt.add(lidar);
    let handle = rt.start().unwrap();
    // The pose is on the bus before the first rotation.
    std::thread::sleep(Duration::from_millis(200));

    let sender = std::thread::spawn(move || {
        let mut reader = PcapReader::open(capture(HDL32)).unwrap();
        let mut rc = ReplayConfig::new(data);
        rc.position_target = position;
        rc.pacing = Pacing::Capture { speed: 1.0 };
        let t0 = Instant::now();
        let sent = replay_pcap(&mut reader, &rc).unwrap();
        (sent, t0.elapsed())
    });
    let mut seen: Vec<(LidarScanMeta, usize)> = Vec::new();
    let mut reports: Vec<NodeHealth> = Vec::new();
    let t0 = Instant::now();
    let mut done_at: Option<Instant> = None;
    loop {
        scans.drain(|m, p| seen.push((*m, p.len()))).unwrap();
        health.drain(|h| reports.push(*h)).unwrap();
        if done_at.is_none() && sender.is_finished() {
            done_at = Some(Instant::now());
        }
        // 1.5 s after the last packet: the health reports (once a second) have come.
        if done_at.is_some_and(|t| t.elapsed() > Duration::from_millis(1500)) {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(60), "the replay did not finish");
        std::thread::sleep(Duration::from_millis(2));
    }
    let (sent, took) = sender.join().unwrap();
    let stats = handle.stop();
    let by = |n: &str| stats.iter().find(|(name, _)| name == n).map(|(_, s)| *s).unwrap();
    let v = vstats.get();
    let full = [43_908u32, 44_157, 44_150, 44_590, 44_541];

    assert_eq!((sent.data_sent, sent.position_sent), (876, 100));
    assert_eq!((v.data_datagrams, v.position_datagrams), (876, 100), "{v:?}");
    assert_eq!((v.frame.refused, v.frame.lost, v.frame.restarts, v.unsent), (0, 0, 0, 0), "{v:?}");
    assert_eq!(v.published, 5, "{v:?}");
    // Every rotation published reached a subscriber whole, and the lidar node processed each.
    let counts: Vec<u32> = seen.iter().map(|(m, _)| m.points).collect();
    assert_eq!(counts, full);
    assert!(seen.iter().all(|(m, n)| m.points as usize == *n));
    assert_eq!(scans.missed(), 0);
    assert_eq!((processed.load(Ordering::Relaxed), skipped.load(Ordering::Relaxed)), (5, 0));
    let (vn, ln) = (by("velodyne"), by("lidar"));
    assert_eq!((vn.dropped, vn.errors, ln.dropped, ln.errors), (0, 0, 0, 0), "{vn:?} {ln:?}");

    let last = |n: &str| reports.iter().rev().find(|h| h.node.as_str() == n).copied();
    let vh = last("velodyne").expect("the velodyne node's health");
    assert_eq!(vh.dropped, 0);
    eprintln!(
        "wire speed: {} data + {} position packets in {:.3} s ({:.0} packets/s); velodyne ticks {}, p50 {:.1} us, \
         p99 {:.1} us, max {:.1} us; lidar scans {}, ticks {}, tick mean {:.2} ms, max {:.2} ms",
        sent.data_sent,
        sent.position_sent,
        took.as_secs_f64(),
        sent.data_sent as f64 / took.as_secs_f64(),
        vh.ticks,
        vh.tick_p50_ns as f64 * 1e-3,
        vh.tick_p99_ns as f64 * 1e-3,
        vh.max_tick_ns as f64 * 1e-3,
        processed.load(Ordering::Relaxed),
        ln.ticks,
        sum_ns.load(Ordering::Relaxed) as f64 * 1e-6 / ln.ticks.max(1) as f64,
        max_ns.load(Ordering::Relaxed) as f64 * 1e-6,
    );
    // Kept up: a rotation is processed in less than a turn (85.3 ms).
    assert!(max_ns.load(Ordering::Relaxed) < 85_000_000);
}

#[test]
fn garbage_on_the_socket_is_counted_and_skipped() {
    let mut cfg = loopback(VelodyneModel::Hdl32e);
    cfg.sensor_ip = Some("127.0.0.1".parse().unwrap());
    let node = VelodyneNode::bind(cfg).unwrap();
    // Every tenth packet is followed by garbage: cut short, random bytes, oversized, empty, a
    // broken block flag; and a datagram from another address (127.0.0.2), which is foreign.
    let feed = |data: SocketAddr, _: Option<SocketAddr>| {
        let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
        let other = UdpSocket::bind("127.0.0.2:0").unwrap();
        let mut reader = PcapReader::open(capture(HDL32)).unwrap();
        let (mut k, mut seed) = (0u64, 0x9e37_79b9_7f4a_7c15u64);
        let start = Instant::now();
        let mut first: Option<Stamp> = None;
        while let Some(d) = reader.next_udp().unwrap() {
            if d.dst.port() != DATA_PORT {
                continue;
            }
            // Half speed.
            let due = Duration::from_secs_f64(2.0 * d.time.secs_since(*first.get_or_insert(d.time)));
            if let Some(wait) = due.checked_sub(start.elapsed()) {
                std::thread::sleep(wait);
            }
            sock.send_to(d.payload, data).unwrap();
            k += 1;
            if k % 10 == 0 {
                let mut junk = d.payload.to_vec();
                match (k / 10) % 5 {
                    0 => junk.truncate(600),
                    1 => junk.iter_mut().for_each(|b| {
                        seed ^= seed << 13;
                        seed ^= seed >> 7;
                        seed ^= seed << 17;
                        *b = seed as u8;
                    }),
                    2 => junk.resize(3000, 0xFF),
                    3 => junk.clear(),
                    _ => junk[100 * 3] = 0x00,
                }
                sock.send_to(&junk, data).unwrap();
                other.send_to(d.payload, data).unwrap();
            }
        }
    };
    let (got, ns, handle) = run_lockstep(node, feed);
    let s = handle.get();
    // 876 packets, 87 junk datagrams and 87 foreign ones.
    assert_eq!((s.data_datagrams, s.foreign), (876 + 87, 87), "{s:?}");
    assert_eq!((s.frame.packets, s.frame.refused, s.frame.lost), (876 + 87, 87, 0), "{s:?}");
    assert_eq!(ns.errors, 0);
    assert_eq!(ns.dropped, 87, "the refused packets, on system/health");
    // The rotations are the clean capture's; each counts the junk it saw as dropped packets.
    let got = got.borrow();
    let counts: Vec<u32> = got.iter().map(|(m, _)| m.points).collect();
    assert_eq!(counts, [43_908, 44_157, 44_150, 44_590, 44_541]);
    let in_rotations: u32 = got.iter().map(|(m, _)| m.dropped_packets).sum();
    assert!((60..87).contains(&in_rotations), "{in_rotations} refused packets inside the five turns");
}
