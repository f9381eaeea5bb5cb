//! Ping detection: a matched filter at the pinger's frequency, or a bank over 25-40 kHz when it
//! is unknown, with a constant false-alarm rate threshold.
//!
//! For a tone of angular frequency `w` and a ping of `L` samples, the matched filter's output
//! at sample `n` is the sliding DFT `S(n) = sum_{k = n-L+1..n} x(k) e^{-j w k}`, updated in
//! O(1) per sample (`S(n) = S(n-1) + x(n) e^{-j w n} - x(n-L) e^{-j w (n-L)}`). Its power
//! `E(n) = |S(n)|^2` peaks where the window covers the ping. For noise alone, `E` is
//! exponentially distributed with mean `mu`. So `mu` is estimated from the block's median of
//! `E` (a ping fills a few percent of a block), as `median / ln 2`. A detection is a run of
//! `E > T mu`, and `T = ln(1 / p_fa)` sets the false-alarm probability per window.
//!
//! At a run's peak, the window is the ping. Its sliding sums on every channel are the
//! narrowband snapshot `z_m` the beamformer needs, all with one phase reference.
//! `SNR = E_peak / mu - 1` is the matched filter's SNR; `SNR / (L / 2)` is the per-sample SNR
//! over the full band.
//!
//! When the frequency is unknown, the bank runs on channel 0 (the paper's first channel) and
//! picks the strongest bin. The frequency is then refined on the ping's window by a golden-
//! section search, and the snapshot computed there on every channel.

use crate::bank::Bank;
use std::f64::consts::TAU;

/// Detection parameters; the acoustic file's `[detector]` table, every key optional.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DetectorParams {
    /// The pinger's frequency, Hz; `None`: search `search_hz` in `step_hz` steps.
    pub frequency_hz: Option<f64>,
    /// Lowest and highest frequency of the search, Hz.
    pub search_hz: [f64; 2],
    /// Search step, Hz.
    pub step_hz: f64,
    /// Ping length, s.
    pub ping_length_s: f64,
    /// False-alarm probability per window.
    pub false_alarm: f64,
    /// Least matched-filter SNR of a reported ping, dB.
    pub min_snr_db: f64,
    /// After a ping, time during which no other is reported (the surface echo, the ring-down), s.
    pub holdoff_s: f64,
}

impl Default for DetectorParams {
    fn default() -> Self {
        Self {
            frequency_hz: None,
            search_hz: [25e3, 40e3],
            step_hz: 500.0,
            ping_length_s: 4e-3,
            false_alarm: 1e-6,
            min_snr_db: 12.0,
            holdoff_s: 0.5,
        }
    }
}

/// Why the detector refused its parameters or a block.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DetectError {
    /// A parameter out of range.
    #[error("ping detector: {0}")]
    Params(String),
    /// A block the detector cannot use.
    #[error("hydrophone block: {0}")]
    Block(String),
}

/// A complex number, as much as this crate needs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct C64 {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl C64 {
    /// `re + j im`.
    pub const fn new(re: f64, im: f64) -> Self {
        Self { re, im }
    }

    /// `e^{j a}`.
    pub fn cis(a: f64) -> Self {
        let (s, c) = a.sin_cos();
        Self { re: c, im: s }
    }

    /// `|z|^2`.
    pub fn norm2(self) -> f64 {
        self.re * self.re + self.im * self.im
    }

    /// `z w`.
    pub fn times(self, w: C64) -> Self {
        Self { re: self.re * w.re - self.im * w.im, im: self.re * w.im + self.im * w.re }
    }

    /// `conj(z) w`.
    pub fn conj_mul(self, w: C64) -> Self {
        Self { re: self.re * w.re + self.im * w.im, im: self.re * w.im - self.im * w.re }
    }

    /// `z + w`.
    pub fn plus(self, w: C64) -> Self {
        Self { re: self.re + w.re, im: self.im + w.im }
    }

    /// `a z`.
    pub fn scale(self, a: f64) -> Self {
        Self { re: a * self.re, im: a * self.im }
    }
}

