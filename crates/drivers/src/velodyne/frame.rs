//! Rotations: data packets in, one full turn out each time the azimuth passes the cut angle.
//!
//! A rotation is the firing sequences (columns) whose azimuth, measured clockwise from the cut
//! angle, increases; the first column whose relative azimuth is more than 180° below the previous
//! one starts the next rotation. Columns are never split, so every ring of a column lands in the
//! same rotation (VLP-32C lasers sit up to 4.2° off their column's azimuth).
//!
//! Time: each packet's microseconds-past-the-hour become a [`Stamp`] through an [`HourClock`]
//! (see [`TimeSync`] for the anchor); a rotation's `stamp` is its first firing, `stamp_end` its
//! last, and each point's `time` is seconds after `stamp`. Anchor changes (a $GPRMC arriving, a
//! free-running clock re-synchronised) take effect at the next rotation, so times within one
//! rotation always come from one anchor.
//!
//! Losses: a refused packet and each packet missing from a gap in the timestamps (a step over
//! 1.5 packet periods: `lost = round(Δt / T_packet) - 1`) count in the open rotation's
//! `dropped_packets`. A gap longer than [`FrameConfig::max_gap_s`] could hide a whole turn, so the
//! open rotation is discarded and assembly restarts, as it does when the clock jumps back or the
//! return mode changes.
//!
//! The first rotation after a start or restart began mid-turn: it is dropped unless
//! [`FrameConfig::emit_partial`] (counted in [`FrameStats::partial_dropped`]). [`FrameAssembler::flush`]
//! hands over the open, unfinished rotation (the end of a capture).
//!
//! Where points go: [`FrameAssembler::push_into`] writes each point once, straight into a
//! caller's [`RotationBuffer`] (the bus node's loaned shared-memory sample), and hands it back
//! when the rotation ends. [`FrameAssembler::push`] does the same into the assembler's own
//! buffer and lends a finished rotation to a [`FrameSink`].
//!
//! Allocation: the own buffer is sized once from the model (a full turn at 300 rpm, the
//! slowest setting, in the densest return mode) at the first `push`; nothing else allocates.
//! Points beyond a buffer's end are dropped and counted.

use super::clock::{Anchor, HourClock};
use super::model::{ModelSpec, VelodyneModel};
use super::packet::{DecoderConfig, MAX_POINTS_PER_PACKET, PacketDecoder, PacketError, PacketInfo, PacketPoints};
use super::position::{PositionError, PositionPacket, parse_position_packet};
use robotx_msgs::{FixedStr, LidarPoint, LidarScanMeta, Mount, ReturnMode, Stamp};

/// Receives finished rotations. Any `FnMut(&LidarScanMeta, &[LidarPoint])` is one.
pub trait FrameSink {
    /// One rotation: its metadata and its points (valid for the call only).
    fn rotation(&mut self, meta: &LidarScanMeta, points: &[LidarPoint]);
}

impl<F: FnMut(&LidarScanMeta, &[LidarPoint])> FrameSink for F {
    fn rotation(&mut self, meta: &LidarScanMeta, points: &[LidarPoint]) {
        self(meta, points)
    }
}

/// Caller-owned memory the open rotation is written into, point by point, with no copy after.
pub trait RotationBuffer {
    /// The open rotation's buffer: its first points are the rotation so far. Points that do not
    /// fit are dropped and counted ([`FrameStats::overflow_points`]); an empty buffer drops all.
    fn points_mut(&mut self) -> &mut [LidarPoint];
    /// The open rotation is finished: its points are the first `meta.points` of
    /// [`Self::points_mut`]. After this call `points_mut` is the next rotation's buffer.
    fn rotation(&mut self, meta: &LidarScanMeta);
}

/// The assembler's own buffer lending each rotation to a sink.
struct Lend<'a, S: ?Sized> {
    points: &'a mut [LidarPoint],
    sink: &'a mut S,
}

impl<S: FrameSink + ?Sized> RotationBuffer for Lend<'_, S> {
    fn points_mut(&mut self) -> &mut [LidarPoint] {
        self.points
    }
    fn rotation(&mut self, meta: &LidarScanMeta) {
        let n = (meta.points as usize).min(self.points.len());
        self.sink.rotation(meta, &self.points[..n]);
    }
}

