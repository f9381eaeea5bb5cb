//! Sentences to messages: GGA (with RMC/VTG velocity) to [`GpsFix`], HDT/HDG/THS to
//! [`Heading`], with the receive latency, the stale and the jump flags.
//!
//! GGA, RMC, VTG and HDT are read by the `nmea` crate (0.8). It has no parser for HDG (its
//! `SentenceType::HDG` parses as `Unsupported`) nor THS (not a type it knows), so those two are
//! read here. A fix is published per GGA (position, quality, satellites, HDOP, altitude);
//! speed and course come from the newest RMC or VTG no older than the stale threshold
//! (receivers send GGA before RMC/VTG of the same epoch, so it is the previous epoch's).
//!
//! Time: GGA and RMC carry the UTC time of day only. It is put on the driver's clock (UTC
//! nanoseconds, the Realtime executor's clock) in the day of the receive time, moved by a day
//! when that is more than 12 h away: a fix of 23:59:59.9 received at 00:00:00.1 belongs to the
//! day before. RMC's date checks the result; a disagreement (the host clock is not UTC) is
//! counted and warned about once.

use super::frame::{Malformed, Sentence};
use nmea::ParseResult;
use nmea::sentences::FixType;
use nmea::sentences::rmc::RmcStatusOfFix;
use robotx_msgs::{FixQuality, GpsFix, Heading, Stamp};
use std::collections::BTreeMap;

const DAY_NS: i64 = 86_400_000_000_000;
const KNOT_MPS: f64 = 1852.0 / 3600.0;

/// What the decoder publishes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Decoded {
    /// A position, for `nav/fix`.
    Fix(GpsFix),
    /// A true heading, for `nav/heading`.
    Heading(Heading),
}

/// The decoder's thresholds (from [`super::GnssConfig`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DecodeParams {
    /// A fix older than this on arrival, s, is stale; so is velocity older than this.
    pub stale_after_s: f64,
    /// Distance allowed beyond speed × time between fixes before a fix is a jump, m.
    pub jump_margin_m: f64,
    /// The speed assumed when the receiver reports none, m/s.
    pub max_speed_mps: f64,
    /// 1-sigma error put on headings, degrees.
    pub heading_sigma_deg: f64,
}

impl Default for DecodeParams {
    fn default() -> Self {
        Self { stale_after_s: 1.5, jump_margin_m: 10.0, max_speed_mps: 10.0, heading_sigma_deg: 0.5 }
    }
}

/// Every line counted: checksum-valid sentences by type and talker, the rest by reason.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct GnssCounts {
    /// Lines seen (a dropped piece of stream counts as one).
    pub lines: u64,
    /// Checksum-valid sentences by type (`GGA`, `HDT`, ...; proprietary by maker and type).
    pub sentences: BTreeMap<String, u64>,
    /// Checksum-valid sentences by talker id.
    pub talkers: BTreeMap<String, u64>,
    /// Lines dropped, by reason.
    pub malformed: BTreeMap<Malformed, u64>,
    /// Valid sentences of a type nothing here reads (GSA, GSV, MWV, ...).
    pub ignored: u64,
    /// Sentences that said "no data": GGA without position, RMC status V, empty HDT, THS mode V.
    pub no_data: u64,
    /// HDG without a variation (and no RMC variation known): no true heading.
    pub no_variation: u64,
    /// Fixes decoded.
    pub fixes: u64,
    /// Headings decoded.
    pub headings: u64,
    /// Fixes flagged stale.
    pub stale: u64,
    /// Fixes flagged as jumps.
    pub jumps: u64,
    /// RMC date and time disagreeing with the receive clock by more than 12 h.
    pub date_mismatch: u64,
    /// Decoded messages lost because the node did not take them fast enough.
    pub dropped: u64,
    /// Times the serial port was (re)opened.
    pub opens: u64,
    /// Serial errors (port gone, read failed).
    pub port_errors: u64,
}

impl GnssCounts {
    /// All dropped lines.
    pub fn malformed_total(&self) -> u64 {
        self.malformed.values().sum()
    }

    /// Sentences of type `kind`.
    pub fn of(&self, kind: &str) -> u64 {
        self.sentences.get(kind).copied().unwrap_or(0)
    }

