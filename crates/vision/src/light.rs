//! The light buoy's sequence: the paper's Algorithm 2 with its adaptive thresholds.
//!
//! Each frame, the LED panel's window gives a colour or none ([`led_colour`]: bright, saturated
//! pixels voting by hue). [`LightSequence`] then runs Algorithm 2:
//!
//! 1. wait for a first detection;
//! 2. wait until nothing is detected for `gap_s` (the dark pause: the sequence starts after it);
//! 3. while fewer than three colours are held: a colour seen in `min_run` frames running that
//!    differs from the last held is appended; a dark spell of `reset_s` returns to step 2.
//!
//! The thresholds adapt as the paper's did: more admissive when nothing has been detected for
//! `loosen_after_s` (a dim panel, a dark exposure), more restrictive when the pause has not been
//! found for `tighten_after_s` (false detections fill it). Time is the frames' stamps, so a
//! dropped frame only leaves a longer step between two. Every complete sequence is reported;
//! its confidence grows as later sequences agree with it.

use crate::colour::RgbImage;
use crate::hsv::rgb_to_hsv;
use crate::window::Window;
use robotx_msgs::{Colour, Stamp};

/// The panel's colours.
const LEDS: [Colour; 4] = [Colour::Red, Colour::Yellow, Colour::Green, Colour::Blue];

/// Thresholds of a lit pixel; [`LightSequence`] adapts them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LedThresholds {
    /// Least saturation (0..255).
    pub saturation: u8,
    /// Least value (0..255).
    pub value: u8,
    /// Fewest lit pixels for a detection.
    pub min_pixels: u32,
    /// Least share of the panel's expected area lit in one colour: a lit panel fills its face,
    /// a red buoy or a roof in the window's margin is a few pixels of it.
    pub min_fill: f32,
}

impl Default for LedThresholds {
    fn default() -> Self {
        Self { saturation: 150, value: 150, min_pixels: 3, min_fill: 0.25 }
    }
}

/// The hue class (OpenCV 0..180) of a lit pixel: red, yellow, green, blue, or `None` (between).
fn led_class(h: u8) -> Option<usize> {
    match h {
        0..=9 | 160..=179 => Some(0),
        18..=40 => Some(1),
        45..=85 => Some(2),
        95..=135 => Some(3),
        _ => None,
    }
}

/// The colour the panel shows in `window`, or `None` when it is dark: fewer lit pixels of one
/// colour than `min_pixels`, or than `min_fill` of `panel_px` (the panel's face as the
/// geometry predicts it, px). Also returns how many pixels voted for it.
pub fn led_colour(img: &RgbImage<'_>, window: &Window, panel_px: f64, t: &LedThresholds) -> (Option<Colour>, u32) {
    if window.x1 > img.width || window.y1 > img.height {
        return (None, 0);
    }
    let mut votes = [0u32; 4];
    for y in window.y0..window.y1 {
        let row = &img.data[3 * (y as usize * img.width as usize)..];
        for x in window.x0..window.x1 {
            let i = 3 * x as usize;
            let hsv = rgb_to_hsv(row[i], row[i + 1], row[i + 2]);
            if hsv.s >= t.saturation
                && hsv.v >= t.value
                && let Some(k) = led_class(hsv.h)
            {
                votes[k] += 1;
            }
        }
    }
    let (k, &n) = votes.iter().enumerate().max_by_key(|&(k, &n)| (n, std::cmp::Reverse(k))).unwrap_or((0, &0));
    let least = (t.min_pixels as f64).max(t.min_fill as f64 * panel_px);
    if n as f64 >= least { (Some(LEDS[k]), n) } else { (None, n) }
}

/// Parameters of Algorithm 2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SequenceParams {
    /// A dark spell at least this long is the pause, s (the pause is 2 s in both timings).
    pub gap_s: f64,
    /// A dark spell this long in mid-sequence starts over, s (longer than a missed frame,
    /// shorter than the pause).
    pub reset_s: f64,
    /// Frames running of one colour before it is taken (a one-frame glint is not a colour).
    pub min_run: u32,
    /// Nothing detected this long: loosen the thresholds, s.
    pub loosen_after_s: f64,
    /// No pause found this long: tighten them, s.
    pub tighten_after_s: f64,
    /// Step of an adaptation, in saturation and value.
    pub step: u8,
    /// Loosest thresholds.
    pub loosest: LedThresholds,
    /// Strictest thresholds.
    pub strictest: LedThresholds,
}

impl Default for SequenceParams {
    fn default() -> Self {
        Self {
            gap_s: 1.5,
            reset_s: 0.45,
            min_run: 2,
            loosen_after_s: 4.0,
            tighten_after_s: 6.0,
            step: 15,
            loosest: LedThresholds { saturation: 60, value: 60, min_pixels: 2, min_fill: 0.05 },
            strictest: LedThresholds { saturation: 240, value: 240, min_pixels: 3, min_fill: 0.7 },
        }
    }
}