/// Where packet times come from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TimeSync {
    /// Free-running until a position packet brings a valid $GPRMC that agrees with the sensor's
    /// clock (its minutes and seconds within 3 s of the position packet's timestamp: the sensor
    /// is synchronised), then UTC from that sentence's hour.
    #[default]
    Auto,
    /// The sensor is synchronised: UTC, the hour from the reference clock and any $GPRMC.
    Utc,
    /// The sensor's clock is its own: stamps are the reference clock at the first packet plus
    /// the sensor's elapsed time, re-anchored at a rotation start when they stray from the
    /// reference by more than [`FrameConfig::max_clock_error_s`]. $GPRMC is ignored.
    FreeRunning,
}

/// How rotations are assembled.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameConfig {
    /// The sensor and the range cut.
    pub decoder: DecoderConfig,
    /// A rotation starts where the azimuth passes this angle, degrees clockwise from forward
    /// (Velodyne's azimuth). 0: the sensor's own 0/360 wrap.
    pub cut_azimuth_deg: f32,
    /// Also emit the first rotation after a start or restart, which began mid-turn.
    pub emit_partial: bool,
    /// Where packet times come from.
    pub time_sync: TimeSync,
    /// Free-running only: a rotation stamp further than this from the reference clock re-anchors
    /// the sensor's clock, s.
    pub max_clock_error_s: f64,
    /// A gap between packets longer than this restarts assembly, s. The default, 25 ms, is half a
    /// turn at the fastest setting (1200 rpm).
    pub max_gap_s: f64,
    /// Point buffer size; 0 sizes it from the model.
    pub max_points: usize,
    /// Sensor frame name written in each rotation.
    pub frame_id: FixedStr<24>,
    /// Mounting written in each rotation.
    pub mount: Mount,
}

impl FrameConfig {
    /// Defaults for a model: cut at 0°, 0.3 m range cut, automatic time, partial turns dropped.
    pub fn new(model: VelodyneModel) -> Self {
        FrameConfig {
            decoder: DecoderConfig { model, ..DecoderConfig::default() },
            cut_azimuth_deg: 0.0,
            emit_partial: false,
            time_sync: TimeSync::Auto,
            max_clock_error_s: 0.05,
            max_gap_s: 0.025,
            max_points: 0,
            frame_id: FixedStr::truncated("velodyne"),
            mount: Mount::default(),
        }
    }
}

/// Counters since construction.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameStats {
    /// Data packets offered.
    pub packets: u64,
    /// Refused by the decoder.
    pub refused: u64,
    /// Missing, from gaps in the timestamps.
    pub lost: u64,
    /// Dropped because not newer than the packet before (reordered or repeated).
    pub out_of_order: u64,
    /// Rotations emitted.
    pub rotations: u64,
    /// Leading partial rotations not emitted.
    pub partial_dropped: u64,
    /// Open rotations discarded by a restart (long gap, clock jump, return-mode change).
    pub restarts: u64,
    /// Points dropped because the rotation buffer was full.
    pub overflow_points: u64,
    /// Packets whose product byte is not the configured model's.
    pub product_mismatch: u64,
    /// Packets closer together than the model's packet period allows (the model is probably
    /// not the sensor's).
    pub cadence_mismatch: u64,
    /// Clock anchors set (the first, $GPRMC ones, free-running re-synchronisations).
    pub clock_anchors: u64,
    /// Position packets offered.
    pub position_packets: u64,
    /// Position packets refused (wrong size, corrupt NMEA).
    pub position_errors: u64,
}

#[derive(Clone, Copy, Debug)]
struct Open {
    stamp_ns: i64,
    end_ns: i64,
    dropped: u32,
    /// Began at the cut (not mid-turn).
    complete: bool,
    return_mode: ReturnMode,
}

