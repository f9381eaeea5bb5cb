//! The hydrophone DAQ's frame on the wire: one UDP datagram, little-endian.
//!
//! ```text
//! offset size field
//!      0    4 magic "RXHD"
//!      4    1 version (1)
//!      5    1 flags: bit 0 set when device_time_ns is valid (a PTP- or GPS-disciplined DAQ)
//!      6    2 channels (1..=16)
//!      8    4 seq: frame counter, +1 per datagram, wraps at 2^32
//!     12    4 sample rate per channel, Hz (> 0)
//!     16    8 first_sample: index of the frame's first sample per channel since the DAQ started
//!     24    8 device_time_ns: the DAQ's clock at first_sample, ns since the Unix epoch
//!     32    2 samples per channel in this frame (>= 1)
//!     34    2 reserved, 0
//!     36  2cn samples: int16, interleaved [s0c0, s0c1, .., s1c0, ..]
//! 36+2cn    4 CRC-32 (ISO-HDLC, zlib's) of every byte before it
//! ```
//!
//! `first_sample` makes loss exact (the samples between two frames are counted, not guessed
//! from `seq`), and lets reordered frames be put back in place.

use thiserror::Error;

/// The frame's first four bytes.
pub const MAGIC: [u8; 4] = *b"RXHD";
/// The version this decoder reads.
pub const VERSION: u8 = 1;
/// Header bytes before the samples.
pub const HEADER_LEN: usize = 36;
/// The CRC's bytes after the samples.
pub const CRC_LEN: usize = 4;
/// Most channels a frame may carry.
pub const MAX_CHANNELS: u16 = 16;
/// The largest UDP payload over IPv4.
pub const MAX_DATAGRAM: usize = 65_507;
/// `flags` bit: `device_time_ns` is valid.
pub const FLAG_DEVICE_TIME: u8 = 1;

/// CRC-32/ISO-HDLC (zlib's `crc32`): what DAQ firmware libraries compute.
const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

/// A frame's header.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameHeader {
    /// Flags (`FLAG_DEVICE_TIME`).
    pub flags: u8,
    /// Channels.
    pub channels: u16,
    /// Frame counter.
    pub seq: u32,
    /// Samples per second per channel.
    pub sample_rate_hz: u32,
    /// Index of the first sample per channel.
    pub first_sample: u64,
    /// The DAQ's clock at `first_sample`, ns (valid with `FLAG_DEVICE_TIME`).
    pub device_time_ns: u64,
    /// Samples per channel.
    pub samples_per_channel: u16,
}

impl FrameHeader {
    /// Datagram length of a frame with this header.
    pub fn frame_len(&self) -> usize {
        HEADER_LEN + 2 * self.channels as usize * self.samples_per_channel as usize + CRC_LEN
    }
}

/// A decoded frame: its header and its samples as little-endian bytes (read in place).
#[derive(Clone, Copy, Debug)]
pub struct Frame<'a> {
    /// The header.
    pub header: FrameHeader,
    /// `2 * channels * samples_per_channel` bytes of little-endian int16.
    pub samples: &'a [u8],
}

impl Frame<'_> {
    /// Sample `i` of the interleaved payload.
    pub fn sample(&self, i: usize) -> i16 {
        i16::from_le_bytes([self.samples[2 * i], self.samples[2 * i + 1]])
    }
}

/// Why a datagram is not a frame.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum FrameError {
    /// Shorter than a header and a CRC.
    #[error("datagram of {0} bytes is shorter than a frame's header and CRC")]
    TooShort(usize),
    /// Not "RXHD".
    #[error("bad magic {0:02x?}")]
    BadMagic([u8; 4]),
    /// A version this decoder does not read.
    #[error("frame version {0}, this decoder reads {VERSION}")]
    Version(u8),
    /// Zero channels or more than `MAX_CHANNELS`.
    #[error("{0} channels (1..={MAX_CHANNELS} allowed)")]
    Channels(u16),
    /// A zero sample rate.
    #[error("sample rate 0 Hz")]
    ZeroRate,
    /// No samples.
    #[error("frame with no samples")]
    NoSamples,
    /// The length does not match the header.
    #[error("datagram of {got} bytes, the header says {expected}")]
    Length {
        /// From the header.
        expected: usize,
        /// Received.
        got: usize,
    },
    /// The CRC does not match.
    #[error("CRC {got:08x}, computed {computed:08x}")]
    Crc {
        /// In the frame.
        got: u32,
        /// Over the bytes received.
        computed: u32,
    },
}

