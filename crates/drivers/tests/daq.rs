//! The hydrophone DAQ driver against a fake DAQ on loopback UDP, through the same socket,
//! thread, assembler and node as on the boat: a 4-channel 250 kS/s stream with a ping, sent
//! in frames at the DAQ's pace, with frames lost, reordered and repeated, and garbage,
//! truncated and corrupted datagrams among them. Every sample that was sent and not lost comes
//! out on `sensors/hydrophones` at its place, the losses counted to the sample.

use robotx_bus::{LockStep, RunClock};
use robotx_drivers::daq::wire::{FLAG_DEVICE_TIME, FrameHeader, encode};
use robotx_drivers::daq::{DaqConfig, DaqReceiver, HydrophoneNode};
use robotx_msgs::{HydrophoneBlockMeta, topic};
use std::cell::RefCell;
use std::net::{SocketAddr, UdpSocket};
use std::rc::Rc;
use std::time::{Duration, Instant};

const FS: u32 = 250_000;
const CH: usize = 4;
/// Samples per channel in a frame: a 1472-byte datagram (no IP fragmentation).
const PER_FRAME: usize = 179;

/// The array's signal: sensor noise, and a 37 kHz ping of 4 ms every 0.4 s that reaches the
/// four hydrophones 0, 3, 7 and 11 samples apart.
fn signal(n: u64, ch: usize, rng: &mut u64) -> i16 {
    *rng ^= *rng << 13;
    *rng ^= *rng >> 7;
    *rng ^= *rng << 17;
    let noise = ((*rng >> 40) as f64 / (1u64 << 24) as f64 - 0.5) * 600.0;
    let delay = [0u64, 3, 7, 11][ch];
    let t = n.saturating_sub(delay) % (FS as u64 * 2 / 5);
    let ping =
        if t < 1_000 { 12_000.0 * (2.0 * std::f64::consts::PI * 37e3 * t as f64 / FS as f64).sin() } else { 0.0 };
    (noise + ping).round() as i16
}

/// What the fake DAQ does to frame `k` on the way.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Fate {
    Sent,
    Lost,
    /// Sent after frame `k + 1`.
    Swapped,
    Repeated,
}

fn fate(k: usize) -> Fate {
    match k {
        _ if k % 97 == 13 => Fate::Lost,
        _ if k % 41 == 7 => Fate::Swapped,
        _ if k % 53 == 5 => Fate::Repeated,
        _ => Fate::Sent,
    }
}

struct Sent {
    stream: Vec<i16>,
    lost_frames: usize,
    swapped: usize,
    repeated: usize,
    junk: usize,
}

/// The pace: a quarter of the DAQ's, so a loaded test machine's scheduler cannot overflow the
/// kernel's default socket buffer (212 kB, 140 frames) and add losses of its own.
const PACE: f64 = 0.25;

/// Sends `frames` frames from sample `start` to `to` at `PACE` of the DAQ's rate (in bursts
/// of 8).
fn fake_daq(to: SocketAddr, frames: usize, start: u64, device_time: bool) -> Sent {
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut rng = 0x9e37_79b9_7f4a_7c15u64;
    let total = frames * PER_FRAME;
    let stream: Vec<i16> = (0..total as u64)
        .flat_map(|i| (0..CH).map(move |c| (i, c)))
        .map(|(i, c)| signal(start + i, c, &mut rng))
        .collect();
    let frame = |k: usize, buf: &mut Vec<u8>| {
        let first = start + (k * PER_FRAME) as u64;
        let h = FrameHeader {
            flags: if device_time { FLAG_DEVICE_TIME } else { 0 },
            channels: CH as u16,
            seq: k as u32,
            sample_rate_hz: FS,
            first_sample: first,
            device_time_ns: 1_700_000_000_000_000_000 + first * 4_000,
            samples_per_channel: PER_FRAME as u16,
        };
        assert!(encode(&h, &stream[k * PER_FRAME * CH..(k + 1) * PER_FRAME * CH], buf));
    };
    let (mut a, mut b) = (Vec::new(), Vec::new());
    let mut s = Sent { stream: stream.clone(), lost_frames: 0, swapped: 0, repeated: 0, junk: 0 };
    let t0 = Instant::now();
    let mut k = 0;
    while k < frames {
        // The DAQ's pace: frame k leaves at k * 179 / 250 000 s.
        let due = Duration::from_secs_f64((k * PER_FRAME) as f64 / FS as f64 / PACE);
        if let Some(w) = due.checked_sub(t0.elapsed())
            && k % 8 == 0
        {
            std::thread::sleep(w);
        }
        frame(k, &mut a);
        match fate(k) {
            Fate::Lost => s.lost_frames += 1,
            Fate::Sent => {
                sock.send_to(&a, to).unwrap();
            }
            Fate::Repeated => {
                sock.send_to(&a, to).unwrap();
                sock.send_to(&a, to).unwrap();
                s.repeated += 1;
            }
            Fate::Swapped if k + 1 < frames && fate(k + 1) == Fate::Sent => {
                frame(k + 1, &mut b);
                sock.send_to(&b, to).unwrap();
                sock.send_to(&a, to).unwrap();
                s.swapped += 1;
                k += 1;
            }
            Fate::Swapped => {
                sock.send_to(&a, to).unwrap();
            }
        }
        // Junk on the wire: a truncated frame, a corrupted one, a stranger's datagram.
        if k % 150 == 75 {
            sock.send_to(&a[..a.len() - 9], to).unwrap();
            let mut bad = a.clone();
            bad[100] ^= 0x40;
            sock.send_to(&bad, to).unwrap();
            sock.send_to(b"$GPGGA,not,a,daq,frame*00", to).unwrap();
            s.junk += 3;
        }
        k += 1;
    }
    s
}