/// Assembles rotations from data packets; see the module docs.
#[derive(Debug)]
pub struct FrameAssembler {
    cfg: FrameConfig,
    spec: &'static ModelSpec,
    decoder: PacketDecoder,
    packet: Box<PacketPoints>,
    /// The own buffer (`push`), allocated at its first use.
    points: Vec<LidarPoint>,
    capacity: usize,
    /// Points of the open rotation written so far.
    len: usize,
    cut_cdeg: f32,
    open: Option<Open>,
    last_rel_cdeg: Option<f32>,
    last_packet_ns: Option<i64>,
    clock: HourClock,
    /// An anchor to apply at the next rotation start, with the timestamp it was taken at.
    pending_anchor: Option<(Anchor, u32)>,
    /// Auto mode has seen a $GPRMC agree with the sensor's clock.
    utc_locked: bool,
    /// Losses seen while no rotation was open: they go to the next.
    pending_dropped: u32,
    /// Packets refused since the last good one: the timestamp gap they leave is not a loss.
    refused_since_good: u32,
    seq: u64,
    stats: FrameStats,
    warned_product: bool,
    warned_cadence: bool,
}

/// Points of a full turn at 300 rpm (0.2 s) in dual-return mode, the most a rotation can hold.
fn default_capacity(spec: &ModelSpec) -> usize {
    let packets = (0.2e6 / spec.packet_period_us(true)).ceil() as usize + 1;
    packets * MAX_POINTS_PER_PACKET
}

impl FrameAssembler {
    /// An assembler; its buffers are allocated here, once (the own rotation buffer at the first
    /// `push`, so a caller of `push_into` only never has it).
    pub fn new(cfg: FrameConfig) -> Self {
        let spec = cfg.decoder.model.spec();
        let capacity = if cfg.max_points == 0 { default_capacity(spec) } else { cfg.max_points };
        FrameAssembler {
            spec,
            decoder: PacketDecoder::new(cfg.decoder),
            packet: Box::default(),
            points: Vec::new(),
            capacity,
            len: 0,
            cut_cdeg: cfg.cut_azimuth_deg.rem_euclid(360.0) * 100.0,
            open: None,
            last_rel_cdeg: None,
            last_packet_ns: None,
            clock: HourClock::new(),
            pending_anchor: None,
            utc_locked: false,
            pending_dropped: 0,
            refused_since_good: 0,
            seq: 0,
            stats: FrameStats::default(),
            warned_product: false,
            warned_cadence: false,
            cfg,
        }
    }

    /// The configuration.
    pub fn config(&self) -> &FrameConfig {
        &self.cfg
    }

    /// Counters.
    pub fn stats(&self) -> FrameStats {
        self.stats
    }

    /// Points the own rotation buffer (`push`) holds at most.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// The clock's anchor, once set.
    pub fn anchor(&self) -> Option<Anchor> {
        self.clock.anchor()
    }

    /// Offers one data-packet payload. `reference` is when it was received on the runtime's
    /// clock (or its capture time): it anchors a clock not yet anchored and checks a
    /// free-running one. Finished rotations go to `sink`. A refused packet is returned as the
    /// error and counted; a packet dropped as out of order returns its info.
    pub fn push<S: FrameSink + ?Sized>(
        &mut self,
        payload: &[u8],
        reference: Stamp,
        sink: &mut S,
    ) -> Result<PacketInfo, PacketError> {
        if self.points.len() != self.capacity {
            self.points.resize(self.capacity, LidarPoint::default());
        }
        let mut own = std::mem::take(&mut self.points);
        let r = self.push_into(payload, reference, &mut Lend { points: &mut own, sink });
        self.points = own;
        r
    }

