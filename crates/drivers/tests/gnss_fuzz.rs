//! Fuzzing the NMEA framing and decoding: arbitrary bytes in arbitrary pieces, and real log
//! lines mutated (bytes flipped or deleted, cut short, commas and garbage inserted, checksum
//! changed). Nothing panics; every line is counted once; every line taken has a checksum that
//! an independent check finds right, so a changed byte or a wrong checksum is never accepted.
//!
//! `PROPTEST_CASES` sets the cases per property (default 2000); the README has the
//! million-case command and its figure.

use proptest::prelude::*;
use robotx_drivers::gnss::{DecodeParams, Decoded, Gnss, GnssCounts, LineFramer, Malformed, Sentence};
use robotx_msgs::Stamp;
use std::sync::OnceLock;

fn cfg() -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(2000);
    ProptestConfig { cases, failure_persistence: None, ..ProptestConfig::default() }
}

/// Every distinct line of the four real logs.
fn real_lines() -> &'static [Vec<u8>] {
    static L: OnceLock<Vec<Vec<u8>>> = OnceLock::new();
    L.get_or_init(|| {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data/nmea/");
        let mut v: Vec<Vec<u8>> = ["gps.log", "plaka.log", "n2kd-183-merrimac.log", "pynmea2/data.log"]
            .iter()
            .flat_map(|f| {
                let b = std::fs::read(format!("{dir}{f}")).unwrap();
                b.split(|&c| c == b'\n' || c == b'\r').filter(|l| !l.is_empty()).map(<[u8]>::to_vec).collect::<Vec<_>>()
            })
            .collect();
        v.sort();
        v.dedup();
        v
    })
}

/// The checksum rule checked on its own: `$` or `!`, printable ASCII, `*` and two hex digits
/// equal to the XOR of the bytes between (trailing blanks allowed).
fn checksum_ok(line: &[u8]) -> bool {
    let mut l = line;
    while let [rest @ .., b' ' | b'\t'] = l {
        l = rest;
    }
    if l.len() < 4 || !(l[0] == b'$' || l[0] == b'!') || l[l.len() - 3] != b'*' {
        return false;
    }
    if l.iter().any(|&b| !(0x20..0x7f).contains(&b)) {
        return false;
    }
    let Ok(hex) = std::str::from_utf8(&l[l.len() - 2..]) else { return false };
    let Ok(stated) = u8::from_str_radix(hex, 16) else { return false };
    if hex.starts_with('+') {
        return false;
    }
    l[1..l.len() - 3].iter().fold(0u8, |c, b| c ^ b) == stated
}

/// Frames `bytes` and checks each line both ways; returns the lines taken.
fn check_lines(bytes: &[u8]) -> u64 {
    let mut f = LineFramer::new();
    let mut taken = 0;
    let mut each = |l: Result<&[u8], Malformed>| {
        if let Ok(l) = l
            && Sentence::parse(l).is_ok()
        {
            assert!(checksum_ok(l), "taken with a bad checksum: {:?}", String::from_utf8_lossy(l));
            taken += 1;
        }
    };
    f.push(bytes, &mut each);
    f.finish(&mut each);
    taken
}

/// Decodes `bytes` in pieces of the given sizes; checks the counts and the messages.
fn decode(bytes: &[u8], pieces: &[usize]) -> GnssCounts {
    let mut g = Gnss::new(DecodeParams::default());
    let mut t = 1_700_000_000_000_000_000i64;
    let mut check = |d: Decoded| match d {
        Decoded::Fix(f) => {
            assert!(f.lat_deg.abs() <= 90.0 && f.lon_deg.abs() <= 180.0, "{f:?}");
            assert!(
                f.alt_m.is_finite()
                    && f.receive_latency_s.is_finite()
                    && f.sog_mps.is_finite()
                    && f.cog_rad.is_finite()
            );
        }
        Decoded::Heading(h) => assert!(h.yaw.is_finite() && h.yaw.abs() <= std::f64::consts::PI + 1e-9, "{h:?}"),
    };
    let mut rest = bytes;
    for &p in pieces.iter().cycle().take(bytes.len() + 1) {
        if rest.is_empty() {
            break;
        }
        let (a, b) = rest.split_at(p.clamp(1, rest.len()));
        t += 7_000_000;
        g.push(a, &mut || Stamp(t), &mut check);
        rest = b;
    }
    g.finish(Stamp(t), &mut check);
    let c = g.counts().clone();
    let bad_fields = c.malformed.get(&Malformed::BadFields).copied().unwrap_or(0);
    assert_eq!(c.lines, c.sentences.values().sum::<u64>() + c.malformed_total() - bad_fields, "{c:?}");
    assert_eq!(c.sentences.values().sum::<u64>(), c.talkers.values().sum::<u64>());
    c
}

