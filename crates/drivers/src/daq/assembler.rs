//! Frames in, contiguous blocks out: the DAQ's datagrams put in sample order, losses counted
//! to the sample, and blocks of the simulator's size (`samples_per_block` per channel) stamped.
//!
//! Each frame says where its samples start (`first_sample`). With `e` the next sample
//! expected:
//! - `first == e`: appended; frames held back that now fit follow.
//! - `first > e`: out of order, or a loss: held back (up to `reorder_window` frames). When
//!   the window is full, or the stream goes idle, the hole is a loss: the block in progress is
//!   closed short, and the next starts after the hole with `gap_samples` = the hole.
//! - `first < e`: late (after its hole was declared lost) or repeated: dropped, counted. A jump
//!   back of more than a second is the DAQ restarting: the stream starts over.
//!
//! Stamps: with `FLAG_DEVICE_TIME`, a block's first sample is at the DAQ's own time
//! (`device_time_ns + (n - first_sample) / fs`). Otherwise the sample counter is anchored to
//! the receive clock at the first frame (its last sample arrived when it was received) and
//! stamps follow the sample counter: `t(n) = t_a + (n - n_a) / fs`, exact from block to block;
//! when the received frames drift more than `reanchor_s` from it (the DAQ's oscillator against
//! the host's), it is anchored again (counted).

use super::wire::{FLAG_DEVICE_TIME, Frame, FrameHeader};
use robotx_msgs::{HydrophoneBlockMeta, Stamp};

/// Assembly settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AssemblerParams {
    /// Samples per channel in a full block (the simulator's: 25 000, 0.1 s at 250 kS/s).
    pub samples_per_block: usize,
    /// Frames held back waiting for a missing one before it is declared lost.
    pub reorder_window: usize,
    /// Pressure at int16 full scale, Pa (the front end's, from the boat file).
    pub full_scale_pa: f32,
    /// Receive-clock drift that re-anchors the stamps, s.
    pub reanchor_s: f64,
}

impl Default for AssemblerParams {
    fn default() -> Self {
        Self { samples_per_block: 25_000, reorder_window: 16, full_scale_pa: 1_000.0, reanchor_s: 0.02 }
    }
}

/// What happened to the frames.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AssemblerCounts {
    /// Frames taken in order (directly or after being held back).
    pub frames: u64,
    /// Frames that arrived early and were put back in order.
    pub reordered: u64,
    /// Frames dropped as late or repeated.
    pub late: u64,
    /// Samples per channel lost in holes.
    pub lost_samples: u64,
    /// Holes declared.
    pub holes: u64,
    /// Blocks emitted.
    pub blocks: u64,
    /// Blocks emitted short (closed by a hole or a restart).
    pub short_blocks: u64,
    /// Stream restarts (channel count or rate changed, or the counter jumped back).
    pub restarts: u64,
    /// Receive-clock re-anchors.
    pub reanchors: u64,
}

struct Held {
    header: FrameHeader,
    samples: Vec<i16>,
}

/// The assembler. Blocks go to the sink given to each call.
pub struct BlockAssembler {
    params: AssemblerParams,
    channels: u16,
    rate: u32,
    /// The next sample expected; `None` before the first frame.
    expected: Option<u64>,
    held: Vec<Held>,
    /// The block in progress: interleaved samples, its first sample index and time.
    block: Vec<i16>,
    block_first: u64,
    /// The latest start of a frame taken (in order or held): an earlier one after it was
    /// reordered on the way.
    newest: u64,
    block_stamp: Stamp,
    /// Samples lost before the block in progress.
    gap: u64,
    seq: u64,
    /// Receive-clock anchor: sample index and time.
    anchor: Option<(u64, Stamp)>,
    counts: AssemblerCounts,
}

/// Where finished blocks go: meta and interleaved samples.
pub trait BlockSink {
    /// One block.
    fn block(&mut self, meta: &HydrophoneBlockMeta, samples: &[i16]);
}