/// A complete sequence and how far to trust it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SequenceReport {
    /// The three colours, in order.
    pub colours: [Colour; 3],
    /// Complete sequences seen, and how many of them agree with this one in a row.
    pub seen: u32,
    /// Agreeing sequences in a row, this one included.
    pub agreeing: u32,
    /// `1 - 2^-agreeing`: one sequence 0.5, two agreeing 0.75, three 0.875.
    pub confidence: f32,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Phase {
    /// Step 2 of Algorithm 2.
    WaitFirst,
    /// Step 3, since when.
    WaitGap { since: Stamp },
    /// Steps 4-12.
    Collect,
}

/// Algorithm 2's state.
#[derive(Clone, Debug)]
pub struct LightSequence {
    params: SequenceParams,
    thresholds: LedThresholds,
    phase: Phase,
    held: Vec<Colour>,
    /// The colour of the current run and its length in frames.
    run: Option<(Colour, u32)>,
    last_detection: Option<Stamp>,
    last_adapt: Option<Stamp>,
    first: Option<Stamp>,
    report: Option<SequenceReport>,
    loosened: u32,
    tightened: u32,
}

impl LightSequence {
    /// A detector starting from `thresholds`.
    pub fn new(params: SequenceParams, thresholds: LedThresholds) -> Self {
        Self {
            params,
            thresholds,
            phase: Phase::WaitFirst,
            held: Vec::with_capacity(3),
            run: None,
            last_detection: None,
            last_adapt: None,
            first: None,
            report: None,
            loosened: 0,
            tightened: 0,
        }
    }

    /// The thresholds to detect the next frame with.
    pub fn thresholds(&self) -> &LedThresholds {
        &self.thresholds
    }

    /// The latest complete sequence.
    pub fn report(&self) -> Option<&SequenceReport> {
        self.report.as_ref()
    }

    /// How often the thresholds were loosened and tightened.
    pub fn adaptations(&self) -> (u32, u32) {
        (self.loosened, self.tightened)
    }

    /// Takes one frame's detection (`None`: dark) at `stamp`; returns a sequence when this frame
    /// completed one.
    pub fn observe(&mut self, stamp: Stamp, detection: Option<Colour>) -> Option<SequenceReport> {
        let p = self.params;
        match detection {
            Some(c) => {
                self.run = match self.run {
                    Some((r, n)) if r == c => Some((r, n + 1)),
                    _ => Some((c, 1)),
                };
            }
            None => self.run = None,
        }
        let confirmed = self.run.is_some_and(|(_, n)| n >= p.min_run);
        self.adapt(stamp, confirmed);
        let dark_for = |last: Option<Stamp>| last.map_or(f64::INFINITY, |l| stamp.secs_since(l));
        let mut done = None;
        match self.phase {
            Phase::WaitFirst => {
                if confirmed {
                    self.phase = Phase::WaitGap { since: stamp };
                }
            }
            Phase::WaitGap { .. } => {
                if detection.is_some() && dark_for(self.last_detection) >= p.gap_s {
                    self.phase = Phase::Collect;
                    self.held.clear();
                }
            }
            Phase::Collect => {}
        }
        if self.phase == Phase::Collect {
            match (detection, self.run) {
                (Some(_), Some((c, n))) if n >= p.min_run && self.held.last() != Some(&c) => {
                    self.held.push(c);
                    if let [a, b, c] = self.held[..] {
                        done = Some(self.complete([a, b, c]));
                        self.phase = Phase::WaitGap { since: stamp };
                    }
                }
                (None, _) if dark_for(self.last_detection) >= p.reset_s => {
                    // Step 10: the run broke off (we came in mid-sequence, or lost the panel).
                    self.phase = Phase::WaitGap { since: stamp };
                }
                _ => {}
            }
        }
        // Only a colour held `min_run` frames counts as a detection for the dark timers: a
        // one-frame glint in the pause does not cut the pause short.
        if self.run.is_some_and(|(_, n)| n >= p.min_run) {
            self.last_detection = Some(stamp);
        }
        done
    }

    fn complete(&mut self, colours: [Colour; 3]) -> SequenceReport {
        let (seen, agreeing) = match self.report {
            Some(r) if r.colours == colours => (r.seen + 1, r.agreeing + 1),
            Some(r) => (r.seen + 1, 1),
            None => (1, 1),
        };
        let r = SequenceReport { colours, seen, agreeing, confidence: 1.0 - 0.5f32.powi(agreeing as i32) };
        self.report = Some(r);
        r
    }