/// A block as the tests keep it.
type Block = (HydrophoneBlockMeta, Vec<i16>);

/// Checks every block against the stream: each at its place, the holes where frames were lost.
fn check_blocks(blocks: &[Block], sent: &Sent, per_block: usize) -> u64 {
    let mut pos = 0usize;
    let mut gaps = 0u64;
    for (i, (m, s)) in blocks.iter().enumerate() {
        assert_eq!((m.channels as usize, m.sample_rate_hz, m.seq), (CH, FS as f64, i as u64));
        assert_eq!(s.len(), m.samples_per_channel as usize * CH);
        assert!(m.samples_per_channel as usize <= per_block);
        pos += m.gap_samples as usize;
        gaps += m.gap_samples as u64;
        // A lost frame's samples are skipped by exactly the gap: the rest lines up to the sample.
        let want = &sent.stream[pos * CH..pos * CH + s.len()];
        assert!(s == want, "block {i} at sample {pos} differs from what was sent");
        pos += m.samples_per_channel as usize;
    }
    assert_eq!(pos * CH, sent.stream.len(), "the blocks reach the stream's end");
    gaps
}

#[test]
fn the_driver_restores_the_stream_and_counts_every_loss() {
    let cfg = DaqConfig { bind: "127.0.0.1:0".parse().unwrap(), samples_per_block: 25_000, ..Default::default() };
    let (rx, blocks) = DaqReceiver::start(&cfg, RunClock::wall()).unwrap();
    let to = rx.local_addr();
    // 0.8 s of stream: 1117 frames.
    let frames = 1_117;
    let got = std::thread::scope(|sc| {
        let reader = sc.spawn(|| {
            let mut got = Vec::new();
            while let Ok(b) = blocks.recv_timeout(Duration::from_secs(3)) {
                got.push((b.meta, b.samples));
            }
            got
        });
        let sent = fake_daq(to, frames, 0, false);
        (sent, reader.join().unwrap())
    });
    let (sent, blocks) = got;
    let stats = rx.stats();
    let a = stats.assembly();
    let lost = (0..frames).filter(|k| fate(*k) == Fate::Lost).count();
    assert_eq!(sent.lost_frames, lost);
    assert!(lost >= 10 && sent.swapped >= 20 && sent.repeated >= 15, "{lost} {} {}", sent.swapped, sent.repeated);
    // The fake's losses and nothing else: the kernel dropped nothing at this pace.
    assert_eq!(a.lost_samples, (sent.lost_frames * PER_FRAME) as u64);
    assert_eq!(a.holes, sent.lost_frames as u64);
    assert_eq!(a.reordered, sent.swapped as u64);
    assert_eq!(a.late, sent.repeated as u64);
    let junk = (0..frames).filter(|k| k % 150 == 75).count();
    assert_eq!(sent.junk, 3 * junk);
    assert_eq!(
        stats.refused.load(std::sync::atomic::Ordering::Relaxed),
        3 * junk as u64,
        "truncated, corrupted, stranger"
    );
    assert_eq!(stats.foreign.load(std::sync::atomic::Ordering::Relaxed), 0);
    assert_eq!(a.frames, (frames - sent.lost_frames) as u64);
    // 0.1 s blocks (140 frames), each hole (every 97 frames) closing one short.
    assert_eq!(check_blocks(&blocks, &sent, 25_000), a.lost_samples);
    assert!(blocks.len() > lost, "a short block at each hole: {}", blocks.len());
    assert_eq!(a.blocks as usize, blocks.len());
    // Stamps follow the sample counter between re-anchors, and are on the receive clock.
    let wall = robotx_bus::wall_clock();
    for w in blocks.windows(2) {
        assert!(w[1].0.stamp > w[0].0.stamp);
    }
    let age = wall.secs_since(blocks[0].0.stamp);
    assert!((0.5..60.0).contains(&age), "stamped on the receive clock: {age} s ago");
}

