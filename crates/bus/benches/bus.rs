//! Bus benchmarks.
//!
//! - `latency`: round trip to a peer process (ping of 16 B or 1 MiB, pong of 16 B), through
//!   raw iceoryx2 and through `robotx-bus`, in the same run. For 1 MiB the payload is written
//!   into shared memory before the clock starts (zero-copy: what is timed is the hand-over).
//! - `recorder`: point-cloud scans recorded to a zstd MCAP file on one core (the process is
//!   pinned to CPU 0, so the encoder and the caller share it).

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use iceoryx2::prelude::*;
use robotx_bus::log::{Backpressure, Recorder, RecorderOptions};
use robotx_bus::testing::{PingFixed, PingSlice, PongFixed, Probe, pin_to_one_core, raw};
use robotx_bus::{Bus, BusConfig, wall_clock};
use robotx_msgs::{LidarModel, LidarPoint, LidarScanMeta, Stamp, topic};
use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

struct Peer(Child, BusConfig);
impl Drop for Peer {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
        self.1.cleanup();
    }
}

fn peer(mode: &str) -> Peer {
    let cfg = BusConfig::unique();
    let mut child = Command::new(env!("CARGO_BIN_EXE_robotx-bus-peer"))
        .args(["pong", &cfg.prefix, mode])
        .stdout(Stdio::piped())
        .spawn()
        .expect("spawn peer");
    let mut line = String::new();
    BufReader::new(child.stdout.as_mut().expect("stdout")).read_line(&mut line).expect("peer ready");
    Peer(child, cfg)
}

const SLICE: usize = 1 << 20;

fn raw_config(cfg: &BusConfig) -> Config {
    let mut c = Config::default();
    c.global.prefix = FileName::new(cfg.prefix.as_bytes()).expect("prefix");
    c
}

type RawPub<T> = iceoryx2::port::publisher::Publisher<ipc::Service, T, ()>;

/// Both sides of the comparison, talking to one peer process that serves both.
struct Pair {
    _node: iceoryx2::node::Node<ipc::Service>,
    raw16: RawPub<[u64; 2]>,
    raw_slice: RawPub<[u8]>,
    raw_pong: iceoryx2::port::subscriber::Subscriber<ipc::Service, [u64; 2], ()>,
    _bus: Bus,
    bus16: robotx_bus::Publisher<PingFixed>,
    bus_slice: robotx_bus::SlicePublisher<PingSlice>,
    bus_pong: robotx_bus::Subscriber<PongFixed>,
    _peer: Peer,
}

impl Pair {
    fn new() -> Self {
        let p = peer("both");
        let node = NodeBuilder::new().config(&raw_config(&p.1)).create::<ipc::Service>().expect("node");
        let svc = |n: &str| -> ServiceName { n.try_into().expect("name") };
        let s16 =
            node.service_builder(&svc(raw::PING16)).publish_subscribe::<[u64; 2]>().open_or_create().expect("svc");
        let ss = node.service_builder(&svc(raw::PING_SLICE)).publish_subscribe::<[u8]>().open_or_create().expect("svc");
        let sp = node.service_builder(&svc(raw::PONG)).publish_subscribe::<[u64; 2]>().open_or_create().expect("svc");
        let bus = Bus::new(&p.1, "bench").expect("bus");
        Self {
            raw16: s16.publisher_builder().create().expect("pub"),
            raw_slice: ss.publisher_builder().initial_max_slice_len(SLICE).create().expect("pub"),
            raw_pong: sp.subscriber_builder().create().expect("sub"),
            bus16: bus.publisher::<PingFixed>(false).expect("pub"),
            bus_slice: bus.slice_publisher::<PingSlice>(false).expect("pub"),
            bus_pong: bus.subscriber::<PongFixed>().expect("sub"),
            _bus: bus,
            _node: node,
            _peer: p,
        }
    }

    fn raw_wait(&self) {
        while self.raw_pong.receive().expect("receive").is_none() {}
    }

    fn bus_wait(&mut self) {
        while self.bus_pong.take().expect("receive").is_none() {}
    }

    /// One round trip; for slices the payload is written before the clock starts.
    fn rtt(&mut self, bus: bool, slice: bool, i: u64) -> Duration {
        match (bus, slice) {
            (false, false) => {
                let t = Instant::now();
                self.raw16.loan_uninit().expect("loan").write_payload([i, 0]).send().expect("send");
                self.raw_wait();
                t.elapsed()
            }
            (false, true) => {
                let s = self.raw_slice.loan_slice_uninit(SLICE).expect("loan").write_from_fn(|k| (k as u64 ^ i) as u8);
                let t = Instant::now();
                s.send().expect("send");
                self.raw_wait();
                t.elapsed()
            }
            (true, false) => {
                let t = Instant::now();
                self.bus16.send(Stamp::ZERO, &Probe { seq: i, checksum: 0 }).expect("send");
                self.bus_wait();
                t.elapsed()
            }
            (true, true) => {
                let s = self
                    .bus_slice
                    .loan_from_fn(&Probe { seq: i, checksum: 0 }, SLICE, |k| (k as u64 ^ i) as u8)
                    .expect("loan");
                let now = wall_clock();
                let t = Instant::now();
                self.bus_slice.send_loaned(now, s).expect("send");
                self.bus_wait();
                t.elapsed()
            }
        }
    }
}

