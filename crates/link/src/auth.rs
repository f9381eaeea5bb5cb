//! Signing on the shore, checking on the boat.
//!
//! The boat obeys a command only when, in this order: it is well formed; its key id is one the
//! boat holds; its tag is that key's HMAC of it; its nonce is not among the last
//! `nonce_window` seen (a replay); its sequence number is above the last accepted from that
//! key (an old or reordered command); and its sender's time is within `max_age_s` behind and
//! `max_ahead_s` ahead of the boat's. Each refusal is counted by reason. Only a command whose
//! tag checks can move the boat's state, so a forger cannot push the sequence number up and
//! lock the console out.

use crate::command::{self, LEN, Malformed, SIGNED, ShoreCommand};
use crate::key::Key;
use std::collections::{HashMap, HashSet, VecDeque};

/// Why a command was refused.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum Refusal {
    /// Not a well-formed command.
    #[error("malformed: {0}")]
    Malformed(#[from] Malformed),
    /// Signed with a key id the boat does not hold.
    #[error("unknown key id {0}")]
    UnknownKey(u32),
    /// The tag is not the key's HMAC of the command: forged or corrupted.
    #[error("bad signature")]
    BadSignature,
    /// A nonce already seen: a replayed command.
    #[error("replayed nonce {0:#018x}")]
    Replayed(u64),
    /// A sequence number at or below the last accepted.
    #[error("old sequence number {seq} (last accepted {last})")]
    OldSequence {
        /// The command's.
        seq: u64,
        /// The last accepted.
        last: u64,
    },
    /// Sent longer ago than `max_age_s`.
    #[error("stale: sent {age_s:.3} s ago")]
    Stale {
        /// Its age, s.
        age_s: f64,
    },
    /// Sent from further in the future than `max_ahead_s` (a clock off, or a forged time).
    #[error("from the future: {ahead_s:.3} s ahead")]
    Ahead {
        /// How far ahead, s.
        ahead_s: f64,
    },
}

/// Refusals by reason.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RefusalCounts {
    /// Commands accepted.
    pub accepted: u64,
    /// Malformed.
    pub malformed: u64,
    /// Unknown key id.
    pub unknown_key: u64,
    /// Bad signature.
    pub bad_signature: u64,
    /// Replayed nonce.
    pub replayed: u64,
    /// Old sequence number.
    pub old_sequence: u64,
    /// Stale.
    pub stale: u64,
    /// From the future.
    pub ahead: u64,
}

impl RefusalCounts {
    /// Every refusal.
    pub fn refused(&self) -> u64 {
        self.malformed
            + self.unknown_key
            + self.bad_signature
            + self.replayed
            + self.old_sequence
            + self.stale
            + self.ahead
    }

    fn count(&mut self, r: &Result<ShoreCommand, Refusal>) {
        match r {
            Ok(_) => self.accepted += 1,
            Err(Refusal::Malformed(_)) => self.malformed += 1,
            Err(Refusal::UnknownKey(_)) => self.unknown_key += 1,
            Err(Refusal::BadSignature) => self.bad_signature += 1,
            Err(Refusal::Replayed(_)) => self.replayed += 1,
            Err(Refusal::OldSequence { .. }) => self.old_sequence += 1,
            Err(Refusal::Stale { .. }) => self.stale += 1,
            Err(Refusal::Ahead { .. }) => self.ahead += 1,
        }
    }
}

/// The boat's limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VerifierParams {
    /// A command older than this is refused, s (the shore and the boat keep GPS or NTP time).
    pub max_age_s: f64,
    /// A command from further ahead than this is refused, s.
    pub max_ahead_s: f64,
    /// Nonces remembered.
    pub nonce_window: usize,
}

impl Default for VerifierParams {
    /// One second behind (the link's loss limit), half a second ahead, the last 4,096 nonces
    /// (over 13 minutes of commands at 5 Hz).
    fn default() -> Self {
        Self { max_age_s: 1.0, max_ahead_s: 0.5, nonce_window: 4096 }
    }
}

/// The boat's side: checks commands against its keys and its memory of what it accepted.
pub struct Verifier {
    keys: Vec<Key>,
    params: VerifierParams,
    last_seq: HashMap<u32, u64>,
    nonces: HashSet<u64>,
    order: VecDeque<u64>,
    counts: RefusalCounts,
}