#[derive(Clone, Debug)]
enum Mutation {
    Flip(usize, u8),
    Delete(usize),
    Truncate(usize),
    Comma(usize),
    Garbage(usize, Vec<u8>),
    Checksum(u8),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 1u8..).prop_map(|(i, m)| Mutation::Flip(i, m)),
        any::<usize>().prop_map(Mutation::Delete),
        any::<usize>().prop_map(Mutation::Truncate),
        any::<usize>().prop_map(Mutation::Comma),
        (any::<usize>(), proptest::collection::vec(any::<u8>(), 1..12)).prop_map(|(i, g)| Mutation::Garbage(i, g)),
        (1u8..).prop_map(Mutation::Checksum),
    ]
}

fn apply(line: &[u8], m: &Mutation) -> Vec<u8> {
    let mut l = line.to_vec();
    let n = l.len();
    match m {
        Mutation::Flip(i, x) => l[i % n] ^= x,
        Mutation::Delete(i) => {
            l.remove(i % n);
        }
        Mutation::Truncate(i) => l.truncate(i % n),
        Mutation::Comma(i) => l.insert(i % (n + 1), b','),
        Mutation::Garbage(i, g) => {
            let at = i % (n + 1);
            l.splice(at..at, g.iter().copied());
        }
        Mutation::Checksum(x) => {
            if let Some(s) = l.iter().rposition(|&b| b == b'*')
                && let Ok(h) = std::str::from_utf8(&l[s + 1..])
                && let Ok(v) = u8::from_str_radix(h, 16)
            {
                l.truncate(s + 1);
                l.extend_from_slice(format!("{:02X}", v ^ x).as_bytes());
            }
        }
    }
    l
}

proptest! {
    #![proptest_config(cfg())]

    #[test]
    fn arbitrary_bytes_never_panic_and_are_all_counted(
        bytes in proptest::collection::vec(any::<u8>(), 0..600),
        pieces in proptest::collection::vec(1usize..80, 1..8),
    ) {
        decode(&bytes, &pieces);
        check_lines(&bytes);
    }

    #[test]
    fn nmea_like_noise_never_panics(
        parts in proptest::collection::vec(prop_oneof![
            Just(b"$".to_vec()), Just(b",".to_vec()), Just(b"*".to_vec()), Just(b"\r\n".to_vec()),
            Just(b"GPGGA".to_vec()), Just(b"HEHDT".to_vec()), Just(b"GPRMC".to_vec()), Just(b"24HDG".to_vec()),
            Just(b"GPTHS".to_vec()), Just(b"GPVTG".to_vec()), Just(b"A".to_vec()), Just(b"E".to_vec()),
            Just(b"N".to_vec()), Just(b"W".to_vec()), Just(b"T".to_vec()), Just(b"V".to_vec()),
            "[0-9]{1,12}".prop_map(String::into_bytes), "-?[0-9]{0,5}\\.[0-9]{0,6}".prop_map(String::into_bytes),
            "[0-9A-F]{2}".prop_map(String::into_bytes),
        ], 0..40),
    ) {
        // Sentences with a right checksum but any fields: the parsers must cope.
        let body: Vec<u8> = parts.concat();
        let mut with_cs = Vec::new();
        for piece in body.split(|&b| b == b'$') {
            let piece: Vec<u8> = piece.iter().copied().filter(|&b| b != b'*' && b != b'\r' && b != b'\n').collect();
            let cs = piece.iter().fold(0u8, |c, b| c ^ b);
            with_cs.extend_from_slice(format!("${}*{cs:02X}\r\n", String::from_utf8_lossy(&piece)).as_bytes());
        }
        decode(&body, &[13]);
        let c = decode(&with_cs, &[64]);
        prop_assert_eq!(c.malformed.get(&Malformed::BadChecksum), None);
        check_lines(&with_cs);
    }

    #[test]
    fn mutated_real_lines_are_never_taken_with_a_bad_checksum(
        pick in any::<prop::sample::Index>(),
        muts in proptest::collection::vec(mutation(), 1..4),
        pieces in proptest::collection::vec(1usize..40, 1..4),
    ) {
        let lines = real_lines();
        let line = &lines[pick.index(lines.len())];
        let mut m = line.clone();
        for mu in &muts {
            if !m.is_empty() {
                m = apply(&m, mu);
            }
        }
        let mut bytes = m.clone();
        bytes.extend_from_slice(b"\r\n");
        check_lines(&bytes);
        let c = decode(&bytes, &pieces);
        // One change to a byte the checksum covers (not a line or sentence start, which
        // reframe) is always caught.
        if let [Mutation::Flip(i, _)] = muts.as_slice() {
            let k = i % line.len();
            let star = line.iter().rposition(|&b| b == b'*');
            let covered = k > 0 && star.is_some_and(|s| k < s) && !matches!(m[k], b'$' | b'!' | b'\r' | b'\n' | b'*');
            if covered && checksum_ok(line) {
                prop_assert_eq!(c.sentences.values().sum::<u64>(), 0, "{:?}", String::from_utf8_lossy(&m));
            }
        }
        if let [Mutation::Checksum(_)] = muts.as_slice() && checksum_ok(line) {
            prop_assert_eq!(c.malformed.get(&Malformed::BadChecksum).copied(), Some(1));
            prop_assert_eq!(c.sentences.values().sum::<u64>(), 0);
        }
    }
}
