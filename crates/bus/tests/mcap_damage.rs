//! Damaged logs: a real log (navigation, task status, health, camera frames; small chunks so
//! there are many) cut at 1,500 places and with 3,000 single bytes changed. `Log::from_bytes`
//! never panics, and never gives a wrong message: what it reads is the original's first
//! messages, bit for bit, and when it reads fewer it says the file ended early. A file that is
//! not MCAP at all is an error with a message. (Before the reader checked each chunk's CRC first
//! and capped record lengths, one flipped byte in a chunk's compressed data aborted the process
//! asking for 9 EB, and a flipped chunk opcode skipped the chunk silently.)

use robotx_bus::log::{Log, Recorder, RecorderOptions};
use robotx_msgs::{CameraFrameMeta, FixedStr, NavState, NodeHealth, PixelFormat, Pose2, Stamp, TaskStatus, topic};
use std::panic::{AssertUnwindSafe, catch_unwind};

fn log_bytes() -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let opts = RecorderOptions { chunk_size: 16 << 10, ..RecorderOptions::deterministic() };
    let rec = Recorder::create(&path, opts).unwrap();
    let sink = rec.sink();
    for k in 0..1500i64 {
        let t = Stamp(k * 20_000_000);
        let n = NavState {
            stamp: t,
            pose: Pose2 { x: k as f64 * 0.03, y: (k as f64 * 0.01).sin() * 5.0, yaw: k as f64 * 1e-3 },
            vx: 1.5,
            valid: true,
            ..Default::default()
        };
        assert!(sink.record::<topic::NavState>(t, t, &n));
        if k % 10 == 0 {
            let s = TaskStatus {
                stamp: t,
                progress: k as f32 / 1500.0,
                detail: FixedStr::truncated("passing gate 1"),
                ..Default::default()
            };
            assert!(sink.record::<topic::TaskStatus>(t, t, &s));
            let h = NodeHealth { stamp: t, node: FixedStr::truncated("helm"), ticks: k as u64, ..Default::default() };
            assert!(sink.record::<topic::Health>(t, t, &h));
        }
        if k % 300 == 0 {
            let (w, h) = (64u32, 48u32);
            let px: Vec<u8> = (0..w * h * 3).map(|i| ((i as i64 * 7 + k) % 251) as u8).collect();
            let m = CameraFrameMeta {
                stamp: t,
                seq: k as u64,
                width: w,
                height: h,
                stride: w * 3,
                format: PixelFormat::Rgb8,
                ..Default::default()
            };
            assert!(sink.record_slice::<topic::CameraFrame>(t, t, &m, &px));
        }
    }
    drop(sink);
    rec.finish().unwrap();
    std::fs::read(&path).unwrap()
}

/// What a damaged file gave, checked against the whole one.
fn check(full: &Log, bytes: &[u8], what: &str) -> Result<usize, String> {
    let r = catch_unwind(AssertUnwindSafe(|| Log::from_bytes(bytes))).map_err(|_| format!("{what}: panicked"))?;
    match r {
        Err(e) => {
            assert!(!e.is_empty(), "{what}: an error without a message");
            Ok(0)
        }
        Ok(log) => {
            for (i, m) in log.messages.iter().enumerate() {
                let o = full.messages.get(i).ok_or_else(|| format!("{what}: more messages than the file has"))?;
                if (m.topic.as_str(), m.log_time, m.publish_time, &m.data)
                    != (o.topic.as_str(), o.log_time, o.publish_time, &o.data)
                {
                    return Err(format!("{what}: message {i} differs from the original's (a wrong answer)"));
                }
            }
            if log.messages.len() < full.messages.len() && log.truncated.is_none() {
                return Err(format!(
                    "{what}: {} of {} messages and no word of it",
                    log.messages.len(),
                    full.messages.len()
                ));
            }
            Ok(log.messages.len())
        }
    }
}

#[test]
fn a_cut_log_reads_to_its_last_whole_chunk_and_says_so() {
    let bytes = log_bytes();
    let full = Log::from_bytes(&bytes).unwrap();
    assert!(full.truncated.is_none());
    assert_eq!(full.messages.len(), 1500 + 150 + 150 + 5);
    let step = (bytes.len() / 1500).max(1);
    let mut read = Vec::new();
    for cut in (0..bytes.len()).step_by(step).chain(bytes.len().saturating_sub(64)..bytes.len()) {
        read.push(check(&full, &bytes[..cut], &format!("cut at {cut} of {}", bytes.len())).unwrap());
    }
    // Cut later, read more: every complete chunk before the cut.
    assert!(read.windows(2).all(|w| w[1] >= w[0]) || read.is_empty());
    let halfway = check(&full, &bytes[..bytes.len() / 2], "half").unwrap();
    eprintln!("{} bytes; cut in half: {halfway} of {} messages", bytes.len(), full.messages.len());
    assert!(halfway > full.messages.len() / 4, "half the file keeps most of its first half");
    assert!(Log::from_bytes(b"not a log at all").unwrap_err().contains("not an MCAP file"));
}

#[test]
fn a_corrupted_log_never_gives_a_wrong_message() {
    let bytes = log_bytes();
    let full = Log::from_bytes(&bytes).unwrap();
    let mut x = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    };
    let (mut errors, mut short, mut whole) = (0, 0, 0);
    let mut failures = Vec::new();
    for case in 0..3000 {
        let mut b = bytes.clone();
        let at = (next() % b.len() as u64) as usize;
        let flip = (next() % 255 + 1) as u8;
        b[at] ^= flip;
        match check(&full, &b, &format!("case {case}: byte {at} ^= {flip:#04x}")) {
            Ok(0) => errors += 1,
            Ok(n) if n < full.messages.len() => short += 1,
            Ok(_) => whole += 1,
            Err(e) => failures.push(e),
        }
    }
    eprintln!("3000 corruptions: {errors} refused or empty, {short} read short (said), {whole} read whole");
    assert!(
        failures.is_empty(),
        "{} wrong answers or panics, e.g. {:?}",
        failures.len(),
        &failures[..failures.len().min(5)]
    );
}