impl Verifier {
    /// A verifier holding `keys`.
    pub fn new(keys: Vec<Key>, params: VerifierParams) -> Self {
        Self {
            keys,
            params,
            last_seq: HashMap::new(),
            nonces: HashSet::new(),
            order: VecDeque::new(),
            counts: RefusalCounts::default(),
        }
    }

    /// Counts so far.
    pub fn counts(&self) -> RefusalCounts {
        self.counts
    }

    /// Checks `bytes` at the boat's time `now_ns` (ns since the Unix epoch); a command
    /// accepted is remembered (its nonce and sequence number).
    pub fn verify(&mut self, bytes: &[u8], now_ns: i64) -> Result<ShoreCommand, Refusal> {
        let r = self.check(bytes, now_ns);
        self.counts.count(&r);
        if let Err(e) = &r {
            tracing::debug!(refusal = %e, "shore command refused");
        }
        r
    }

    /// The command in `bytes` if it is well formed and signed by a key held, whatever its
    /// freshness; nothing is remembered. The gate uses it to obey a late e-stop.
    pub fn authentic(&self, bytes: &[u8]) -> Result<ShoreCommand, Refusal> {
        let c = ShoreCommand::parse(bytes)?;
        let key = self.keys.iter().find(|k| k.id == c.key_id).ok_or(Refusal::UnknownKey(c.key_id))?;
        debug_assert_eq!(bytes.len(), LEN);
        if !command::tag_matches(key.bytes(), &bytes[..SIGNED], &bytes[SIGNED..]) {
            return Err(Refusal::BadSignature);
        }
        Ok(c)
    }

    fn check(&mut self, bytes: &[u8], now_ns: i64) -> Result<ShoreCommand, Refusal> {
        let c = self.authentic(bytes)?;
        if self.nonces.contains(&c.nonce) {
            return Err(Refusal::Replayed(c.nonce));
        }
        if let Some(&last) = self.last_seq.get(&c.key_id)
            && c.seq <= last
        {
            return Err(Refusal::OldSequence { seq: c.seq, last });
        }
        let age_s = (now_ns as i128 - c.sent_ns as i128) as f64 * 1e-9;
        if age_s > self.params.max_age_s {
            return Err(Refusal::Stale { age_s });
        }
        if -age_s > self.params.max_ahead_s {
            return Err(Refusal::Ahead { ahead_s: -age_s });
        }
        self.last_seq.insert(c.key_id, c.seq);
        self.nonces.insert(c.nonce);
        self.order.push_back(c.nonce);
        while self.order.len() > self.params.nonce_window {
            if let Some(old) = self.order.pop_front() {
                self.nonces.remove(&old);
            }
        }
        Ok(c)
    }
}

/// The shore's side: numbers, stamps and signs each command.
pub struct Signer {
    key: Key,
    seq: u64,
    rng: rand::rngs::StdRng,
}

impl Signer {
    /// A signer whose sequence numbers start above `first_seq`. A console starts at its
    /// clock's microseconds since the epoch, so a restarted console keeps numbering upward and
    /// the boat does not have to forget anything.
    pub fn new(key: Key, first_seq: u64) -> Self {
        use rand::SeedableRng;
        Self { key, seq: first_seq, rng: rand::rngs::StdRng::from_os_rng() }
    }

    /// The same with a seeded nonce source (tests).
    pub fn seeded(key: Key, first_seq: u64, seed: u64) -> Self {
        use rand::SeedableRng;
        Self { key, seq: first_seq, rng: rand::rngs::StdRng::seed_from_u64(seed) }
    }

    /// The next command of `kind` sent at `sent_ns`, with `thrust` for a `Thrust` command.
    pub fn sign(&mut self, kind: command::CommandKind, thrust: (f32, f32), sent_ns: i64) -> [u8; LEN] {
        use rand::Rng;
        self.seq += 1;
        let (left, right) = if kind == command::CommandKind::Thrust { thrust } else { (0.0, 0.0) };
        ShoreCommand { kind, key_id: self.key.id, seq: self.seq, nonce: self.rng.random(), sent_ns, left, right }
            .encode(self.key.bytes())
    }

    /// The last sequence number used.
    pub fn seq(&self) -> u64 {
        self.seq
    }
}
