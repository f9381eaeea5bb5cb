//! Replay of the real NMEA logs in `shared/data/nmea` against PyPI `pynmea2` (run by
//! `tests/nmea_counts.py`): the same sentence counts per type, the same checksum failures, the
//! same GGA positions (1e-7°) and true headings. The logs hold no bad line, so mutated copies
//! (changed digits, cut lines, garbage, wrong or missing checksums) are compared the same way.

use robotx_drivers::gnss::{DecodeParams, Decoded, GnssCounts, Malformed, replay};
use robotx_msgs::Stamp;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

const LOGS: [&str; 4] = ["gps.log", "plaka.log", "n2kd-183-merrimac.log", "pynmea2/data.log"];

fn data(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data/nmea")).join(name)
}

/// What pynmea2 read from one file.
#[derive(Debug)]
struct Peer {
    lines: u64,
    types: BTreeMap<String, u64>,
    checksum_errors: u64,
    gga: Vec<(f64, f64)>,
    headings: Vec<f64>,
}

fn pynmea2(files: &[PathBuf]) -> Vec<Peer> {
    let py = robotx_bus::testing::python_with(Path::new(env!("CARGO_TARGET_TMPDIR")), &["pynmea2"])
        .expect("a Python with pynmea2");
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/nmea_counts.py");
    let out = std::process::Command::new(py).arg(script).args(files).output().expect("running nmea_counts.py");
    assert!(out.status.success(), "nmea_counts.py: {}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON from nmea_counts.py");
    files
        .iter()
        .map(|f| {
            let r = &v[f.to_str().unwrap()];
            let n = |k: &str| r[k].as_u64().unwrap();
            Peer {
                lines: n("lines"),
                types: r["types"].as_object().unwrap().iter().map(|(k, v)| (k.clone(), v.as_u64().unwrap())).collect(),
                checksum_errors: n("checksum_errors"),
                gga: r["gga"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
                    .collect(),
                headings: r["headings"].as_array().unwrap().iter().map(|h| h.as_f64().unwrap()).collect(),
            }
        })
        .collect()
}

/// Ours: the replay at 10 lines a second from a UTC-like start.
fn ours(bytes: &[u8]) -> (GnssCounts, Vec<Decoded>) {
    let mut out = Vec::new();
    let start = 1_396_515_251_000_000_000i64; // 2014-04-03 08:54:11 UTC, gps.log's first fix
    let counts = replay(bytes, DecodeParams::default(), |n| Stamp(start + n as i64 * 100_000_000), |d| out.push(d));
    (counts, out)
}

fn yaw_to_compass(yaw: f64) -> f64 {
    (90.0 - yaw.to_degrees()).rem_euclid(360.0)
}

fn compare(name: &str, bytes: &[u8], peer: &Peer) -> GnssCounts {
    let (c, out) = ours(bytes);
    assert_eq!(c.lines, peer.lines, "{name}: lines");
    assert_eq!(c.sentences, peer.types, "{name}: sentences by type");
    let checksum = c.malformed.get(&Malformed::BadChecksum).copied().unwrap_or(0)
        + c.malformed.get(&Malformed::NoChecksum).copied().unwrap_or(0);
    assert_eq!(checksum, peer.checksum_errors, "{name}: checksum failures");
    // Every line is a sentence or a counted drop.
    assert_eq!(
        c.lines,
        c.sentences.values().sum::<u64>() + c.malformed_total()
            - c.malformed.get(&Malformed::BadFields).copied().unwrap_or(0),
        "{name}: every line counted once"
    );
    let fixes: Vec<(f64, f64)> = out
        .iter()
        .filter_map(|d| match d {
            Decoded::Fix(f) => Some((f.lat_deg, f.lon_deg)),
            _ => None,
        })
        .collect();
    assert_eq!(fixes.len(), peer.gga.len(), "{name}: fixes");
    for (i, (a, b)) in fixes.iter().zip(&peer.gga).enumerate() {
        assert!((a.0 - b.0).abs() < 1e-7 && (a.1 - b.1).abs() < 1e-7, "{name}: fix {i}: ours {a:?}, pynmea2 {b:?}");
    }
    let headings: Vec<f64> = out
        .iter()
        .filter_map(|d| match d {
            Decoded::Heading(h) => Some(yaw_to_compass(h.yaw)),
            _ => None,
        })
        .collect();
    assert_eq!(headings.len(), peer.headings.len(), "{name}: headings");
    for (i, (a, b)) in headings.iter().zip(&peer.headings).enumerate() {
        let d = (a - b + 180.0).rem_euclid(360.0) - 180.0;
        assert!(d.abs() < 1e-4, "{name}: heading {i}: ours {a}, pynmea2 {b}");
    }
    c
}

/// Corrupts a log the ways a serial line does, deterministically: per line, by its index, a
/// changed digit, a cut (the line's end lost), trailing garbage, a wrong or missing
/// checksum, an extra comma (checksum kept right), or nothing.
fn mutate(bytes: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(bytes.len() * 2);
    let mut x = 0x2545_f491_4f6c_dd1du64;
    for (i, line) in bytes.split(|&b| b == b'\n').enumerate() {
        let line = line.strip_suffix(b"\r").unwrap_or(line);
        if line.is_empty() {
            continue;
        }
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        let mut l = line.to_vec();
        let star = l.iter().rposition(|&b| b == b'*');
        match (i % 11, star) {
            (1, Some(s)) => {
                // A digit changed to another: the bit error a checksum is for.
                let digits: Vec<usize> = (1..s).filter(|&k| l[k].is_ascii_digit()).collect();
                if !digits.is_empty() {
                    let k = digits[x as usize % digits.len()];
                    l[k] = b'0' + (l[k] - b'0' + 1 + (x >> 40) as u8 % 9) % 10;
                }
            }
            (3, _) => l.truncate(l.len() / 2),
            (5, Some(s)) => l[s + 1] = if l[s + 1] == b'0' { b'1' } else { b'0' },
            (7, Some(s)) => l.truncate(s),
            (8, _) => l.extend_from_slice(b"garbage"),
            (9, Some(s)) => {
                // A field inserted with the checksum made right: must still parse or be counted.
                let mut body = l[1..s].to_vec();
                let at = body.iter().position(|&b| b == b',').map_or(body.len(), |p| p + 1);
                body.insert(at, b',');
                let cs = body.iter().fold(0u8, |c, b| c ^ b);
                l = [b"$".as_slice(), &body, format!("*{cs:02X}").as_bytes()].concat();
            }
            _ => {}
        }
        out.extend_from_slice(&l);
        out.extend_from_slice(b"\r\n");
    }
    out
}

#[test]
fn real_logs_match_pynmea2() {
    let files: Vec<PathBuf> = LOGS.iter().map(|l| data(l)).collect();
    let peers = pynmea2(&files);
    let mut report = Vec::new();
    for ((name, file), peer) in LOGS.iter().zip(&files).zip(&peers) {
        let bytes = std::fs::read(file).unwrap();
        let c = compare(name, &bytes, peer);
        report.push(format!(
            "{name}: {} lines, {} fixes, {} headings, {} malformed",
            c.lines,
            c.fixes,
            c.headings,
            c.malformed_total()
        ));
    }
    // The logs' own figures: GGA and HDG decoded, HDT in plaka.log all empty, one garbage line.
    let gps = &peers[0];
    assert_eq!((gps.types["GGA"], gps.gga.len()), (1202, 1202));
    assert_eq!(peers[2].headings.len(), 123, "merrimac's HDG");
    assert_eq!(peers[3].lines, 5);
    eprintln!("{}", report.join("\n"));
}

#[test]
fn mutated_logs_match_pynmea2_and_every_bad_line_is_counted() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("gnss-mutated");
    std::fs::create_dir_all(&dir).unwrap();
    let mut files = Vec::new();
    let mut bytes = Vec::new();
    for l in ["gps.log", "n2kd-183-merrimac.log"] {
        let m = mutate(&std::fs::read(data(l)).unwrap());
        let f = dir.join(l.replace('/', "_"));
        std::fs::write(&f, &m).unwrap();
        files.push(f);
        bytes.push(m);
    }
    let peers = pynmea2(&files);
    for ((f, b), peer) in files.iter().zip(&bytes).zip(&peers) {
        let name = f.file_name().unwrap().to_str().unwrap();
        assert!(peer.checksum_errors > 40, "{name}: the mutation made checksum failures: {peer:?}");
        let c = compare(name, b, peer);
        for why in [Malformed::BadChecksum, Malformed::NoChecksum, Malformed::BadChecksumField] {
            assert!(c.malformed.get(&why).copied().unwrap_or(0) > 0, "{name}: {why:?} counted: {:?}", c.malformed);
        }
        eprintln!("{name}: {} lines, malformed {:?}", c.lines, c.malformed);
    }
}
