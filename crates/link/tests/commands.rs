//! Signed shore commands: accepted when authentic, fresh and new; refused and counted by
//! reason when forged, corrupted, replayed, out of sequence, stale or from the future; the
//! gate's e-stop, mode and link-loss rules; the key file's checks.

use proptest::prelude::*;
use robotx_link::command::{LEN, SIGNED};
use robotx_link::{
    CommandKind, Key, KeyError, Refusal, ShoreCommand, ShoreGate, ShoreMode, Signer, Verifier, VerifierParams,
};

const T0: i64 = 1_766_000_000_000_000_000;
const MS: i64 = 1_000_000;

fn key(id: u32, fill: u8) -> Key {
    Key::new(id, &[fill; 32]).unwrap()
}

fn pair() -> (Signer, Verifier) {
    (Signer::seeded(key(7, 0xA5), 1_000, 42), Verifier::new(vec![key(7, 0xA5)], VerifierParams::default()))
}

#[test]
fn an_authentic_fresh_command_is_accepted_with_its_fields() {
    let (mut s, mut v) = pair();
    let b = s.sign(CommandKind::Thrust, (0.25, -0.5), T0);
    let c = v.verify(&b, T0 + 20 * MS).unwrap();
    assert_eq!((c.kind, c.key_id, c.seq, c.sent_ns, c.left, c.right), (CommandKind::Thrust, 7, 1_001, T0, 0.25, -0.5));
    let c = v.verify(&s.sign(CommandKind::Heartbeat, (0.9, 0.9), T0 + 200 * MS), T0 + 210 * MS).unwrap();
    assert_eq!((c.kind, c.left, c.right), (CommandKind::Heartbeat, 0.0, 0.0), "no thrust on a heartbeat");
    assert_eq!(v.counts().accepted, 2);
    assert_eq!(v.counts().refused(), 0);
}

#[test]
fn forged_corrupted_replayed_old_stale_and_future_commands_are_refused_by_reason() {
    let (mut s, mut v) = pair();
    let good = s.sign(CommandKind::Manual, (0.0, 0.0), T0);
    assert!(v.verify(&good, T0).is_ok());

    // Forged: the right key id, the wrong key.
    let mut forger = Signer::seeded(key(7, 0x5A), 5_000, 1);
    assert_eq!(v.verify(&forger.sign(CommandKind::EStop, (0.0, 0.0), T0), T0), Err(Refusal::BadSignature));
    // Another key id.
    let mut stranger = Signer::seeded(key(8, 0xA5), 5_000, 2);
    assert_eq!(v.verify(&stranger.sign(CommandKind::Auto, (0.0, 0.0), T0), T0), Err(Refusal::UnknownKey(8)));
    // The same bytes again.
    let c = ShoreCommand::parse(&good).unwrap();
    assert_eq!(v.verify(&good, T0 + MS), Err(Refusal::Replayed(c.nonce)));
    // A new nonce under an old sequence number, properly signed (a console bug, or a
    // reordered network): refused.
    let old = ShoreCommand { nonce: c.nonce ^ 1, ..c }.encode(key(7, 0xA5).bytes());
    assert_eq!(v.verify(&old, T0 + MS), Err(Refusal::OldSequence { seq: c.seq, last: c.seq }));
    // Stale and from the future.
    let late = s.sign(CommandKind::Heartbeat, (0.0, 0.0), T0);
    assert!(matches!(v.verify(&late, T0 + 1_500 * MS), Err(Refusal::Stale { age_s }) if (age_s - 1.5).abs() < 1e-9));
    let ahead = s.sign(CommandKind::Heartbeat, (0.0, 0.0), T0 + 2_000 * MS);
    assert!(matches!(v.verify(&ahead, T0), Err(Refusal::Ahead { .. })));
    // Malformed: short, wrong magic, thrust out of range.
    assert!(matches!(v.verify(&good[..79], T0), Err(Refusal::Malformed(_))));
    let mut bad = good;
    bad[0] = b'X';
    assert!(matches!(v.verify(&bad, T0), Err(Refusal::Malformed(_))));
    let wild = ShoreCommand { kind: CommandKind::Thrust, left: 1.5, seq: 9_999, nonce: 3, sent_ns: T0, ..c };
    assert!(matches!(v.verify(&wild.encode(key(7, 0xA5).bytes()), T0), Err(Refusal::Malformed(_))));
    let nan = ShoreCommand { kind: CommandKind::Thrust, left: f32::NAN, seq: 9_999, nonce: 4, sent_ns: T0, ..c };
    assert!(matches!(v.verify(&nan.encode(key(7, 0xA5).bytes()), T0), Err(Refusal::Malformed(_))));

    let n = v.counts();
    assert_eq!(
        (n.accepted, n.bad_signature, n.unknown_key, n.replayed, n.old_sequence, n.stale, n.ahead, n.malformed),
        (1, 1, 1, 1, 1, 1, 1, 4)
    );
    // The refusals moved nothing: the next authentic command is accepted.
    assert!(v.verify(&s.sign(CommandKind::Heartbeat, (0.0, 0.0), T0 + 10 * MS), T0 + 10 * MS).is_ok());
}