#[test]
fn device_time_stamps_are_exact_and_the_node_publishes_the_blocks() {
    // 0.3 s from sample 1 000 000 (the DAQ has been running 4 s), 0.05 s blocks, through the
    // node under LockStep, the executor stepped at the wall's pace.
    let cfg = DaqConfig { bind: "127.0.0.1:0".parse().unwrap(), samples_per_block: 12_500, ..Default::default() };
    let (rx, blocks) = DaqReceiver::start(&cfg, RunClock::wall()).unwrap();
    let to = rx.local_addr();
    let stats = rx.stats().clone();
    let mut ls = LockStep::new();
    ls.add(HydrophoneNode::new(blocks, Duration::from_millis(10)).owning(rx)).unwrap();
    let seen: Rc<RefCell<Vec<Block>>> = Default::default();
    let s = seen.clone();
    ls.tap_slice::<topic::Hydrophones>(move |_, m, d| s.borrow_mut().push((*m, d.to_vec()))).unwrap();
    let sender = std::thread::spawn(move || fake_daq(to, 419, 1_000_000, true));
    let t0 = Instant::now();
    let mut finished: Option<Instant> = None;
    // Until 0.3 s after the fake is done: the stream's silence closes the last block.
    while finished.is_none_or(|f| f.elapsed() < Duration::from_millis(300)) && t0.elapsed() < Duration::from_secs(30) {
        ls.run_for(Duration::from_millis(10));
        std::thread::sleep(Duration::from_millis(5));
        if finished.is_none() && sender.is_finished() {
            finished = Some(Instant::now());
        }
    }
    let mut sent = sender.join().unwrap();
    let seen = seen.borrow();
    assert!(seen.len() >= 6, "{} blocks", seen.len());
    // The stream starts at sample 1 000 000: shift the check's origin there.
    let gaps = check_blocks(&seen, &sent, 12_500);
    assert_eq!(gaps, (sent.lost_frames * PER_FRAME) as u64);
    // The DAQ's clock is the stamp: each block's first sample at 4 us a sample from its epoch.
    let mut pos = 1_000_000u64;
    for (m, _) in seen.iter() {
        pos += m.gap_samples as u64;
        assert_eq!(m.stamp.0 as u64, 1_700_000_000_000_000_000 + pos * 4_000);
        pos += m.samples_per_channel as u64;
    }
    // The stream's losses are the node's drops on `system/health`: one a hole, one a junk or
    // repeated frame.
    let a = stats.assembly();
    let refused = stats.refused.load(std::sync::atomic::Ordering::Relaxed);
    assert_eq!(a.holes, sent.lost_frames as u64);
    let dropped = ls.stats("hydrophones").unwrap().dropped;
    assert_eq!(dropped, a.holes + a.late + refused + stats.blocks_dropped.load(std::sync::atomic::Ordering::Relaxed));
    assert!(a.holes > 0 && dropped >= a.holes, "{a:?}");
    sent.stream.clear();
}

#[test]
fn a_foreign_sender_is_counted_and_ignored() {
    let cfg = DaqConfig {
        bind: "127.0.0.1:0".parse().unwrap(),
        source: Some("127.0.0.1:9".parse().unwrap()),
        ..Default::default()
    };
    let (rx, blocks) = DaqReceiver::start(&cfg, RunClock::wall()).unwrap();
    let sent = fake_daq(rx.local_addr(), 200, 0, false);
    assert!(blocks.recv_timeout(Duration::from_millis(300)).is_err(), "no block from a stranger");
    let n = rx.stats().foreign.load(std::sync::atomic::Ordering::Relaxed);
    assert!(n >= 180, "{n} foreign datagrams counted");
    assert_eq!(rx.stats().assembly().frames, 0);
    drop(sent);
}
