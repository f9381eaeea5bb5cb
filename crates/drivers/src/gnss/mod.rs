//! GPS and compass over NMEA 0183: fixes on `nav/fix`, true headings on `nav/heading`.
//!
//! Three layers, each usable alone: [`frame`] cuts bytes into lines and checks each line's
//! start, `*hh` checksum and address; [`decode`] turns GGA/RMC/VTG/HDT/HDG/THS into
//! [`robotx_msgs::GpsFix`] and [`robotx_msgs::Heading`] with receive latency and the stale and
//! jump flags; [`driver`] reads a serial port on its own thread and [`GpsNode`] publishes what
//! it decoded. [`replay`] puts a whole log through the same framing and decoding. Nothing
//! here panics on a device's bytes: every line that is not taken is counted by reason.

pub mod decode;
pub mod driver;
pub mod frame;

pub use decode::{DecodeParams, Decoded, Decoder, GnssCounts};
pub use driver::{GnssDriver, GnssError, GpsNode, ReceiveClock, UtcClock};
pub use frame::{LineFramer, Malformed, Sentence};

use robotx_msgs::Stamp;
use serde::Deserialize;

/// The GPS/compass section of the boat file.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GnssConfig {
    /// Serial device path.
    pub port: String,
    /// Baud rate (8N1).
    pub baud: u32,
    /// A fix older than this on arrival, s, is flagged stale (and velocity older is not used).
    pub stale_after_s: f64,
    /// Distance beyond speed × time between fixes before a fix is flagged a jump, m.
    pub jump_margin_m: f64,
    /// Speed assumed when the receiver reports none, for the jump check, m/s.
    pub max_speed_mps: f64,
    /// 1-sigma error given to headings, degrees.
    pub heading_sigma_deg: f64,
}

impl Default for GnssConfig {
    /// A Hemisphere Vector V102 (GPS + two-antenna heading) on the first USB serial adapter at
    /// its 19200 baud; thresholds from [`DecodeParams::default`].
    fn default() -> Self {
        let p = DecodeParams::default();
        Self {
            port: "/dev/ttyUSB0".into(),
            baud: 19_200,
            stale_after_s: p.stale_after_s,
            jump_margin_m: p.jump_margin_m,
            max_speed_mps: p.max_speed_mps,
            heading_sigma_deg: p.heading_sigma_deg,
        }
    }
}

impl GnssConfig {
    /// The decoder's part.
    pub fn decode_params(&self) -> DecodeParams {
        DecodeParams {
            stale_after_s: self.stale_after_s,
            jump_margin_m: self.jump_margin_m,
            max_speed_mps: self.max_speed_mps,
            heading_sigma_deg: self.heading_sigma_deg,
        }
    }
}

/// Framing and decoding together: what the serial thread runs and [`replay`] runs.
pub struct Gnss {
    framer: LineFramer,
    decoder: Decoder,
}

impl Gnss {
    /// A fresh stream.
    pub fn new(params: DecodeParams) -> Self {
        Self { framer: LineFramer::new(), decoder: Decoder::new(params) }
    }

    /// Feeds bytes; each finished line is stamped with `received()` (called once per line) and
    /// decoded, and `out` gets what it gave.
    pub fn push(&mut self, bytes: &[u8], received: &mut dyn FnMut() -> Stamp, out: &mut dyn FnMut(Decoded)) {
        let decoder = &mut self.decoder;
        self.framer.push(bytes, &mut |l| {
            if let Some(d) = decoder.line(l, received()) {
                out(d);
            }
        });
    }

    /// Ends the stream (a last line without terminator is taken).
    pub fn finish(&mut self, received: Stamp, out: &mut dyn FnMut(Decoded)) {
        let decoder = &mut self.decoder;
        self.framer.finish(&mut |l| {
            if let Some(d) = decoder.line(l, received) {
                out(d);
            }
        });
    }

    /// Forgets a partial line (the port was reopened).
    pub fn reset_line(&mut self) {
        self.framer.reset();
    }

    /// The counters.
    pub fn counts(&self) -> &GnssCounts {
        self.decoder.counts()
    }

    /// The counters, to add the port's.
    pub fn counts_mut(&mut self) -> &mut GnssCounts {
        self.decoder.counts_mut()
    }
}

/// Puts a whole log through framing and decoding. `received(n)` is the receive stamp of the
/// `n`th line (0-based; dropped pieces of stream count), so a replay can rebuild a pace.
pub fn replay(
    bytes: &[u8],
    params: DecodeParams,
    mut received: impl FnMut(u64) -> Stamp,
    mut out: impl FnMut(Decoded),
) -> GnssCounts {
    let mut g = Gnss::new(params);
    let mut n = 0u64;
    g.push(
        bytes,
        &mut || {
            let t = received(n);
            n += 1;
            t
        },
        &mut out,
    );
    let last = received(n);
    g.finish(last, &mut out);
    g.counts().clone()
}