    fn bad(&mut self, why: Malformed) {
        *self.malformed.entry(why).or_default() += 1;
    }
}

#[derive(Clone, Copy)]
struct Velocity {
    received: Stamp,
    sog_mps: f32,
    cog_rad: f32,
}

/// Lines in, fixes and headings out. Pure: time is the receive stamp given with each line.
pub struct Decoder {
    params: DecodeParams,
    counts: GnssCounts,
    velocity: Option<Velocity>,
    /// The last fix's time, for repeats.
    last_time: Option<Stamp>,
    /// The last fix that was checked for a jump: its position is the next one's reference.
    last_fix: Option<GpsFix>,
    /// Magnetic variation from RMC, degrees east.
    variation_deg: Option<f64>,
    warned_date: bool,
}

impl Decoder {
    /// A decoder with `params`.
    pub fn new(params: DecodeParams) -> Self {
        Self {
            params,
            counts: GnssCounts::default(),
            velocity: None,
            last_time: None,
            last_fix: None,
            variation_deg: None,
            warned_date: false,
        }
    }

    /// The counters so far.
    pub fn counts(&self) -> &GnssCounts {
        &self.counts
    }

    /// The counters, to add the port's own.
    pub fn counts_mut(&mut self) -> &mut GnssCounts {
        &mut self.counts
    }

    /// One line (or the framer's reason for dropping one), received at `received` (its last
    /// byte, on the driver's clock).
    pub fn line(&mut self, line: Result<&[u8], Malformed>, received: Stamp) -> Option<Decoded> {
        self.counts.lines += 1;
        let s = match line.and_then(Sentence::parse) {
            Ok(s) => s,
            Err(why) => {
                self.counts.bad(why);
                tracing::debug!(reason = why.name(), "NMEA line dropped");
                return None;
            }
        };
        *self.counts.sentences.entry(s.kind.to_owned()).or_default() += 1;
        *self.counts.talkers.entry(s.talker.to_owned()).or_default() += 1;
        let out = match s.kind {
            "GGA" | "RMC" | "VTG" | "HDT" => self.with_nmea(&s, received),
            "HDG" => parse_hdg(s.fields).map(|h| self.hdg(h, received)),
            "THS" => parse_ths(s.fields).map(|t| self.ths(t, received)),
            _ => {
                self.counts.ignored += 1;
                Ok(None)
            }
        };
        match out {
            Ok(d) => d,
            Err(e) => {
                self.counts.bad(Malformed::BadFields);
                tracing::debug!(line = s.line, error = %e, "NMEA fields do not parse");
                None
            }
        }
    }

    fn with_nmea(&mut self, s: &Sentence<'_>, received: Stamp) -> Result<Option<Decoded>, FieldError> {
        match nmea::parse_str(s.line).map_err(|_| FieldError("the nmea crate refused it"))? {
            ParseResult::GGA(g) => Ok(self.gga(&g, received)),
            ParseResult::RMC(r) => {
                self.rmc(&r, received);
                Ok(None)
            }
            ParseResult::VTG(v) => {
                match (v.speed_over_ground, v.true_course) {
                    (Some(sog), Some(cog)) if sog.is_finite() && cog.is_finite() => {
                        self.velocity = Some(Velocity {
                            received,
                            sog_mps: knots(sog),
                            cog_rad: compass_to_yaw(cog as f64) as f32,
                        });
                    }
                    _ => self.counts.no_data += 1,
                }
                Ok(None)
            }
            ParseResult::HDT(h) => match h.heading {
                Some(deg) if deg.is_finite() => Ok(Some(self.heading(deg as f64, received, false))),
                _ => {
                    self.counts.no_data += 1;
                    Ok(None)
                }
            },
            _ => Err(FieldError("the nmea crate read another type")),
        }
    }