impl<F: FnMut(&HydrophoneBlockMeta, &[i16])> BlockSink for F {
    fn block(&mut self, meta: &HydrophoneBlockMeta, samples: &[i16]) {
        self(meta, samples)
    }
}

impl BlockAssembler {
    /// An assembler; its block buffer is sized for 16 channels once.
    pub fn new(params: AssemblerParams) -> Self {
        let params = AssemblerParams {
            samples_per_block: params.samples_per_block.max(1),
            reorder_window: params.reorder_window.max(1),
            ..params
        };
        Self {
            block: Vec::with_capacity(params.samples_per_block * 4),
            params,
            channels: 0,
            rate: 0,
            expected: None,
            held: Vec::new(),
            block_first: 0,
            newest: 0,
            block_stamp: Stamp::ZERO,
            gap: 0,
            seq: 0,
            anchor: None,
            counts: AssemblerCounts::default(),
        }
    }

    /// The counters.
    pub fn counts(&self) -> AssemblerCounts {
        self.counts
    }

    /// Takes one frame received at `recv`.
    pub fn push(&mut self, frame: &Frame<'_>, recv: Stamp, sink: &mut impl BlockSink) {
        let h = frame.header;
        let n = h.samples_per_channel as u64;
        let fs = h.sample_rate_hz as f64;
        if self.expected.is_some() && (h.channels != self.channels || h.sample_rate_hz != self.rate) {
            tracing::warn!(channels = h.channels, rate = h.sample_rate_hz, "DAQ stream format changed: restarting");
            self.restart(sink);
        }
        if let Some(e) = self.expected
            && h.first_sample + n <= e
            && e - h.first_sample > self.rate as u64
        {
            tracing::warn!(first = h.first_sample, expected = e, "DAQ sample counter went back: restarting");
            self.restart(sink);
        }
        let e = match self.expected {
            Some(e) => e,
            None => {
                self.channels = h.channels;
                self.rate = h.sample_rate_hz;
                self.expected = Some(h.first_sample);
                self.block_first = h.first_sample;
                h.first_sample
            }
        };
        // Receive-clock anchor: this frame's last sample arrived at `recv`.
        if h.flags & FLAG_DEVICE_TIME == 0 {
            let last = h.first_sample + n;
            let t_last = |a: (u64, Stamp)| a.1.0 as f64 + (last as f64 - a.0 as f64) / fs * 1e9;
            match self.anchor {
                None => self.anchor = Some((last, recv)),
                Some(a) => {
                    // Only frames in order say when their samples were taken; a late one is late.
                    if h.first_sample == e && (t_last(a) - recv.0 as f64).abs() > self.params.reanchor_s * 1e9 {
                        self.anchor = Some((last, recv));
                        self.counts.reanchors += 1;
                    }
                }
            }
        }
        if h.first_sample < e {
            self.counts.late += 1;
            return;
        }
        if h.first_sample < self.newest {
            self.counts.reordered += 1;
        }
        self.newest = self.newest.max(h.first_sample);
        if h.first_sample > e {
            if self.held.iter().any(|x| x.header.first_sample == h.first_sample) {
                self.counts.late += 1;
                return;
            }
            let samples = (0..h.channels as usize * n as usize).map(|i| frame.sample(i)).collect();
            self.held.push(Held { header: h, samples });
            self.held.sort_by_key(|x| x.header.first_sample);
            if self.held.len() > self.params.reorder_window {
                self.declare_hole(sink);
            }
            return;
        }
        self.append(&h, |i| frame.sample(i), sink);
        self.counts.frames += 1;
        self.drain_held(sink);
    }

    /// The stream has been silent: frames held back are not waiting for anything that will
    /// come, so the holes before them are losses, and the block in progress goes out short
    /// (a DAQ that stops does not keep its last samples from the detector).
    pub fn idle(&mut self, sink: &mut impl BlockSink) {
        while !self.held.is_empty() {
            self.declare_hole(sink);
        }
        self.close_block(sink);
    }