/// The most channels a snapshot holds.
pub const MAX_CHANNELS: usize = 8;

/// One detected ping.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ping {
    /// Time of the window's first sample, s of the stream's clock (the block stamps').
    pub time_s: f64,
    /// Frequency, Hz (refined).
    pub frequency_hz: f64,
    /// Matched-filter SNR, dB (mean over channels).
    pub snr_db: f64,
    /// Per-sample SNR over the full band this implies, dB.
    pub sample_snr_db: f64,
    /// The narrowband snapshot: each channel's `sum x(k) e^{-j w k}` over the window, one
    /// phase reference for all.
    pub snapshot: [C64; MAX_CHANNELS],
    /// Channels in the snapshot.
    pub channels: usize,
    /// Noise power of one channel's snapshot, `E|noise|^2` (the detector's `mu`).
    pub noise_power: f64,
    /// Samples in the window.
    pub samples: usize,
}

/// The detector's state, kept from block to block.
#[derive(Debug)]
pub struct PingDetector {
    params: DetectorParams,
    fs: f64,
    channels: usize,
    window: usize,
    bank: Bank,
    freqs: Vec<f64>,
    /// Per channel, the last `history` samples then the current block (f64, Pa).
    buf: Vec<Vec<f64>>,
    history: usize,
    /// Absolute index of `buf[c][0]`.
    buf_start: u64,
    /// Absolute index of the next sample.
    next: u64,
    /// Time of absolute sample 0, s.
    t0: Option<f64>,
    /// Per new sample, the bank's most power.
    power: Vec<f64>,
    scratch: Vec<f64>,
    noise_mean: f64,
    /// The detection under way: peak power and its sample's absolute index; and the sample
    /// where it started.
    run: Option<(f64, u64)>,
    run_start: u64,
    holdoff_until: u64,
    gaps: u64,
    clipped: u64,
}