    fn gga(&mut self, g: &nmea::sentences::GgaData, received: Stamp) -> Option<Decoded> {
        let quality = match g.fix_type {
            None | Some(FixType::Invalid) => FixQuality::NoFix,
            Some(FixType::Gps | FixType::Pps) => FixQuality::Gps,
            Some(FixType::DGps) => FixQuality::Dgps,
            Some(FixType::Rtk) => FixQuality::RtkFixed,
            Some(FixType::FloatRtk) => FixQuality::RtkFloat,
            Some(FixType::Estimated | FixType::Manual) => FixQuality::Estimated,
            Some(FixType::Simulation) => FixQuality::Simulated,
        };
        let (Some(lat), Some(lon)) = (g.latitude, g.longitude) else {
            self.counts.no_data += 1;
            return None;
        };
        if quality == FixQuality::NoFix || !lat.is_finite() || !lon.is_finite() || lat.abs() > 90.0 || lon.abs() > 180.0
        {
            self.counts.no_data += 1;
            return None;
        }
        let time = g.fix_time.and_then(|t| t.signed_duration_since(Default::default()).num_nanoseconds());
        let (stamp, latency) = match time {
            Some(tod) => {
                let t = on_receive_day(tod, received);
                (t, received.secs_since(t))
            }
            None => (received, 0.0),
        };
        let repeated = time.is_some() && self.last_time.is_some_and(|l| stamp <= l);
        let stale = repeated || latency > self.params.stale_after_s;
        if time.is_some() && !repeated {
            self.last_time = Some(stamp);
        }
        let velocity = self.velocity.filter(|v| received.secs_since(v.received) <= self.params.stale_after_s);
        let mut fix = GpsFix {
            stamp,
            lat_deg: lat,
            lon_deg: lon,
            // GGA gives height above mean sea level and the geoid's height above the ellipsoid.
            alt_m: g.altitude.map_or(0.0, |a| a as f64 + g.geoid_separation.map_or(0.0, |s| s as f64)),
            quality,
            satellites: g.fix_satellites.map_or(0, |n| n.min(u8::MAX as u32) as u8),
            hdop: g.hdop.filter(|h| h.is_finite() && *h >= 0.0).unwrap_or(0.0),
            sigma_h_m: 0.0,
            velocity_valid: velocity.is_some(),
            sog_mps: velocity.map_or(0.0, |v| v.sog_mps),
            cog_rad: velocity.map_or(0.0, |v| v.cog_rad),
            receive_latency_s: latency as f32,
            stale,
            jump: false,
        };
        if !repeated {
            if let Some(prev) = self.last_fix {
                fix.jump = self.is_jump(&prev, &fix);
            }
            self.last_fix = Some(fix);
        }
        self.counts.fixes += 1;
        self.counts.stale += stale as u64;
        self.counts.jumps += fix.jump as u64;
        if fix.jump {
            tracing::warn!(lat, lon, "GPS position jumped");
        }
        Some(Decoded::Fix(fix))
    }

    /// Farther than the faster of the two fixes' speeds (or the plausible maximum, without a
    /// speed) allows in the time between them, plus the margin.
    fn is_jump(&self, prev: &GpsFix, fix: &GpsFix) -> bool {
        let dt = fix.stamp.secs_since(prev.stamp).max(0.0);
        let speed = match (prev.velocity_valid, fix.velocity_valid) {
            (false, false) => self.params.max_speed_mps,
            _ => {
                let p = if prev.velocity_valid { prev.sog_mps } else { 0.0 };
                let f = if fix.velocity_valid { fix.sog_mps } else { 0.0 };
                p.max(f) as f64
            }
        };
        distance_m(prev.lat_deg, prev.lon_deg, fix.lat_deg, fix.lon_deg) > speed * dt + self.params.jump_margin_m
    }

    fn rmc(&mut self, r: &nmea::sentences::RmcData, received: Stamp) {
        if !matches!(r.status_of_fix, RmcStatusOfFix::Autonomous | RmcStatusOfFix::Differential) {
            self.counts.no_data += 1;
            return;
        }
        if let (Some(sog), Some(cog)) = (r.speed_over_ground, r.true_course)
            && sog.is_finite()
            && cog.is_finite()
        {
            self.velocity =
                Some(Velocity { received, sog_mps: knots(sog), cog_rad: compass_to_yaw(cog as f64) as f32 });
        }
        if let Some(v) = r.magnetic_variation.filter(|v| v.is_finite()) {
            self.variation_deg = Some(v as f64);
        }
        if let (Some(t), Some(d)) = (r.fix_time, r.fix_date)
            && let (Some(tod), days) = (
                t.signed_duration_since(Default::default()).num_nanoseconds(),
                d.signed_duration_since(Default::default()).num_days(),
            )
        {
            let utc = days.saturating_mul(DAY_NS).saturating_add(tod);
            if (utc - received.0).abs() > DAY_NS / 2 {
                self.counts.date_mismatch += 1;
                if !self.warned_date {
                    self.warned_date = true;
                    tracing::warn!(
                        rmc_utc_s = utc / 1_000_000_000,
                        clock_s = received.0 / 1_000_000_000,
                        "RMC date and time disagree with the receive clock: is the host clock UTC?"
                    );
                }
            }
        }
    }

