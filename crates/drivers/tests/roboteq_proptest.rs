//! Property tests of the Roboteq reply parser and line splitter: arbitrary bytes and mutations
//! of real-looking replies never panic, never yield a line over `MAX_LINE`, and whatever
//! parses re-encodes to itself; every valid reply and command round-trips.
//!
//! Cases per property: `PROPTEST_CASES` (default 2000). The README gives the 1,000,000-case
//! command and its last figure.

use proptest::collection::vec;
use proptest::prelude::*;
use robotx_drivers::roboteq::{Channel, Command, LineSplitter, MAX_LINE, ProtocolError, Reply, parse_reply};

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(2000)
}

fn arb_command() -> impl Strategy<Value = Command> {
    prop_oneof![
        (any::<bool>(), -1000i16..=1000)
            .prop_map(|(one, value)| Command::Go { channel: if one { Channel::One } else { Channel::Two }, value }),
        Just(Command::EmergencyStop),
        Just(Command::ReleaseStop),
        Just(Command::Stop),
        Just(Command::QueryAmps),
        Just(Command::QueryVolts),
        Just(Command::QueryFaults),
        any::<bool>().prop_map(Command::EchoOff),
        (0u16..=65000).prop_map(Command::Watchdog),
    ]
}

fn arb_reply() -> impl Strategy<Value = Reply> {
    prop_oneof![
        Just(Reply::Ack),
        Just(Reply::Nack),
        any::<[i16; 2]>().prop_map(Reply::Amps),
        (any::<u16>(), any::<u16>(), any::<u16>()).prop_map(|(internal_dv, battery_dv, five_v_mv)| Reply::Volts {
            internal_dv,
            battery_dv,
            five_v_mv
        }),
        any::<u16>().prop_map(Reply::Faults),
        arb_command().prop_map(Reply::Echo),
    ]
}

/// The lines of `bytes` fed in chunks of `chunk`.
fn split(bytes: &[u8], chunk: usize) -> Vec<Result<Vec<u8>, ProtocolError>> {
    let mut s = LineSplitter::new();
    let mut out = Vec::new();
    for c in bytes.chunks(chunk.max(1)) {
        s.push(c, |l| out.push(l.map(<[u8]>::to_vec)));
    }
    out
}

/// Parses every line; checks the invariants of what parses.
fn check_lines(lines: &[Result<Vec<u8>, ProtocolError>]) -> Result<(), TestCaseError> {
    for l in lines {
        let Ok(l) = l else { continue };
        prop_assert!(!l.is_empty() && l.len() <= MAX_LINE, "line of {} bytes", l.len());
        prop_assert!(!l.contains(&b'\r') && !l.contains(&b'\n'));
        if let Ok(r) = parse_reply(l) {
            let mut again = Vec::new();
            r.encode_into(&mut again);
            prop_assert_eq!(again.pop(), Some(b'\r'));
            prop_assert_eq!(parse_reply(&again), Ok(r), "re-encoded {:?}", String::from_utf8_lossy(&again));
        }
        if let Ok(c) = Command::parse(l) {
            prop_assert_eq!(Command::parse(c.to_string().as_bytes()), Ok(c));
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), ..ProptestConfig::default() })]

    #[test]
    fn valid_replies_round_trip(r in arb_reply(), chunk in 1usize..8) {
        let mut b = Vec::new();
        r.encode_into(&mut b);
        let lines = split(&b, chunk);
        prop_assert_eq!(lines.len(), 1);
        let line = lines[0].as_ref().unwrap();
        prop_assert_eq!(parse_reply(line), Ok(r));
    }

    #[test]
    fn valid_commands_round_trip(c in arb_command()) {
        let mut b = Vec::new();
        c.encode_into(&mut b);
        prop_assert_eq!(b.pop(), Some(b'\r'));
        prop_assert_eq!(Command::parse(&b), Ok(c));
        prop_assert_eq!(parse_reply(&b), Ok(Reply::Echo(c)), "an echo is the command");
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in vec(any::<u8>(), 0..400), chunk in 1usize..80) {
        check_lines(&split(&bytes, chunk))?;
    }

    #[test]
    fn mutated_replies_never_panic(
        replies in vec(arb_reply(), 1..6),
        mutations in vec((0u8..6, any::<usize>(), any::<u8>()), 1..6),
        chunk in 1usize..32,
    ) {
        let mut b = Vec::new();
        for r in &replies {
            r.encode_into(&mut b);
        }
        // Bytes a corrupted reply is likely to hold.
        const NEAR: &[u8] = b"0123456789-+:=\r\nAVF!?^GEXMS ";
        for (op, pos, byte) in mutations {
            let at = pos % (b.len() + 1);
            let near = NEAR[usize::from(byte) % NEAR.len()];
            match op {
                0 => b.insert(at, byte),
                1 => b.insert(at, near),
                2 if at < b.len() => { b.remove(at); }
                3 if at < b.len() => b[at] = near,
                4 if at < b.len() => { let d = b[at..].to_vec(); b.splice(at..at, d.iter().take(20).copied()); }
                5 => b.truncate(at),
                _ => {}
            }
        }
        check_lines(&split(&b, chunk))?;
    }
}