#[test]
fn every_single_bit_flip_of_a_signed_command_is_refused() {
    let (mut s, _) = pair();
    let good = s.sign(CommandKind::Thrust, (0.3, 0.3), T0);
    for bit in 0..LEN * 8 {
        let mut v = Verifier::new(vec![key(7, 0xA5)], VerifierParams::default());
        let mut b = good;
        b[bit / 8] ^= 1 << (bit % 8);
        let r = v.verify(&b, T0);
        // A flip in the key id may name an unknown key; anywhere else it is malformed or a
        // bad signature. Never accepted.
        assert!(
            matches!(r, Err(Refusal::BadSignature | Refusal::Malformed(_) | Refusal::UnknownKey(_))),
            "bit {bit}: {r:?}"
        );
        if bit >= SIGNED * 8 {
            assert_eq!(r, Err(Refusal::BadSignature), "a flip in the tag, bit {bit}");
        }
    }
}

#[test]
fn a_forgotten_nonce_is_still_refused_by_its_sequence_number() {
    let mut s = Signer::seeded(key(1, 9), 0, 5);
    let mut v = Verifier::new(vec![key(1, 9)], VerifierParams { nonce_window: 8, ..Default::default() });
    let first = s.sign(CommandKind::Heartbeat, (0.0, 0.0), T0);
    assert!(v.verify(&first, T0).is_ok());
    for k in 1..=20 {
        assert!(v.verify(&s.sign(CommandKind::Heartbeat, (0.0, 0.0), T0 + k * MS), T0 + k * MS).is_ok());
    }
    assert!(matches!(v.verify(&first, T0 + 21 * MS), Err(Refusal::OldSequence { seq: 1, last: 21 })));
}