    fn hdg(&mut self, h: Hdg, received: Stamp) -> Option<Decoded> {
        let Some(sensor) = h.heading else {
            self.counts.no_data += 1;
            return None;
        };
        let Some(variation) = h.variation.or(self.variation_deg) else {
            self.counts.no_variation += 1;
            return None;
        };
        Some(self.heading(sensor + h.deviation.unwrap_or(0.0) + variation, received, false))
    }

    fn ths(&mut self, t: Ths, received: Stamp) -> Option<Decoded> {
        match (t.heading, t.mode) {
            (Some(deg), b'A' | b'M' | b'S') => Some(self.heading(deg, received, false)),
            // Estimated: the compass extrapolates an old solution.
            (Some(deg), b'E') => Some(self.heading(deg, received, true)),
            _ => {
                self.counts.no_data += 1;
                None
            }
        }
    }

    fn heading(&mut self, true_deg: f64, received: Stamp, stale: bool) -> Decoded {
        self.counts.headings += 1;
        Decoded::Heading(Heading {
            stamp: received,
            yaw: compass_to_yaw(true_deg),
            yaw_rate: 0.0,
            rate_valid: false,
            sigma: self.params.heading_sigma_deg.to_radians() as f32,
            receive_latency_s: 0.0,
            stale,
        })
    }
}

/// HDG: sensor heading, deviation, variation (degrees, east positive).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hdg {
    /// Magnetic sensor heading, degrees.
    pub heading: Option<f64>,
    /// Deviation, degrees east.
    pub deviation: Option<f64>,
    /// Variation, degrees east.
    pub variation: Option<f64>,
}

/// `$--HDG,x.x,x.x,a,x.x,a*hh`: heading, deviation and E/W, variation and E/W. True heading
/// is heading + deviation + variation, east positive.
pub fn parse_hdg(fields: &str) -> Result<Hdg, FieldError> {
    let f: Vec<&str> = fields.split(',').collect();
    let [heading, dev, dev_dir, var, var_dir] = f.as_slice() else { return Err(FieldError("HDG needs 5 fields")) };
    let signed = |v: &str, dir: &str| -> Result<Option<f64>, FieldError> {
        match (num(v)?, dir) {
            (None, _) => Ok(None),
            (Some(x), "E") => Ok(Some(x)),
            (Some(x), "W") => Ok(Some(-x)),
            _ => Err(FieldError("direction not E or W")),
        }
    };
    let heading = num(heading)?;
    if heading.is_some_and(|h| !(0.0..=360.0).contains(&h)) {
        return Err(FieldError("heading outside 0..360"));
    }
    Ok(Hdg { heading, deviation: signed(dev, dev_dir)?, variation: signed(var, var_dir)? })
}

/// THS: true heading and mode (`A` autonomous, `E` estimated, `M` manual, `S` simulator,
/// `V` not valid).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ths {
    /// True heading, degrees.
    pub heading: Option<f64>,
    /// Mode indicator.
    pub mode: u8,
}

/// `$--THS,x.x,a*hh`.
pub fn parse_ths(fields: &str) -> Result<Ths, FieldError> {
    let (heading, mode) = fields.split_once(',').ok_or(FieldError("THS needs 2 fields"))?;
    let mode = match mode.as_bytes() {
        [m @ (b'A' | b'E' | b'M' | b'S' | b'V')] => *m,
        _ => return Err(FieldError("THS mode not A, E, M, S or V")),
    };
    let heading = num(heading)?;
    if heading.is_some_and(|h| !(0.0..=360.0).contains(&h)) {
        return Err(FieldError("heading outside 0..360"));
    }
    Ok(Ths { heading, mode })
}