fn latency(c: &mut Criterion) {
    let mut pair = Pair::new();
    let mut g = c.benchmark_group("latency_round_trip");
    g.measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1));
    for (slice, label) in [(false, "16B"), (true, "1MiB")] {
        for (bus, name) in [(false, "iceoryx2"), (true, "bus")] {
            g.bench_function(BenchmarkId::new(name, label), |b| {
                b.iter_custom(|n| {
                    // Each timed round trip follows an untimed one of the other side, so both
                    // sides are measured under the same conditions.
                    let mut total = Duration::ZERO;
                    for i in 0..n {
                        pair.rtt(!bus, slice, i);
                        total += pair.rtt(bus, slice, i);
                    }
                    total
                })
            });
        }
    }
    g.finish();
    paired_summary(&mut pair);
}

/// Alternating round trips, raw then bus, many times: medians and the bus's overhead.
fn paired_summary(pair: &mut Pair) {
    const N: usize = 20_000;
    println!("\npaired round trips ({N} alternating pairs each, one peer process serving both):");
    for (slice, label) in [(false, "16B"), (true, "1MiB")] {
        let (mut raw, mut bus) = (Vec::with_capacity(N), Vec::with_capacity(N));
        for i in 0..N as u64 {
            raw.push(pair.rtt(false, slice, i).as_nanos() as f64);
            bus.push(pair.rtt(true, slice, i).as_nanos() as f64);
        }
        let mut diff: Vec<f64> = bus.iter().zip(&raw).map(|(b, r)| b - r).collect();
        let med = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            (v[v.len() / 2], v[v.len() * 99 / 100])
        };
        let ((rm, r99), (bm, b99), (dm, _)) = (med(&mut raw), med(&mut bus), med(&mut diff));
        println!(
            "  {label:>5}: iceoryx2 median {:.2} us (p99 {:.2}), bus median {:.2} us (p99 {:.2}), paired median difference {:+.0} ns: bus adds {:+.1} %",
            rm / 1e3,
            r99 / 1e3,
            bm / 1e3,
            b99 / 1e3,
            dm,
            100.0 * dm / rm
        );
    }
}

/// A VLP-16-like scan of `n` returns with range noise: what the recorder sees at sea.
fn scan(n: usize) -> Vec<LidarPoint> {
    let mut s = 0x1234_5678_9abc_def0u64;
    let mut rnd = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f32 / (1u64 << 53) as f32
    };
    (0..n)
        .map(|i| {
            let ring = (i % 16) as u16;
            let az = (i / 16) as f32 * 0.2f32.to_radians();
            let el = (-15.0 + 2.0 * ring as f32).to_radians();
            let r = 8.0 + 40.0 * rnd() + 0.01 * rnd();
            LidarPoint {
                x: r * el.cos() * az.cos(),
                y: r * el.cos() * az.sin(),
                z: r * el.sin(),
                intensity: (rnd() * 100.0).floor(),
                time: i as f32 * 5.5e-6,
                ring,
                return_index: 0,
                flags: 0,
            }
        })
        .collect()
}

fn recorder(c: &mut Criterion) {
    pin_to_one_core();
    let pts = scan(28_800);
    let bytes = core::mem::size_of_val(pts.as_slice()) as u64;
    let meta = LidarScanMeta { points: pts.len() as u32, beams: 16, model: LidarModel::Vlp16, ..Default::default() };
    let dir = tempfile::tempdir().expect("tmp");
    let mut g = c.benchmark_group("recorder");
    g.throughput(Throughput::Bytes(bytes)).measurement_time(Duration::from_secs(5)).sample_size(20);
    g.bench_function("pointcloud_zstd_mcap_one_core", |b| {
        b.iter_custom(|n| {
            let path = dir.path().join("bench.mcap");
            let opts = RecorderOptions { backpressure: Backpressure::Block, ..RecorderOptions::default() };
            let t = Instant::now();
            let rec = Recorder::create(&path, opts).expect("recorder");
            let sink = rec.sink();
            for i in 0..n {
                let ts = Stamp(i as i64 * 100_000_000);
                sink.record_slice::<topic::LidarScan>(ts, ts, &meta, &pts);
            }
            drop(sink);
            let s = rec.finish().expect("finish");
            assert_eq!(s.written, n);
            t.elapsed()
        })
    });
    g.finish();
}

criterion_group!(benches, latency, recorder);
criterion_main!(benches);