    /// Emits the block in progress, short if need be, and starts over on the next frame.
    pub fn restart(&mut self, sink: &mut impl BlockSink) {
        self.idle(sink);
        self.close_block(sink);
        self.expected = None;
        self.newest = 0;
        self.anchor = None;
        self.gap = 0;
        self.counts.restarts += 1;
    }

    fn declare_hole(&mut self, sink: &mut impl BlockSink) {
        let (Some(e), Some(first)) = (self.expected, self.held.first().map(|x| x.header.first_sample)) else {
            return;
        };
        let lost = first - e;
        self.counts.holes += 1;
        self.counts.lost_samples += lost;
        tracing::debug!(lost, at = e, "DAQ samples lost");
        self.close_block(sink);
        self.gap += lost;
        self.expected = Some(first);
        // Held only because of the hole: late, not out of order.
        self.drain_held(sink);
    }

    fn drain_held(&mut self, sink: &mut impl BlockSink) {
        while let Some(e) = self.expected {
            let Some(pos) = self.held.iter().position(|x| x.header.first_sample <= e) else { break };
            let x = self.held.remove(pos);
            if x.header.first_sample < e {
                self.counts.late += 1;
                continue;
            }
            self.append(&x.header, |i| x.samples[i], sink);
            self.counts.frames += 1;
        }
    }

    /// Appends a frame's samples (at the expected index), emitting each block as it fills.
    fn append(&mut self, h: &FrameHeader, sample: impl Fn(usize) -> i16, sink: &mut impl BlockSink) {
        let m = h.channels as usize;
        let n = h.samples_per_channel as usize;
        let full = self.params.samples_per_block * m;
        let mut k = 0;
        while k < n {
            if self.block.is_empty() {
                self.block_first = h.first_sample + k as u64;
                self.block_stamp = self.stamp_of(h, self.block_first);
            }
            let room = (full - self.block.len()) / m;
            let take = room.min(n - k);
            self.block.extend((k * m..(k + take) * m).map(&sample));
            k += take;
            if self.block.len() == full {
                self.emit(sink);
            }
        }
        self.expected = Some(h.first_sample + n as u64);
    }

    fn stamp_of(&self, h: &FrameHeader, index: u64) -> Stamp {
        let fs = h.sample_rate_hz as f64;
        if h.flags & FLAG_DEVICE_TIME != 0 {
            // In integers: an f64 of epoch nanoseconds is only good to 256 ns.
            let di = index as i128 - h.first_sample as i128;
            let dt = (di * 1_000_000_000 + h.sample_rate_hz as i128 / 2).div_euclid(h.sample_rate_hz as i128);
            return Stamp((h.device_time_ns as i128 + dt).clamp(0, i64::MAX as i128) as i64);
        }
        match self.anchor {
            Some((n0, t0)) => Stamp(t0.0 + ((index as f64 - n0 as f64) / fs * 1e9).round() as i64),
            None => Stamp::ZERO,
        }
    }

    fn close_block(&mut self, sink: &mut impl BlockSink) {
        if !self.block.is_empty() {
            self.counts.short_blocks += 1;
            self.emit(sink);
        }
    }

    fn emit(&mut self, sink: &mut impl BlockSink) {
        let m = self.channels.max(1) as usize;
        let meta = HydrophoneBlockMeta {
            stamp: self.block_stamp,
            seq: self.seq,
            sample_rate_hz: self.rate as f64,
            channels: self.channels,
            samples_per_channel: (self.block.len() / m) as u32,
            full_scale_pa: self.params.full_scale_pa,
            gap_samples: self.gap.min(u32::MAX as u64) as u32,
        };
        sink.block(&meta, &self.block);
        self.block.clear();
        self.gap = 0;
        self.seq += 1;
        self.counts.blocks += 1;
    }
}