    /// Loosens after a long time with nothing detected; tightens after a long time without the
    /// pause. At most one step per adaptation period.
    fn adapt(&mut self, stamp: Stamp, detected: bool) {
        let p = self.params;
        let first = *self.first.get_or_insert(stamp);
        let since_adapt = stamp.secs_since(self.last_adapt.unwrap_or(first));
        let dark = stamp.secs_since(self.last_detection.unwrap_or(first));
        if !detected && dark >= p.loosen_after_s && since_adapt >= p.loosen_after_s {
            let t = &mut self.thresholds;
            t.saturation = t.saturation.saturating_sub(p.step).max(p.loosest.saturation);
            t.value = t.value.saturating_sub(p.step).max(p.loosest.value);
            t.min_pixels = t.min_pixels.saturating_sub(1).max(p.loosest.min_pixels);
            t.min_fill = (t.min_fill * 0.7).max(p.loosest.min_fill);
            self.last_adapt = Some(stamp);
            self.loosened += 1;
        }
        if let Phase::WaitGap { since } = self.phase
            && stamp.secs_since(since) >= p.tighten_after_s
            && since_adapt >= p.tighten_after_s
        {
            let t = &mut self.thresholds;
            t.saturation = t.saturation.saturating_add(p.step).min(p.strictest.saturation);
            t.value = t.value.saturating_add(p.step).min(p.strictest.value);
            t.min_fill = (t.min_fill * 1.5).min(p.strictest.min_fill);
            self.last_adapt = Some(stamp);
            self.phase = Phase::WaitGap { since: stamp };
            self.tightened += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The panel's colour at `t` s for a sequence with colours of `on` s and a 2 s pause.
    fn shown(seq: [Colour; 3], on: f64, t: f64) -> Option<Colour> {
        let period = 3.0 * on + 2.0;
        seq.get((t.rem_euclid(period) / on) as usize).copied()
    }

    fn run(seq: [Colour; 3], on: f64, start: f64, drop_every: usize) -> (Option<SequenceReport>, f64) {
        let mut l = LightSequence::new(SequenceParams::default(), LedThresholds::default());
        for k in 0..300 {
            let t = start + k as f64 * 0.1;
            if drop_every > 0 && k % drop_every == 3 {
                continue;
            }
            if let Some(r) = l.observe(Stamp::from_secs_f64(t), shown(seq, on, t)) {
                return (Some(r), t - start);
            }
        }
        (None, 30.0)
    }

    #[test]
    fn algorithm_2_reads_both_timings_from_any_phase_with_dropped_frames() {
        let seq = [Colour::Green, Colour::Red, Colour::Yellow];
        for on in [0.5, 1.0] {
            for k in 0..20 {
                let start = k as f64 * 0.37;
                for drop in [0, 7] {
                    let (r, after) = run(seq, on, start, drop);
                    let r = r.unwrap_or_else(|| panic!("{on} s colours from {start} s, drop {drop}: nothing"));
                    assert_eq!(r.colours, seq, "{on} s colours from {start} s");
                    // At most the rest of one period, then a whole one.
                    assert!(after <= 2.0 * (3.0 * on + 2.0) + 0.3, "{after} s");
                }
            }
        }
    }

    #[test]
    fn repeats_raise_the_confidence_and_a_glint_mid_pause_does_not_start_a_sequence() {
        let seq = [Colour::Blue, Colour::Yellow, Colour::Red];
        let mut l = LightSequence::new(SequenceParams::default(), LedThresholds::default());
        let mut reports = Vec::new();
        for k in 0..200 {
            let t = k as f64 * 0.1;
            // A one-frame green glint in every pause.
            let glint = (t.rem_euclid(3.5) - 2.5).abs() < 0.05;
            let d = if glint { Some(Colour::Green) } else { shown(seq, 0.5, t) };
            reports.extend(l.observe(Stamp::from_secs_f64(t), d));
        }
        assert!(reports.len() >= 3, "{reports:?}");
        assert!(reports.iter().all(|r| r.colours == seq), "{reports:?}");
        let last = reports.last().unwrap();
        assert!(last.agreeing >= 3 && last.confidence > 0.85, "{last:?}");
    }

    #[test]
    fn thresholds_loosen_when_blind_and_tighten_when_the_pause_never_comes() {
        let mut l = LightSequence::new(SequenceParams::default(), LedThresholds::default());
        for k in 0..100 {
            l.observe(Stamp::from_secs_f64(k as f64 * 0.1), None);
        }
        assert!(l.adaptations().0 >= 2 && l.thresholds().value < 150, "{:?} {:?}", l.adaptations(), l.thresholds());
        // Something lit all the time (a false detection filling the pause).
        let mut l = LightSequence::new(SequenceParams::default(), LedThresholds::default());
        for k in 0..200 {
            l.observe(Stamp::from_secs_f64(k as f64 * 0.1), Some(Colour::Red));
        }
        assert!(l.adaptations().1 >= 2 && l.thresholds().value > 150, "{:?} {:?}", l.adaptations(), l.thresholds());
        assert!(l.report().is_none());
    }
}