    /// As [`Self::push`], the points written straight into `out`, which gets each finished
    /// rotation. The open rotation's points are in `out`'s buffer: it must stay the same
    /// memory between calls until [`RotationBuffer::rotation`] (a restart may leave stale
    /// points past the count there).
    pub fn push_into<B: RotationBuffer + ?Sized>(
        &mut self,
        payload: &[u8],
        reference: Stamp,
        out: &mut B,
    ) -> Result<PacketInfo, PacketError> {
        self.stats.packets += 1;
        let info = match self.decoder.decode(payload, &mut self.packet) {
            Ok(info) => info,
            Err(e) => {
                self.stats.refused += 1;
                self.refused_since_good = self.refused_since_good.saturating_add(1);
                self.count_dropped(1);
                return Err(e);
            }
        };
        if info.product_id != self.spec.product_id {
            self.stats.product_mismatch += 1;
            if !self.warned_product {
                self.warned_product = true;
                tracing::warn!(
                    product = info.product_id,
                    configured = self.spec.name,
                    "velodyne: the packets' product byte does not name the configured model; decoding as configured"
                );
            }
        }
        if self.open.is_some_and(|o| o.return_mode != info.return_mode) {
            self.restart();
        }
        let ts = info.timestamp_us;
        let mut packet_ns = self.packet_stamp(ts, reference);
        let period_us = self.spec.packet_period_us(info.return_mode == ReturnMode::Dual);
        let refused = std::mem::take(&mut self.refused_since_good);
        if let Some(last) = self.last_packet_ns {
            let delta = packet_ns - last;
            // Packets missing between this one and the last, less those refused (already counted).
            let missing = ((delta as f64 / (period_us * 1e3)).round() as u32).saturating_sub(1).saturating_sub(refused);
            let max_gap_ns = (self.cfg.max_gap_s * 1e9) as i64;
            if delta <= -max_gap_ns {
                // The sensor's clock restarted (or a capture looped): start over.
                self.restart();
                self.clock.reset();
                self.pending_anchor = None;
                self.utc_locked = false;
                packet_ns = self.packet_stamp(ts, reference);
            } else if delta <= 0 {
                // Reordered or repeated: a reordered packet's absence was counted as a loss when
                // the gap showed, so it is not counted again.
                self.stats.out_of_order += 1;
                return Ok(info);
            } else if delta > max_gap_ns {
                self.stats.lost += missing as u64;
                self.restart();
            } else if delta as f64 > 1.5e3 * period_us {
                self.stats.lost += missing as u64;
                self.count_dropped(missing);
            } else if (delta as f64) < 0.9e3 * period_us {
                self.stats.cadence_mismatch += 1;
                if !self.warned_cadence {
                    self.warned_cadence = true;
                    tracing::warn!(
                        every_us = delta as f64 * 1e-3,
                        expected_us = period_us,
                        configured = self.spec.name,
                        "velodyne: packets come faster than the configured model fills them: is the model right?"
                    );
                }
            }
        }

        for ci in 0..self.packet.columns().len() {
            let col = self.packet.columns()[ci];
            let rel = (col.azimuth_cdeg - self.cut_cdeg).rem_euclid(36000.0);
            let wrapped = self.last_rel_cdeg.is_some_and(|prev| rel < prev - 18000.0);
            self.last_rel_cdeg = Some(rel);
            if wrapped || self.open.is_none() {
                if wrapped {
                    self.finish(out);
                }
                if self.rotation_boundary(ts, packet_ns, reference) {
                    packet_ns = self.packet_stamp(ts, reference);
                }
                let stamp_ns = packet_ns + (col.time_s as f64 * 1e9).round() as i64;
                self.open = Some(Open {
                    stamp_ns,
                    end_ns: stamp_ns,
                    dropped: std::mem::take(&mut self.pending_dropped),
                    complete: wrapped,
                    return_mode: info.return_mode,
                });
            }
            let Some(open) = self.open.as_mut() else { continue };
            let packet_after_stamp_ns = packet_ns - open.stamp_ns;
            let buf = out.points_mut();
            for k in col.start as usize..col.end as usize {
                let mut p = self.packet.points()[k];
                match buf.get_mut(self.len) {
                    Some(slot) => {
                        // In whole ns, rounded as the stamp was: the first firing is at exactly 0.
                        let t_ns = packet_after_stamp_ns + (p.time as f64 * 1e9).round() as i64;
                        p.time = (t_ns as f64 * 1e-9) as f32;
                        *slot = p;
                        self.len += 1;
                    }
                    None => self.stats.overflow_points += 1,
                }
            }
            open.end_ns = packet_ns + (col.end_time_s as f64 * 1e9).round() as i64;
        }
        self.last_packet_ns = Some(packet_ns);
        Ok(info)
    }

