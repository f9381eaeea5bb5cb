//! The bus over real iceoryx2 shared memory, between threads and between processes.

use robotx_bus::testing::{PingFixed, PingSlice, PongFixed, PongSlice, Probe, fnv1a, pattern};
use robotx_bus::{Bus, BusConfig, CleanupGuard, wall_clock};
use robotx_msgs::{NavState, Pose2, Stamp, topic};
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn peer(args: &[&str]) -> std::process::Child {
    let mut child = Command::new(env!("CARGO_BIN_EXE_robotx-bus-peer"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("spawn peer");
    let mut line = String::new();
    BufReader::new(child.stdout.as_mut().expect("stdout")).read_line(&mut line).expect("peer ready line");
    assert_eq!(line.trim(), "ready", "peer did not start");
    child
}

fn wait_for<T>(timeout: Duration, mut f: impl FnMut() -> Option<T>) -> Option<T> {
    let t0 = Instant::now();
    while t0.elapsed() < timeout {
        if let Some(v) = f() {
            return Some(v);
        }
        std::thread::sleep(Duration::from_micros(100));
    }
    None
}

#[test]
fn two_processes_exchange_one_mebibyte_slices() {
    let cfg = BusConfig::unique();
    let _clean = CleanupGuard(cfg.clone());
    let bus = Bus::new(&cfg, "parent").unwrap();
    let mut ping = bus.slice_publisher::<PingSlice>(false).unwrap();
    let mut pong = bus.slice_subscriber::<PongSlice>().unwrap();
    let mut ping_f = bus.publisher::<PingFixed>(false).unwrap();
    let mut pong_f = bus.subscriber::<PongFixed>().unwrap();
    const N: u64 = 20;
    const LEN: usize = 1 << 20;
    let mut child = peer(&["echo", &cfg.prefix, &(N + 1).to_string()]);

    for seq in 0..N {
        let f = pattern(seq);
        let buf: Vec<u8> = (0..LEN).map(&f).collect();
        let probe = Probe { seq, checksum: fnv1a(&buf) };
        ping.send_with(wall_clock(), &probe, LEN, |d| d.copy_from_slice(&buf)).unwrap();
        let got = wait_for(Duration::from_secs(10), || {
            let mut r = None;
            pong.drain_with_envelope(|_, p, data| r = Some((*p, data.len(), fnv1a(data)))).unwrap();
            r
        })
        .expect("no echo within 10 s");
        assert_eq!(got.0.seq, seq);
        assert_eq!(got.0.checksum, probe.checksum, "the peer saw a corrupted slice");
        assert_eq!(got.1, LEN);
        assert_eq!(got.2, probe.checksum, "the echo came back corrupted");
    }
    ping_f.send(wall_clock(), &Probe { seq: 99, checksum: 7 }).unwrap();
    let p = wait_for(Duration::from_secs(10), || pong_f.take().unwrap()).expect("fixed echo");
    assert_eq!(p, Probe { seq: 99, checksum: 7 });
    assert_eq!(pong.missed(), 0);
    drop(child.stdin.take()); // we have every echo: the peer may exit
    let status = child.wait().unwrap();
    assert!(status.success());
}

#[test]
fn prefixes_isolate_runs_and_cleanup_removes_their_files() {
    let a = BusConfig::unique();
    let b = BusConfig::unique();
    {
        let bus_a = Bus::new(&a, "a").unwrap();
        let bus_b = Bus::new(&b, "b").unwrap();
        let mut pa = bus_a.publisher::<topic::NavState>(false).unwrap();
        let mut sa = bus_a.subscriber::<topic::NavState>().unwrap();
        let mut sb = bus_b.subscriber::<topic::NavState>().unwrap();
        let nav =
            NavState { stamp: Stamp(1), pose: Pose2 { x: 3.0, y: 4.0, yaw: 0.5 }, valid: true, ..Default::default() };
        pa.send(Stamp(1), &nav).unwrap();
        let got = sa.take_with_envelope().unwrap().expect("same run receives");
        assert_eq!(got.1, nav);
        assert_eq!(got.0.stamp, Stamp(1));
        assert!(sb.take().unwrap().is_none(), "another run must not see it");
        let shm_a = std::fs::read_dir("/dev/shm")
            .unwrap()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().starts_with(&a.prefix))
            .count();
        assert!(shm_a > 0, "a live run has shared memory under its prefix");
    }
    a.cleanup();
    b.cleanup();
    for dir in ["/dev/shm", "/tmp/iceoryx2"] {
        let left: Vec<_> = walk(std::path::Path::new(dir))
            .into_iter()
            .filter(|p| {
                p.file_name().is_some_and(|n| {
                    let n = n.to_string_lossy();
                    n.starts_with(&a.prefix) || n.starts_with(&b.prefix)
                })
            })
            .collect();
        assert!(left.is_empty(), "left behind: {left:?}");
    }
}

fn walk(dir: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    if let Ok(rd) = std::fs::read_dir(dir) {
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                out.extend(walk(&p));
            }
            out.push(p);
        }
    }
    out
}

#[test]
fn a_full_subscriber_queue_drops_the_oldest_and_counts_it() {
    let cfg = BusConfig::unique();
    let _clean = CleanupGuard(cfg.clone());
    let bus = Bus::new(&cfg, "q").unwrap();
    let mut p = bus.publisher::<topic::Heartbeat>(false).unwrap();
    let mut s = bus.subscriber::<topic::Heartbeat>().unwrap();
    // Gaps count from a subscriber's first contact with a publisher.
    p.send(Stamp(0), &robotx_msgs::Heartbeat::default()).unwrap();
    assert_eq!(s.drain_with_envelope(|_, _| {}).unwrap(), 1);
    let depth = <topic::Heartbeat as robotx_msgs::Topic>::DEPTH;
    let n = depth as u64 + 10;
    for i in 1..=n {
        let hb = robotx_msgs::Heartbeat { stamp: Stamp(i as i64), seq: i, ..Default::default() };
        p.send(Stamp(i as i64), &hb).unwrap();
    }
    let mut seqs = Vec::new();
    s.drain_with_envelope(|_, m| seqs.push(m.seq)).unwrap();
    assert_eq!(seqs.len(), depth);
    assert_eq!(seqs.first(), Some(&11), "the oldest were overwritten");
    assert_eq!(s.missed(), 10);
}