#[test]
fn the_gate_zeroes_manual_thrust_a_second_after_the_link_goes_and_always_obeys_an_estop() {
    let mut s = Signer::seeded(key(3, 0x11), 0, 9);
    let mut g = ShoreGate::new(vec![key(3, 0x11)], VerifierParams::default(), 1.0);
    assert_eq!(g.output(T0).manual, None, "auto mode at start: the shore drives nothing");
    g.receive(&s.sign(CommandKind::Manual, (0.0, 0.0), T0), T0).unwrap();
    assert_eq!(g.output(T0).manual, Some((0.0, 0.0)), "taking the boat starts stopped");
    // Sticks at 10 Hz for a second.
    for k in 1..=10 {
        let t = T0 + k * 100 * MS;
        g.receive(&s.sign(CommandKind::Thrust, (0.6, 0.4), t), t).unwrap();
    }
    let last = T0 + 1_000 * MS;
    assert_eq!(g.output(last + 999 * MS).manual, Some((0.6, 0.4)));
    let lost = g.output(last + 1_000 * MS);
    assert_eq!((lost.manual, lost.link_alive, lost.mode), (Some((0.0, 0.0)), false, ShoreMode::Manual));

    // Back: the link comes back with a heartbeat, the stick holds again.
    let t = last + 1_500 * MS;
    g.receive(&s.sign(CommandKind::Heartbeat, (0.0, 0.0), t), t).unwrap();
    assert_eq!(g.output(t).manual, Some((0.6, 0.4)));

    // A forged e-stop does nothing; an authentic one 3 s late is obeyed.
    let mut forger = Signer::seeded(key(3, 0x22), 1_000_000, 1);
    assert!(g.receive(&forger.sign(CommandKind::EStop, (0.0, 0.0), t), t).is_err());
    assert!(!g.output(t).estop);
    let stop = s.sign(CommandKind::EStop, (0.0, 0.0), t - 3_000 * MS);
    assert!(matches!(g.receive(&stop, t), Err(Refusal::Stale { .. })));
    let o = g.output(t);
    assert!(o.estop && o.manual == Some((0.0, 0.0)), "{o:?}");
    assert_eq!(g.obeyed_late_estops(), 1);
    // Only an accepted release lifts it; a replayed one does not.
    let rel = s.sign(CommandKind::Release, (0.0, 0.0), t + 10 * MS);
    g.receive(&rel, t + 10 * MS).unwrap();
    assert!(!g.output(t + 10 * MS).estop);
    g.receive(&s.sign(CommandKind::EStop, (0.0, 0.0), t + 20 * MS), t + 20 * MS).unwrap();
    assert!(g.receive(&rel, t + 30 * MS).is_err());
    assert!(g.output(t + 30 * MS).estop, "a replayed release is refused");
    // Auto hands the boat back.
    g.receive(&s.sign(CommandKind::Auto, (0.0, 0.0), t + 40 * MS), t + 40 * MS).unwrap();
    assert_eq!(g.output(t + 40 * MS).manual, None);
}

#[test]
fn key_files_are_read_as_hex_and_refused_when_open_to_others_short_or_not_hex() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("shore.key");
    let write = |text: &str, mode: u32| {
        std::fs::write(&p, text).unwrap();
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(mode)).unwrap();
    };
    write(&format!("{}\n", "0f".repeat(32)), 0o600);
    let k = Key::from_file(1, &p).unwrap();
    assert_eq!(k.bytes(), &[0x0f; 32][..]);
    write(&"0f".repeat(32), 0o644);
    assert!(matches!(Key::from_file(1, &p), Err(KeyError::Permissions { mode: 0o644, .. })));
    write(&"0f".repeat(16), 0o600);
    let e = Key::from_file(1, &p).unwrap_err();
    assert!(matches!(e, KeyError::Short { got: 16, .. }), "{e}");
    write("zz", 0o600);
    assert!(matches!(Key::from_file(1, &p), Err(KeyError::NotHex { .. })));
    let e = Key::from_file(1, &dir.path().join("none")).unwrap_err();
    assert!(e.to_string().contains("none"), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 20_000, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_are_never_accepted(bytes in proptest::collection::vec(any::<u8>(), 0..200)) {
        let mut v = Verifier::new(vec![key(7, 0xA5)], VerifierParams::default());
        prop_assert!(v.verify(&bytes, T0).is_err());
    }

    #[test]
    fn mutated_commands_are_never_accepted(
        at in proptest::collection::vec((0usize..LEN, 1u8..=255), 1..6),
        kind in 0u8..6,
    ) {
        let (mut s, mut v) = pair();
        let kinds = [CommandKind::Heartbeat, CommandKind::EStop, CommandKind::Release,
            CommandKind::Auto, CommandKind::Manual, CommandKind::Thrust];
        let good = s.sign(kinds[kind as usize], (0.1, -0.1), T0);
        let mut b = good;
        for (i, x) in &at {
            b[*i] ^= x;
        }
        if b != good {
            prop_assert!(v.verify(&b, T0).is_err());
        }
    }
}