    /// Offers one position-packet payload: its $GPRMC anchors the clock to UTC (per
    /// [`TimeSync`]). A corrupt packet is returned as the error and counted.
    pub fn push_position(&mut self, payload: &[u8]) -> Result<PositionPacket, PositionError> {
        self.stats.position_packets += 1;
        let pos = parse_position_packet(payload).inspect_err(|_| self.stats.position_errors += 1)?;
        let Some(rmc) = pos.rmc() else { return Ok(pos) };
        let use_it = match self.cfg.time_sync {
            TimeSync::FreeRunning => false,
            TimeSync::Utc => true,
            TimeSync::Auto => {
                let hour = 3_600_000_000i64;
                let d = (pos.timestamp_us as i64 - rmc.us_past_hour() as i64).rem_euclid(hour);
                let d = if d > hour / 2 { d - hour } else { d };
                rmc.valid && d.abs() < 3_000_000
            }
        };
        if use_it {
            let anchor = Anchor::utc(rmc.stamp(), pos.timestamp_us);
            let current = self.pending_anchor.map(|(a, _)| a).or(self.clock.anchor());
            if current != Some(anchor) {
                self.pending_anchor = Some((anchor, pos.timestamp_us));
            }
            self.utc_locked = true;
        }
        Ok(pos)
    }

    /// Hands over the open rotation, finished or not (complete or partial alike: the caller asked
    /// for it, e.g. at the end of a capture), then starts afresh as after construction (the
    /// clock's anchor and the counters stay).
    pub fn flush<S: FrameSink + ?Sized>(&mut self, sink: &mut S) {
        let mut own = std::mem::take(&mut self.points);
        self.flush_into(&mut Lend { points: &mut own, sink });
        self.points = own;
    }

    /// As [`Self::flush`], for a caller of [`Self::push_into`].
    pub fn flush_into<B: RotationBuffer + ?Sized>(&mut self, out: &mut B) {
        if let Some(o) = self.open.as_mut() {
            o.complete = true;
        }
        self.finish(out);
        self.last_rel_cdeg = None;
        self.last_packet_ns = None;
    }

    /// Forgets everything but the buffers, the counters and the rotation counter: the open
    /// rotation, the clock and its anchor.
    pub fn reset(&mut self) {
        self.open = None;
        self.len = 0;
        self.last_rel_cdeg = None;
        self.last_packet_ns = None;
        self.clock.reset();
        self.pending_anchor = None;
        self.utc_locked = false;
        self.pending_dropped = 0;
        self.refused_since_good = 0;
    }

    /// The stamp of a packet timestamp, anchoring the clock first if it is not.
    fn packet_stamp(&mut self, ts: u32, reference: Stamp) -> i64 {
        if let Some(s) = self.clock.stamp(ts) {
            return s.nanos();
        }
        let anchor = match self.cfg.time_sync {
            TimeSync::Utc => Anchor::utc(reference, ts),
            TimeSync::Auto | TimeSync::FreeRunning => Anchor::free_running(reference, ts),
        };
        self.clock.set_anchor(anchor, ts);
        self.stats.clock_anchors += 1;
        self.clock.stamp(ts).map_or(reference.nanos(), Stamp::nanos)
    }

    /// At a rotation start: applies a pending anchor, or re-anchors a free-running clock gone
    /// astray. True when the anchor changed.
    fn rotation_boundary(&mut self, ts: u32, packet_ns: i64, reference: Stamp) -> bool {
        if let Some((anchor, at_us)) = self.pending_anchor.take() {
            self.clock.set_anchor(anchor, at_us);
            self.stats.clock_anchors += 1;
            return true;
        }
        let free = match self.cfg.time_sync {
            TimeSync::FreeRunning => true,
            TimeSync::Auto => !self.utc_locked,
            TimeSync::Utc => false,
        };
        let error_s = (packet_ns - reference.nanos()) as f64 * 1e-9;
        if free && error_s.abs() > self.cfg.max_clock_error_s {
            self.clock.set_anchor(Anchor::free_running(reference, ts), ts);
            self.stats.clock_anchors += 1;
            return true;
        }
        false
    }

    fn count_dropped(&mut self, n: u32) {
        match self.open.as_mut() {
            Some(o) => o.dropped = o.dropped.saturating_add(n),
            None => self.pending_dropped = self.pending_dropped.saturating_add(n),
        }
    }

    fn restart(&mut self) {
        if self.open.take().is_some() {
            self.stats.restarts += 1;
        }
        self.len = 0;
        self.last_rel_cdeg = None;
    }