/// An empty field is `None`; anything but a plain decimal number is an error.
fn num(s: &str) -> Result<Option<f64>, FieldError> {
    if s.is_empty() {
        return Ok(None);
    }
    if !s.bytes().all(|b| b.is_ascii_digit() || b == b'.' || b == b'-') {
        return Err(FieldError("not a number"));
    }
    s.parse::<f64>().map(Some).map_err(|_| FieldError("not a number"))
}

/// Why a sentence's fields did not parse.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct FieldError(pub &'static str);

fn knots(k: f32) -> f32 {
    (k as f64 * KNOT_MPS) as f32
}

/// Compass degrees (clockwise from north) to ENU yaw (counter-clockwise from east), in (-π, π].
pub fn compass_to_yaw(deg: f64) -> f64 {
    let y = (90.0 - deg).to_radians();
    let w = y.rem_euclid(std::f64::consts::TAU);
    if w > std::f64::consts::PI { w - std::f64::consts::TAU } else { w }
}

/// Puts a UTC time of day (ns since midnight) on the day of `received` nearest to it.
pub fn on_receive_day(tod_ns: i64, received: Stamp) -> Stamp {
    let mut t = received.0.div_euclid(DAY_NS) * DAY_NS + tod_ns;
    if t - received.0 > DAY_NS / 2 {
        t -= DAY_NS;
    } else if received.0 - t > DAY_NS / 2 {
        t += DAY_NS;
    }
    Stamp(t)
}

/// Distance on a sphere of the WGS84 mean radius (haversine), m: plenty for jumps of metres.
pub fn distance_m(lat1: f64, lon1: f64, lat2: f64, lon2: f64) -> f64 {
    const R: f64 = 6_371_008.8;
    let (p1, p2) = (lat1.to_radians(), lat2.to_radians());
    let dp = p2 - p1;
    let dl = (lon2 - lon1).to_radians();
    let a = (dp / 2.0).sin().powi(2) + p1.cos() * p2.cos() * (dl / 2.0).sin().powi(2);
    2.0 * R * a.sqrt().min(1.0).asin()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compass_degrees_become_enu_yaw() {
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert!(close(compass_to_yaw(0.0), std::f64::consts::FRAC_PI_2), "north");
        assert!(close(compass_to_yaw(90.0), 0.0), "east");
        assert!(close(compass_to_yaw(180.0), -std::f64::consts::FRAC_PI_2), "south");
        assert!(close(compass_to_yaw(270.0), std::f64::consts::PI), "west");
        assert!(close(compass_to_yaw(360.0), std::f64::consts::FRAC_PI_2));
    }

    #[test]
    fn time_of_day_goes_to_the_nearest_day() {
        let day = DAY_NS;
        let r = Stamp(100 * day + 10 * 1_000_000_000); // 00:00:10
        // 23:59:59 belongs to the day before, 00:00:09 to this one.
        assert_eq!(on_receive_day(day - 1_000_000_000, r), Stamp(100 * day - 1_000_000_000));
        assert_eq!(on_receive_day(9_000_000_000, r), Stamp(100 * day + 9_000_000_000));
        let r = Stamp(101 * day - 1_000_000_000); // 23:59:59
        assert_eq!(on_receive_day(500_000_000, r), Stamp(101 * day + 500_000_000), "after midnight");
    }

    #[test]
    fn hdg_and_ths_are_read() {
        let h = parse_hdg("182.1,1.5,W,3.0,E").unwrap();
        assert_eq!((h.heading, h.deviation, h.variation), (Some(182.1), Some(-1.5), Some(3.0)));
        assert_eq!(parse_hdg(",,,,").unwrap().heading, None);
        assert!(parse_hdg("182.1,1.5,X,3.0,E").is_err());
        assert!(parse_hdg("182.1,1.5,W,3.0").is_err());
        assert_eq!(parse_ths("77.52,E").unwrap(), Ths { heading: Some(77.52), mode: b'E' });
        assert!(parse_ths("77.52,Q").is_err());
        assert!(parse_ths("abc,A").is_err());
        assert!(parse_ths("400,A").is_err());
    }
}