impl PingDetector {
    /// A detector for `channels` channels at `fs_hz`.
    pub fn new(params: DetectorParams, fs_hz: f64, channels: usize) -> Result<Self, DetectError> {
        let bad = |m: String| Err(DetectError::Params(m));
        if !(fs_hz.is_finite() && (10e3..=10e6).contains(&fs_hz)) {
            return bad(format!("sample rate {fs_hz} Hz is outside 10 kHz..10 MHz"));
        }
        if !(1..=MAX_CHANNELS).contains(&channels) {
            return bad(format!("{channels} channels; 1..={MAX_CHANNELS} are supported"));
        }
        let nyq = 0.5 * fs_hz;
        let freqs: Vec<f64> = match params.frequency_hz {
            Some(f) if f.is_finite() && f > 0.0 && f < nyq => vec![f],
            Some(f) => return bad(format!("frequency {f} Hz is outside (0, {nyq}) Hz")),
            None => {
                let [lo, hi] = params.search_hz;
                let st = params.step_hz;
                if !(lo.is_finite() && hi.is_finite() && st.is_finite() && st > 0.0 && lo > 0.0 && lo <= hi && hi < nyq)
                {
                    return bad(format!("search {lo}..{hi} Hz in {st} Hz steps is not within (0, {nyq}) Hz"));
                }
                let n = ((hi - lo) / st).round() as usize + 1;
                if n > 256 {
                    return bad(format!("{n} search frequencies; 256 at most"));
                }
                (0..n).map(|i| lo + i as f64 * st).collect()
            }
        };
        let window = (params.ping_length_s * fs_hz).round() as usize;
        if !(8..=1 << 20).contains(&window) {
            return bad(format!("ping length {} s is {window} samples; 8..2^20 are supported", params.ping_length_s));
        }
        if !(params.false_alarm > 0.0 && params.false_alarm < 0.5) {
            return bad(format!("false-alarm probability {} is outside (0, 0.5)", params.false_alarm));
        }
        if !(params.holdoff_s.is_finite() && params.holdoff_s >= 0.0 && params.min_snr_db.is_finite()) {
            return bad("holdoff_s and min_snr_db must be finite, holdoff_s >= 0".into());
        }
        let bank = Bank::new(&freqs.iter().map(|f| f / fs_hz).collect::<Vec<_>>());
        // A detection's window ends up to two windows after it started, and the block may end
        // just before that: three windows of history keep it.
        let history = 3 * window;
        Ok(Self {
            params,
            fs: fs_hz,
            channels,
            window,
            bank,
            freqs,
            buf: vec![Vec::new(); channels],
            history,
            buf_start: 0,
            next: 0,
            t0: None,
            power: Vec::new(),
            scratch: Vec::new(),
            noise_mean: 0.0,
            run: None,
            run_start: 0,
            holdoff_until: 0,
            gaps: 0,
            clipped: 0,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &DetectorParams {
        &self.params
    }

    /// The stream's sample rate, Hz.
    pub fn sample_rate_hz(&self) -> f64 {
        self.fs
    }

    /// Samples lost in gaps so far (the stream restarts after each), and full-scale samples seen.
    pub fn counts(&self) -> (u64, u64) {
        (self.gaps, self.clipped)
    }

    /// The noise power of the matched filter's output in the last block (`mu`).
    pub fn noise_mean(&self) -> f64 {
        self.noise_mean
    }

    /// Feeds one block: `samples` interleaved int16 (`channels` per frame), `scale` Pa per
    /// count, first sample at `time_s`, after `gap` lost samples. Detected pings go to `out`.
    pub fn process(
        &mut self,
        samples: &[i16],
        scale: f64,
        time_s: f64,
        gap: u32,
        out: &mut Vec<Ping>,
    ) -> Result<(), DetectError> {
        let ch = self.channels;
        if !samples.len().is_multiple_of(ch) || samples.is_empty() {
            return Err(DetectError::Block(format!(
                "{} samples is not a whole number of {ch}-channel frames",
                samples.len()
            )));
        }
        if !(scale.is_finite() && scale > 0.0 && time_s.is_finite()) {
            return Err(DetectError::Block(format!("scale {scale} Pa/count or time {time_s} s is not usable")));
        }
        let n = samples.len() / ch;
        // A gap (or a clock that does not follow on) restarts the stream: sums and history
        // would otherwise mix samples that are not contiguous.
        let expected = self.t0.map(|t0| t0 + self.next as f64 / self.fs);
        let follows = expected.is_some_and(|e| (e - time_s).abs() * self.fs < 0.5);
        if gap > 0 || !follows {
            if self.t0.is_some() {
                self.gaps += gap as u64;
            }
            self.restart(time_s);
        }
        // Keep the history, append the block.
        let keep = self.buf[0].len().min(self.history);
        for (c, b) in self.buf.iter_mut().enumerate() {
            let drop = b.len() - keep;
            b.drain(..drop);
            b.extend(samples.iter().skip(c).step_by(ch).map(|&s| s as f64 * scale));
        }
        self.clipped += samples.iter().filter(|&&s| s == i16::MAX || s == i16::MIN).count() as u64;
        self.buf_start = self.next - keep as u64;
        // The bank's power at every new sample, the strongest bin's.
        let mut power = std::mem::take(&mut self.power);
        power.clear();
        power.resize(n, 0.0);
        let l = self.window;
        self.bank.run(&self.buf[0], keep, self.next, l, &mut power);
        // The noise: the median over the block, the windows that are filled only.
        let filled = (l as u64).saturating_sub(self.next).min(n as u64) as usize;
        self.scratch.clear();
        self.scratch.extend_from_slice(&power[filled..]);
        if !self.scratch.is_empty() {
            let mid = self.scratch.len() / 2;
            let (_, m, _) = self.scratch.select_nth_unstable_by(mid, f64::total_cmp);
            // The bank's maximum over `B` independent exponentials has median
            // `mu * -ln(1 - 0.5^(1/B))`.
            let b = self.bank.len() as f64;
            let med_factor = -(1.0 - 0.5f64.powf(1.0 / b)).ln();
            self.noise_mean = *m / med_factor;
        }
        let mu = self.noise_mean;
        // The threshold: the bank's maximum exceeds `T mu` with probability `1 - (1 - e^-T)^B`.
        let t = (self.bank.len() as f64 / self.params.false_alarm).ln();
        // A detection starts where the power first crosses the threshold, and its peak is the
        // most power in the next two windows: the window slides onto the ping, covers it, and
        // slides off in that time. (Ending at the first dip under the threshold would report
        // a window half on the ping, when noise dips it on the way up.)
        for (i, &p) in power.iter().enumerate().skip(filled) {
            let abs = self.next + i as u64;
            match &mut self.run {
                None if p > t * mu && abs >= self.holdoff_until => {
                    self.run = Some((p, abs));
                    self.run_start = abs;
                }
                None => {}
                Some(run) => {
                    if p > run.0 {
                        *run = (p, abs);
                    }
                    if abs >= self.run_start + 2 * l as u64 {
                        let (peak, at) = *run;
                        self.run = None;
                        if let Some(ping) = self.finish(peak, at, mu) {
                            out.push(ping);
                            self.holdoff_until = at + (self.params.holdoff_s * self.fs) as u64;
                        }
                    }
                }
            }
        }
        self.power = power;
        self.next += n as u64;
        Ok(())
    }

    fn restart(&mut self, time_s: f64) {
        self.t0 = Some(time_s);
        self.next = 0;
        self.buf_start = 0;
        for b in &mut self.buf {
            b.clear();
        }
        self.bank.reset();
        self.run = None;
        self.holdoff_until = 0;
    }

    /// The ping whose window ends at absolute sample `at`, found with power `peak`.
    fn finish(&self, peak: f64, at: u64, mu: f64) -> Option<Ping> {
        let l = self.window;
        let end = at.checked_sub(self.buf_start)? as usize;
        let start = (end + 1).checked_sub(l)?;
        if end >= self.buf[0].len() {
            return None;
        }
        // Refine the frequency on channel 0's window: a scan a step either side of the bin, at
        // a fifth of the DFT's main-lobe half-width (so the scan cannot pick a sidelobe), then
        // golden section around the best.
        let power_at = |f: f64| dft(&self.buf[0][start..=end], f / self.fs, at + 1 - l as u64).norm2();
        // The bin it was found in: the bank keeps only the strongest power, so ask again.
        let f0 = self.freqs.iter().copied().max_by(|a, b| power_at(*a).total_cmp(&power_at(*b))).unwrap_or(0.0);
        let f = if self.freqs.len() > 1 {
            let fine = 0.2 * self.fs / l as f64;
            let n = (self.params.step_hz / fine).ceil() as i64;
            let best = (-n..=n)
                .map(|i| f0 + i as f64 * fine)
                .max_by(|a, b| power_at(*a).total_cmp(&power_at(*b)))
                .unwrap_or(f0);
            golden_max(power_at, best - fine, best + fine, 20)
        } else {
            f0
        };
        let mut snapshot = [C64::default(); MAX_CHANNELS];
        let mut snr = 0.0;
        for (c, z) in snapshot.iter_mut().enumerate().take(self.channels) {
            *z = dft(&self.buf[c][start..=end], f / self.fs, at + 1 - l as u64);
            snr += (z.norm2() / mu - 1.0).max(1e-3);
        }
        let snr = snr / self.channels as f64;
        let snr_db = 10.0 * snr.log10();
        if snr_db < self.params.min_snr_db || !peak.is_finite() {
            return None;
        }
        let t0 = self.t0?;
        Some(Ping {
            time_s: t0 + (at + 1 - l as u64) as f64 / self.fs,
            frequency_hz: f,
            snr_db,
            sample_snr_db: 10.0 * (snr / (0.5 * l as f64)).log10(),
            snapshot,
            channels: self.channels,
            noise_power: mu,
            samples: l,
        })
    }
}

/// `sum_k x[k] e^{-j 2 pi nu (k0 + k)}`: the window's DFT at `nu` cycles per sample, phase
/// referred to absolute sample 0 as the sliding sums are.
pub fn dft(x: &[f64], nu: f64, k0: u64) -> C64 {
    let step = C64::cis(-TAU * nu);
    // The phase at k0, reduced first so a long stream keeps its precision.
    let mut ph = C64::cis(-TAU * (nu * k0 as f64).fract());
    let mut acc = C64::default();
    for &v in x {
        acc = acc.plus(ph.scale(v));
        ph = ph.times(step);
    }
    acc
}

/// The maximum of a unimodal `f` on `[a, b]` by golden-section search, `iters` steps.
pub(crate) fn golden_max(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64, iters: usize) -> f64 {
    if b <= a {
        return a;
    }
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..iters {
        if fc > fd {
            b = d;
            (d, fd) = (c, fc);
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            (c, fc) = (d, fd);
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    0.5 * (a + b)
}

/// The ping in a window already cut around it (each channel's samples, `fs_hz`): the
/// `ping_length_s` stretch with the most power at `frequency_hz` summed over the channels,
/// found by sliding sums, and its snapshot. The noise power comes from the same stretch's DFT
/// 2 and 3 kHz either side of the tone (outside its main lobe, inside the front end's band).
/// For data gated by someone else (a peer benchmark's windows); the stream goes through
/// [`PingDetector`].
pub fn ping_in_window(x: &[&[f64]], fs_hz: f64, frequency_hz: f64, ping_length_s: f64) -> Option<Ping> {
    let m = x.len();
    let n = x.iter().map(|c| c.len()).min()?;
    let l = ((ping_length_s * fs_hz).round() as usize).min(n);
    if m == 0 || m > MAX_CHANNELS || l < 8 || !(fs_hz > 0.0 && frequency_hz > 0.0) {
        return None;
    }
    let nu = frequency_hz / fs_hz;
    let step = C64::cis(-TAU * nu);
    // Sliding sums per channel; the offset with the most summed power.
    let mut sums = [C64::default(); MAX_CHANNELS];
    let (mut ph, mut tail) = (C64::new(1.0, 0.0), C64::new(1.0, 0.0));
    let (mut best, mut at) = (f64::MIN, l - 1);
    for i in 0..n {
        for (c, s) in sums.iter_mut().enumerate().take(m) {
            *s = s.plus(ph.scale(x[c][i]));
            if i >= l {
                *s = s.plus(tail.scale(-x[c][i - l]));
            }
        }
        ph = ph.times(step);
        if i >= l {
            tail = tail.times(step);
        }
        if i + 1 >= l {
            let p: f64 = sums[..m].iter().map(|s| s.norm2()).sum();
            if p > best {
                (best, at) = (p, i);
            }
        }
    }
    let start = at + 1 - l;
    let mut snapshot = [C64::default(); MAX_CHANNELS];
    for (c, z) in snapshot.iter_mut().enumerate().take(m) {
        *z = dft(&x[c][start..=at], nu, start as u64);
    }
    let mut noise = 0.0;
    for c in x.iter().take(m) {
        for df in [-3e3, -2e3, 2e3, 3e3] {
            noise += dft(&c[start..=at], (frequency_hz + df) / fs_hz, start as u64).norm2();
        }
    }
    let mu = (noise / (4 * m) as f64).max(1e-30);
    let snr = (snapshot[..m].iter().map(|z| z.norm2() / mu - 1.0).sum::<f64>() / m as f64).max(1e-3);
    Some(Ping {
        time_s: start as f64 / fs_hz,
        frequency_hz,
        snr_db: 10.0 * snr.log10(),
        sample_snr_db: 10.0 * (snr / (0.5 * l as f64)).log10(),
        snapshot,
        channels: m,
        noise_power: mu,
        samples: l,
    })
}