    /// Ends the open rotation: emitted if it began at the cut (or partial ones are wanted).
    fn finish<B: RotationBuffer + ?Sized>(&mut self, out: &mut B) {
        if let Some(o) = self.open.take() {
            if o.complete || self.cfg.emit_partial {
                self.seq += 1;
                self.stats.rotations += 1;
                let meta = LidarScanMeta {
                    stamp: Stamp(o.stamp_ns),
                    stamp_end: Stamp(o.end_ns),
                    seq: self.seq,
                    model: self.cfg.decoder.model.msg_model(),
                    return_mode: o.return_mode,
                    beams: self.spec.lasers as u16,
                    points: self.len as u32,
                    dropped_packets: o.dropped,
                    mount: self.cfg.mount,
                    frame_id: self.cfg.frame_id,
                };
                out.rotation(&meta);
            } else {
                self.stats.partial_dropped += 1;
            }
        }
        self.len = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::super::packet::tests::synthetic;
    use super::*;

    const TS_AT: usize = 1200;

    /// A VLP-16 stream: packet k at azimuth `k * 478` (0.01°, ~10 Hz) and timestamp
    /// `t0 + k * 1327.104 us`.
    fn vlp16(k: u32, t0: u32) -> Vec<u8> {
        let mut p = synthetic(((k * 478) % 36000) as u16, 40, 2000, 0x37);
        let ts = (t0 as u64 + (k as u64 * 1_327_104) / 1000) % 3_600_000_000;
        p[TS_AT..TS_AT + 4].copy_from_slice(&(ts as u32).to_le_bytes());
        p
    }

    fn collect(a: &mut FrameAssembler, packets: impl IntoIterator<Item = Vec<u8>>) -> Vec<(LidarScanMeta, usize)> {
        let mut out = Vec::new();
        let mut sink = |m: &LidarScanMeta, p: &[LidarPoint]| out.push((*m, p.len()));
        // The reference clock advances one VLP-16 packet period per packet.
        for (i, p) in packets.into_iter().enumerate() {
            let _ = a.push(&p, Stamp(1_000_000_000_000 + i as i64 * 1_327_104), &mut sink);
        }
        out
    }

    #[test]
    fn rotations_are_cut_at_the_wrap_and_the_partial_first_is_dropped() {
        let mut a = FrameAssembler::new(FrameConfig::new(VelodyneModel::Vlp16));
        let out = collect(&mut a, (0..230).map(|k| vlp16(k, 1_000_000)));
        // 36000 / 478 = 75.3 packets a turn: 230 packets hold turns 2 and 3 complete.
        assert_eq!(out.len(), 2, "{:?}", a.stats());
        assert_eq!(a.stats().partial_dropped, 1);
        for (m, n) in &out {
            assert_eq!(m.points as usize, *n);
            assert!((75 * 384..=76 * 384).contains(n), "{n}");
            assert_eq!(m.dropped_packets, 0);
            let span = (m.stamp_end.0 - m.stamp.0) as f64 * 1e-9;
            assert!((span - 0.1).abs() < 0.0015, "{span}");
        }
        assert_eq!(out[1].0.seq, out[0].0.seq + 1);
        assert_eq!(a.stats().product_mismatch, 0);
    }

    #[test]
    fn gaps_count_as_dropped_and_long_gaps_restart() {
        let mut a = FrameAssembler::new(FrameConfig::new(VelodyneModel::Vlp16));
        // Packets 100..103 lost, then a refused one.
        let mut packets: Vec<Vec<u8>> = (0..300).filter(|k| !(100..103).contains(k)).map(|k| vlp16(k, 0)).collect();
        packets[120][0] = 0;
        let out = collect(&mut a, packets);
        assert_eq!(a.stats().lost, 3);
        assert_eq!(a.stats().refused, 1);
        assert_eq!(out[0].0.dropped_packets, 4, "{:?}", out.iter().map(|o| o.0.dropped_packets).collect::<Vec<_>>());
        assert!(out[1..].iter().all(|o| o.0.dropped_packets == 0));

        // 30 ms without packets: the open rotation is discarded, the next is partial.
        let mut a = FrameAssembler::new(FrameConfig::new(VelodyneModel::Vlp16));
        let out = collect(&mut a, (0..400).filter(|k| !(160..183).contains(k)).map(|k| vlp16(k, 0)));
        // Turns start at packets 75.3, 150.6, 225.9, 301.2, 376.5: the one from 150.6 is cut by
        // the gap, the one from 183 is partial.
        assert_eq!(a.stats().restarts, 1);
        assert_eq!(a.stats().partial_dropped, 2);
        assert_eq!(a.stats().lost, 23);
        assert_eq!(out.len(), 3, "{:?}", a.stats());
    }

    #[test]
    fn rotations_cross_the_hour_rollover_and_the_cut_angle_moves() {
        let mut cfg = FrameConfig::new(VelodyneModel::Vlp16);
        cfg.cut_azimuth_deg = 90.0;
        let mut a = FrameAssembler::new(cfg);
        // Start 0.2 s before the top of the hour.
        let out = collect(&mut a, (0..300).map(|k| vlp16(k, 3_599_800_000)));
        assert_eq!(out.len(), 3);
        for w in out.windows(2) {
            let dt = (w[1].0.stamp.0 - w[0].0.stamp.0) as f64 * 1e-9;
            assert!((dt - 0.0999).abs() < 0.002, "{dt}");
        }
        assert_eq!(a.stats().restarts, 0);
        assert_eq!(a.stats().out_of_order, 0);
    }

    #[test]
    fn reordered_repeated_and_restarted_clocks() {
        let mut a = FrameAssembler::new(FrameConfig::new(VelodyneModel::Vlp16));
        let mut packets: Vec<Vec<u8>> = (0..200).map(|k| vlp16(k, 0)).collect();
        packets.swap(50, 51);
        packets.insert(80, packets[79].clone());
        collect(&mut a, packets);
        assert_eq!(a.stats().out_of_order, 2);
        // Packet 51 arrived first, so 50 is a one-packet gap: lost, and 50 itself out of order.
        assert_eq!(a.stats().lost, 1);
        // The clock starting again from zero (a reboot): a restart and a new anchor.
        let before = a.stats().clock_anchors;
        collect(&mut a, (0..10).map(|k| vlp16(k, 0)));
        assert_eq!(a.stats().clock_anchors, before + 1);
        assert!(a.stats().restarts >= 1);
    }

    #[test]
    fn wrong_model_shows_in_the_product_byte_and_the_cadence() {
        let mut a = FrameAssembler::new(FrameConfig::new(VelodyneModel::Vlp32c));
        collect(&mut a, (0..20).map(|k| vlp16(k, 0)));
        assert_eq!(a.stats().product_mismatch, 20);
        // VLP-16 packets every 1327 us are slower than a VLP-32C's 663.552: gaps, not cadence.
        assert_eq!(a.stats().cadence_mismatch, 0);
        let mut a = FrameAssembler::new(FrameConfig::new(VelodyneModel::Hdl32e));
        collect(&mut a, (0..20).map(|k| vlp16(k, 0)));
        assert!(a.stats().lost > 0);
        // The other way: HDL-32E timing (552.96 us) read as a VLP-16 (1327.104 us) is too fast.
        let mut a = FrameAssembler::new(FrameConfig::new(VelodyneModel::Vlp16));
        let fast = (0..20).map(|k| {
            let mut p = vlp16(k, 0);
            p[TS_AT..TS_AT + 4].copy_from_slice(&(k * 553).to_le_bytes());
            p
        });
        collect(&mut a, fast);
        assert_eq!(a.stats().cadence_mismatch, 19);
    }

    #[test]
    fn a_full_buffer_drops_and_counts_points() {
        let mut cfg = FrameConfig::new(VelodyneModel::Vlp16);
        cfg.max_points = 1000;
        cfg.emit_partial = true;
        let mut a = FrameAssembler::new(cfg);
        assert_eq!(a.capacity(), 1000);
        let out = collect(&mut a, (0..100).map(|k| vlp16(k, 0)));
        assert_eq!(out[0].1, 1000);
        assert!(a.stats().overflow_points > 0);
        let mut flushed = 0;
        a.flush(&mut |_: &LidarScanMeta, p: &[LidarPoint]| flushed = p.len());
        assert_eq!(flushed, 1000);
    }
}
