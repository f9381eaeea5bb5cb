//! The other process of the bus's tests and benchmarks.
//!
//! - `echo PREFIX N`: answers N pings: a slice ping is checked and echoed whole, a fixed ping is
//!   answered with its probe. After N it waits for its stdin to close (its last echoes live only
//!   as long as its process), then exits; or after 20 s without a ping.
//! - `pong PREFIX bus|raw|both`: answers every ping (16 B or slice) with a 16-byte pong,
//!   busy-polling, through the bus, raw iceoryx2 services, or both; exits after 20 s idle.
//! - `record FILE`: records synthetic navigation and lidar messages to FILE until killed.

use iceoryx2::prelude::*;
use robotx_bus::log::{Recorder, RecorderOptions};
use robotx_bus::testing::{PingFixed, PingSlice, PongFixed, PongSlice, Probe, fnv1a, raw};
use robotx_bus::{Bus, BusConfig, wall_clock};
use robotx_msgs::{LidarPoint, LidarScanMeta, NavState, Pose2, Stamp, topic};
use std::time::{Duration, Instant};

const IDLE: Duration = Duration::from_secs(20);

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let r = match args.get(1).map(String::as_str) {
        Some("echo") => echo(&args),
        Some("pong") => pong(&args),
        Some("record") => record(&args),
        _ => Err("usage: robotx-bus-peer echo PREFIX N | pong PREFIX bus|raw|both | record FILE".into()),
    };
    if let Err(e) = r {
        eprintln!("robotx-bus-peer: {e}");
        std::process::exit(1);
    }
}

type R = Result<(), Box<dyn std::error::Error>>;

fn arg(args: &[String], i: usize) -> Result<&str, String> {
    args.get(i).map(String::as_str).ok_or_else(|| format!("missing argument {i}"))
}

fn echo(args: &[String]) -> R {
    let cfg = BusConfig::with_prefix(arg(args, 2)?)?;
    let n: u64 = arg(args, 3)?.parse()?;
    let bus = Bus::new(&cfg, "peer")?;
    let mut ping_s = bus.slice_subscriber::<PingSlice>()?;
    let mut pong_s = bus.slice_publisher::<PongSlice>(false)?;
    let mut ping_f = bus.subscriber::<PingFixed>()?;
    let mut pong_f = bus.publisher::<PongFixed>(false)?;
    println!("ready");
    let (mut done, mut last) = (0u64, Instant::now());
    while done < n && last.elapsed() < IDLE {
        let mut got = false;
        let mut replies: Vec<(Probe, Vec<u8>)> = Vec::new();
        ping_s.drain(|p, data| {
            let ok = fnv1a(data) == p.checksum;
            let reply = Probe { seq: p.seq, checksum: if ok { p.checksum } else { 0 } };
            replies.push((reply, data.to_vec()));
        })?;
        for (p, data) in replies {
            pong_s.send(wall_clock(), &p, &data)?;
            done += 1;
            got = true;
        }
        while let Some(p) = ping_f.take()? {
            pong_f.send(wall_clock(), &p)?;
            done += 1;
            got = true;
        }
        if got {
            last = Instant::now();
        } else {
            std::thread::sleep(Duration::from_micros(50));
        }
    }
    // A publisher's samples go with its process: stay until the parent says it has read the
    // last echo by closing our stdin (or IDLE passes).
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = std::io::copy(&mut std::io::stdin().lock(), &mut std::io::sink());
        let _ = tx.send(());
    });
    let _ = rx.recv_timeout(IDLE);
    Ok(())
}

fn pong(args: &[String]) -> R {
    let cfg = BusConfig::with_prefix(arg(args, 2)?)?;
    let mode = arg(args, 3)?;
    let (use_bus, use_raw) = match mode {
        "bus" => (true, false),
        "raw" => (false, true),
        "both" => (true, true),
        other => return Err(format!("pong: want bus, raw or both, got {other}").into()),
    };
    // The bus side.
    let bus = Bus::new(&cfg, "pong")?;
    let mut bus_ports = if use_bus {
        Some((bus.subscriber::<PingFixed>()?, bus.slice_subscriber::<PingSlice>()?, bus.publisher::<PongFixed>(false)?))
    } else {
        None
    };
    // The raw iceoryx2 side, on services of its own.
    let node = NodeBuilder::new().config(&raw_config(&cfg)?).create::<ipc::Service>()?;
    let raw_ports = if use_raw {
        let ping16 = node.service_builder(&raw::PING16.try_into()?).publish_subscribe::<[u64; 2]>().open_or_create()?;
        let pings = node.service_builder(&raw::PING_SLICE.try_into()?).publish_subscribe::<[u8]>().open_or_create()?;
        let pongs = node.service_builder(&raw::PONG.try_into()?).publish_subscribe::<[u64; 2]>().open_or_create()?;
        Some((
            ping16.subscriber_builder().create()?,
            pings.subscriber_builder().create()?,
            pongs.publisher_builder().create()?,
        ))
    } else {
        None
    };
    println!("ready");
    let mut last = Instant::now();
    while last.elapsed() < IDLE {
        if let Some((ping_f, ping_s, pong)) = bus_ports.as_mut() {
            let mut reply = None;
            ping_f.drain(|p| reply = Some(*p))?;
            ping_s.drain(|p, _| reply = Some(*p))?;
            if let Some(p) = reply {
                pong.send(Stamp::ZERO, &p)?;
                last = Instant::now();
            }
        }
        if let Some((sub16, subs, publ)) = raw_ports.as_ref() {
            let mut reply = None;
            while let Some(s) = sub16.receive()? {
                reply = Some(*s.payload());
            }
            while let Some(s) = subs.receive()? {
                reply = Some([s.payload().len() as u64, 0]);
            }
            if let Some(p) = reply {
                publ.loan_uninit()?.write_payload(p).send()?;
                last = Instant::now();
            }
        }
    }
    Ok(())
}

/// The iceoryx2 config of the raw baseline: the same prefix, so cleanup finds its files.
pub fn raw_config(cfg: &BusConfig) -> Result<Config, Box<dyn std::error::Error>> {
    let mut c = Config::default();
    c.global.prefix = FileName::new(cfg.prefix.as_bytes())?;
    Ok(c)
}

fn record(args: &[String]) -> R {
    let path = std::path::PathBuf::from(arg(args, 2)?);
    let opts = RecorderOptions { flush_interval: Some(Duration::from_millis(100)), ..RecorderOptions::default() };
    let rec = Recorder::create(&path, opts)?;
    let sink = rec.sink();
    println!("ready");
    let mut k = 0u64;
    let points: Vec<LidarPoint> = (0..2000)
        .map(|i| LidarPoint { x: i as f32 * 0.01, y: 1.0, z: -0.5, intensity: 20.0, ..Default::default() })
        .collect();
    loop {
        let t = Stamp(k as i64 * 10_000_000);
        let nav = NavState {
            stamp: t,
            pose: Pose2 { x: k as f64 * 0.1, y: 0.0, yaw: 0.0 },
            valid: true,
            ..Default::default()
        };
        sink.record::<topic::NavState>(t, t, &nav);
        if k.is_multiple_of(10) {
            let meta = LidarScanMeta { stamp: t, seq: k / 10, points: points.len() as u32, ..Default::default() };
            sink.record_slice::<topic::LidarScan>(t, t, &meta, &points);
        }
        k += 1;
        std::thread::sleep(Duration::from_millis(2));
    }
}