fn u16_at(b: &[u8], at: usize) -> u16 {
    u16::from_le_bytes([b[at], b[at + 1]])
}
fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}
fn u64_at(b: &[u8], at: usize) -> u64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[at..at + 8]);
    u64::from_le_bytes(a)
}

/// Decodes one datagram. Every check happens before a sample is read, so a refused datagram
/// never yields a partial frame.
pub fn decode(d: &[u8]) -> Result<Frame<'_>, FrameError> {
    if d.len() < HEADER_LEN + CRC_LEN {
        return Err(FrameError::TooShort(d.len()));
    }
    let magic = [d[0], d[1], d[2], d[3]];
    if magic != MAGIC {
        return Err(FrameError::BadMagic(magic));
    }
    if d[4] != VERSION {
        return Err(FrameError::Version(d[4]));
    }
    let header = FrameHeader {
        flags: d[5],
        channels: u16_at(d, 6),
        seq: u32_at(d, 8),
        sample_rate_hz: u32_at(d, 12),
        first_sample: u64_at(d, 16),
        device_time_ns: u64_at(d, 24),
        samples_per_channel: u16_at(d, 32),
    };
    if header.channels == 0 || header.channels > MAX_CHANNELS {
        return Err(FrameError::Channels(header.channels));
    }
    if header.sample_rate_hz == 0 {
        return Err(FrameError::ZeroRate);
    }
    if header.samples_per_channel == 0 {
        return Err(FrameError::NoSamples);
    }
    let expected = header.frame_len();
    if d.len() != expected {
        return Err(FrameError::Length { expected, got: d.len() });
    }
    let body = expected - CRC_LEN;
    let got = u32_at(d, body);
    let computed = CRC.checksum(&d[..body]);
    if got != computed {
        return Err(FrameError::Crc { got, computed });
    }
    Ok(Frame { header, samples: &d[HEADER_LEN..body] })
}

/// Encodes a frame into `out` (cleared first): what a DAQ sends, and what the tests' fake DAQ
/// sends. `samples.len()` must be `channels * samples_per_channel`; returns `false` (and
/// leaves `out` empty) when it is not or the frame would not fit a datagram.
pub fn encode(header: &FrameHeader, samples: &[i16], out: &mut Vec<u8>) -> bool {
    out.clear();
    let n = header.channels as usize * header.samples_per_channel as usize;
    if samples.len() != n || header.frame_len() > MAX_DATAGRAM {
        return false;
    }
    out.extend_from_slice(&MAGIC);
    out.push(VERSION);
    out.push(header.flags);
    out.extend_from_slice(&header.channels.to_le_bytes());
    out.extend_from_slice(&header.seq.to_le_bytes());
    out.extend_from_slice(&header.sample_rate_hz.to_le_bytes());
    out.extend_from_slice(&header.first_sample.to_le_bytes());
    out.extend_from_slice(&header.device_time_ns.to_le_bytes());
    out.extend_from_slice(&header.samples_per_channel.to_le_bytes());
    out.extend_from_slice(&[0, 0]);
    for s in samples {
        out.extend_from_slice(&s.to_le_bytes());
    }
    let crc = CRC.checksum(out);
    out.extend_from_slice(&crc.to_le_bytes());
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header() -> FrameHeader {
        FrameHeader {
            flags: 0,
            channels: 4,
            seq: 7,
            sample_rate_hz: 250_000,
            first_sample: 1_000,
            device_time_ns: 0,
            samples_per_channel: 3,
        }
    }

    #[test]
    fn a_frame_round_trips_and_every_corruption_is_refused() {
        let samples: Vec<i16> = (0..12).map(|i| (i * 1000 - 6000) as i16).collect();
        let mut d = Vec::new();
        assert!(encode(&header(), &samples, &mut d));
        assert_eq!(d.len(), header().frame_len());
        let f = decode(&d).unwrap();
        assert_eq!(f.header, header());
        assert_eq!((0..12).map(|i| f.sample(i)).collect::<Vec<_>>(), samples);
        // zlib's crc32 of "123456789" is cbf43926: the CRC is the standard one.
        assert_eq!(CRC.checksum(b"123456789"), 0xcbf4_3926);

        for i in 0..d.len() {
            let mut bad = d.clone();
            bad[i] ^= 0x10;
            assert!(decode(&bad).is_err(), "a flipped bit at byte {i} was accepted");
        }
        assert_eq!(decode(&d[..d.len() - 1]).unwrap_err(), FrameError::Length { expected: d.len(), got: d.len() - 1 });
        assert_eq!(decode(&d[..10]).unwrap_err(), FrameError::TooShort(10));
        assert!(!encode(&header(), &samples[..11], &mut d));
        assert!(d.is_empty());
    }
}
