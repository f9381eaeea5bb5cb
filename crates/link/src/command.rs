//! A shore command on the wire: 80 bytes, little-endian, signed with HMAC-SHA256.
//!
//! | bytes | field |
//! |---|---|
//! | 0..4 | magic `RXSC` |
//! | 4 | version (1) |
//! | 5 | kind ([`CommandKind`]) |
//! | 6..8 | zero |
//! | 8..12 | key id (which pre-shared key signed it) |
//! | 12..20 | sequence number, strictly increasing per sender |
//! | 20..28 | nonce, random per command |
//! | 28..36 | sender's time, ns since the Unix epoch |
//! | 36..40 | port thrust, f32 -1..1 (`Thrust` only, else 0) |
//! | 40..44 | starboard thrust, f32 |
//! | 44..48 | zero |
//! | 48..80 | `HMAC-SHA256(key, bytes[0..48])` |
//!
//! The tag covers every other byte, so any change to a signed command is a bad signature.

use hmac::{Hmac, KeyInit, Mac};
use sha2::Sha256;

/// Bytes in a command.
pub const LEN: usize = 80;
/// Bytes covered by the tag.
pub const SIGNED: usize = 48;
const MAGIC: [u8; 4] = *b"RXSC";
const VERSION: u8 = 1;

/// What the shore asks of the boat.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum CommandKind {
    /// The console is there (sent at 5 Hz when nothing else is).
    Heartbeat = 0,
    /// Stop the motors now.
    EStop = 1,
    /// Release the shore's e-stop (never another source's).
    Release = 2,
    /// Hand the boat to the autonomy.
    Auto = 3,
    /// Take the boat in manual: only the shore's thrust, zero when it stops coming.
    Manual = 4,
    /// Thrust, in manual mode.
    Thrust = 5,
}

impl CommandKind {
    fn from_u8(b: u8) -> Option<Self> {
        Some(match b {
            0 => Self::Heartbeat,
            1 => Self::EStop,
            2 => Self::Release,
            3 => Self::Auto,
            4 => Self::Manual,
            5 => Self::Thrust,
            _ => return None,
        })
    }
}

/// A command as decoded (its signature already checked, see [`crate::Verifier`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShoreCommand {
    /// What it asks.
    pub kind: CommandKind,
    /// The key that signed it.
    pub key_id: u32,
    /// The sender's sequence number.
    pub seq: u64,
    /// Its nonce.
    pub nonce: u64,
    /// The sender's time, ns since the Unix epoch.
    pub sent_ns: i64,
    /// Port thrust, -1..1.
    pub left: f32,
    /// Starboard thrust, -1..1.
    pub right: f32,
}

/// Why bytes are not a well-formed command (before any signature is checked).
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum Malformed {
    /// Not 80 bytes.
    #[error("{0} bytes, a command is 80")]
    Length(usize),
    /// Not `RXSC`.
    #[error("no RXSC magic")]
    Magic,
    /// Another protocol version.
    #[error("version {0}, this boat speaks 1")]
    Version(u8),
    /// An unknown kind.
    #[error("unknown command kind {0}")]
    Kind(u8),
    /// Reserved bytes not zero.
    #[error("reserved bytes set")]
    Reserved,
    /// Thrust not a number in -1..1, or thrust on a command that carries none.
    #[error("thrust {0} / {1} out of -1..1")]
    Thrust(f32, f32),
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    let mut a = [0u8; 4];
    a.copy_from_slice(&b[at..at + 4]);
    u32::from_le_bytes(a)
}

fn u64_at(b: &[u8], at: usize) -> u64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[at..at + 8]);
    u64::from_le_bytes(a)
}

/// HMAC-SHA256 of `signed` under `key`.
pub fn tag(key: &[u8], signed: &[u8]) -> [u8; 32] {
    // HMAC takes a key of any length; an empty one is refused when a key is loaded.
    let mut mac = match Hmac::<Sha256>::new_from_slice(key) {
        Ok(m) => m,
        Err(_) => return [0; 32],
    };
    mac.update(signed);
    mac.finalize().into_bytes().into()
}

/// True when `tag` is the HMAC of `signed` under `key` (compared in constant time).
pub fn tag_matches(key: &[u8], signed: &[u8], tag: &[u8]) -> bool {
    match Hmac::<Sha256>::new_from_slice(key) {
        Ok(mut m) => {
            m.update(signed);
            m.verify_slice(tag).is_ok()
        }
        Err(_) => false,
    }
}

impl ShoreCommand {
    /// The 80 signed bytes.
    pub fn encode(&self, key: &[u8]) -> [u8; LEN] {
        let mut b = [0u8; LEN];
        b[0..4].copy_from_slice(&MAGIC);
        b[4] = VERSION;
        b[5] = self.kind as u8;
        b[8..12].copy_from_slice(&self.key_id.to_le_bytes());
        b[12..20].copy_from_slice(&self.seq.to_le_bytes());
        b[20..28].copy_from_slice(&self.nonce.to_le_bytes());
        b[28..36].copy_from_slice(&self.sent_ns.to_le_bytes());
        b[36..40].copy_from_slice(&self.left.to_le_bytes());
        b[40..44].copy_from_slice(&self.right.to_le_bytes());
        let t = tag(key, &b[..SIGNED]);
        b[SIGNED..].copy_from_slice(&t);
        b
    }

    /// Reads the fields of `b`, refusing anything malformed; the tag is not checked here.
    pub fn parse(b: &[u8]) -> Result<Self, Malformed> {
        if b.len() != LEN {
            return Err(Malformed::Length(b.len()));
        }
        if b[0..4] != MAGIC {
            return Err(Malformed::Magic);
        }
        if b[4] != VERSION {
            return Err(Malformed::Version(b[4]));
        }
        let kind = CommandKind::from_u8(b[5]).ok_or(Malformed::Kind(b[5]))?;
        if b[6..8] != [0, 0] || b[44..48] != [0; 4] {
            return Err(Malformed::Reserved);
        }
        let left = f32::from_bits(u32_at(b, 36));
        let right = f32::from_bits(u32_at(b, 40));
        let in_range = |v: f32| v.is_finite() && (-1.0..=1.0).contains(&v);
        let ok = if kind == CommandKind::Thrust {
            in_range(left) && in_range(right)
        } else {
            left.to_bits() == 0 && right.to_bits() == 0
        };
        if !ok {
            return Err(Malformed::Thrust(left, right));
        }
        Ok(Self {
            kind,
            key_id: u32_at(b, 8),
            seq: u64_at(b, 12),
            nonce: u64_at(b, 20),
            sent_ns: u64_at(b, 28) as i64,
            left,
            right,
        })
    }
}
