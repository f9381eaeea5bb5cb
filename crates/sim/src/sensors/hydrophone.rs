//! The hydrophone array, its analog front end and the DAQ: what the acoustics stack receives
//! from a pinger (paper section 4; `shared/reference/acoustics.md`).
//!
//! Signal chain, per element `m` (body-frame position `e_m`, world position `e_m(t)` from the
//! body pose at `t`):
//!
//! 1. Pinger: tone bursts `s(tau) = w(tau) sin(2 pi f tau)`, `0 <= tau <= L` (L = 4 ms), emitted
//!    at `t_k = first_ping_s + k period` (k >= 0), `w` a raised-cosine rise and fall of
//!    `ping_rise_s`. Source pressure amplitude `p0 = 1 uPa * 10^(SL / 20)` at 1 m.
//! 2. Propagation, spherical spreading: the field of a fixed point source is
//!    `p(x, t) = p0 / |x - q| * s(t - t_k - |x - q| / c)`, so element `m` reads
//!    `x_m(t) = p0 / r_m(t) * s(t - t_k - r_m(t) / c)`, `r_m(t) = |q - e_m(t)|`, evaluated at the
//!    exact sample times (fractional delays exact, no interpolation). Over one ping `r_m(t)` is
//!    taken linear between its values at the ping's first and last arrival, which keeps the
//!    Doppler of a moving array.
//! 3. Multipath (optional): the pressure-release surface `z = 0` adds an image source at
//!    `q' = (qx, qy, -qz)` with amplitude `reflection * p0 / r'_m`.
//! 4. Ambient noise: white, Gaussian, independent per channel, added at the hydrophone (before
//!    the front end, so the front end shapes signal and noise alike and the in-band SNR is the
//!    one the Cramer-Rao bound assumes). Its level: `sigma` directly, or from the per-sample SNR
//!    over the full band, `SNR = (A^2 / 2) / sigma^2`, `A = p0 / r` the direct-path amplitude at
//!    the array centre.
//! 5. Front end (the paper's AFB), identical on every channel so the inter-channel delays
//!    survive: 2nd-order Butterworth high-pass (10 kHz), gain (x2), 2nd-order Butterworth
//!    low-pass (50 kHz), as biquads by the bilinear transform with prewarping.
//! 6. DAQ: int16, `full_scale_pa` at 32767, saturating (clipped samples counted).
//!
//! Cost: the budget is about 10 ns per sample and channel (a second of 4-channel 250 kS/s audio
//! in 10 ms; `benches/hydrophone.rs` measures about half that). So the tone is computed only
//! where a ping is; the noise takes 32 bits of [`FastRng`] per sample, four channels at a time;
//! the front end runs four channels as the lanes of one `[f32; 4]`; and noise, filters and
//! quantiser are separate passes over the block, each a tight loop.
//!
//! Blocks: block `k` holds samples `k N .. (k + 1) N` per channel (`N = round(fs * block_s)`),
//! sample `n` at `n / fs` s of simulated time, stamped with its first sample's time.

use crate::sensors::motion::BodyState;
use crate::sensors::noise::FastRng;
use robotx_msgs::{HydrophoneBlockMeta, Stamp};
use serde::Deserialize;
use std::f64::consts::{PI, SQRT_2, TAU};

/// With [`NoiseLevel::Snr`] held at the current range but no pinger yet, the noise is that of a
/// pinger this far away (m).
pub const NO_PINGER_RANGE_M: f64 = 30.0;

/// The most elements an array may have (the calibration file's limit).
pub const MAX_ELEMENTS: usize = 16;

/// Why the hydrophone model refused its inputs; messages name the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HydrophoneError {
    /// A parameter out of range.
    #[error("hydrophone parameters: {0}")]
    Params(String),
    /// Too few or too many elements, or a position not finite.
    #[error("hydrophone array: {0}")]
    Elements(String),
    /// The pinger's position or frequency.
    #[error("pinger: {0}")]
    Pinger(String),
    /// A body state or time not finite.
    #[error("body state: {0}")]
    Body(String),
    /// A fault-hook value out of range.
    #[error("hydrophone fault: {0}")]
    Fault(String),
}

/// How loud the ambient noise is.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum NoiseLevel {
    /// Per-sample SNR over the full band, `(A^2 / 2) / sigma^2`, dB, with `A` the direct-path
    /// amplitude at the array centre: at `reference_range_m` if given (the noise is then fixed
    /// and the SNR falls with range, as on the water), else at the current range (the SNR held
    /// whatever the range: a test bench). With no pinger the noise keeps its last level.
    Snr {
        /// dB.
        snr_db: f64,
        /// m; `None`: the current range.
        #[serde(default)]
        reference_range_m: Option<f64>,
    },
    /// Fixed white-noise standard deviation at the hydrophone, Pa.
    Absolute {
        /// Pa (0: no noise).
        sigma_pa: f64,
    },
}

/// The surface-reflected path.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Multipath {
    /// Pressure reflection coefficient of the surface, -1..=1 (-0.9: a slightly rough
    /// pressure-release surface; the image arrives inverted).
    pub reflection: f64,
}

/// The analog amplifier and filter board: high-pass, gain, low-pass.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FrontEnd {
    /// 2nd-order Butterworth high-pass corner, Hz.
    pub highpass_hz: f64,
    /// 2nd-order Butterworth low-pass corner, Hz.
    pub lowpass_hz: f64,
    /// Voltage (pressure-equivalent) gain between the two filters.
    pub gain: f64,
}

impl Default for FrontEnd {
    /// The paper's board: 10 kHz high-pass, x2, 50 kHz low-pass.
    fn default() -> Self {
        Self { highpass_hz: 10e3, lowpass_hz: 50e3, gain: 2.0 }
    }
}

impl FrontEnd {
    /// The digital front end's magnitude response at `f_hz` when sampled at `fs_hz`. The
    /// bilinear transform maps analog `Omega` to digital `f` by `Omega = tan(pi f / fs)`, and
    /// prewarping puts each corner at `K = tan(pi fc / fs)`, so with `W = tan(pi f / fs)`:
    /// `|H| = gain * (W/Kh)^2 / sqrt(1 + (W/Kh)^4) / sqrt(1 + (W/Kl)^4)`.
    pub fn magnitude(&self, f_hz: f64, fs_hz: f64) -> f64 {
        let w = (PI * f_hz / fs_hz).tan();
        let h = w / (PI * self.highpass_hz / fs_hz).tan();
        let l = w / (PI * self.lowpass_hz / fs_hz).tan();
        self.gain * h * h / (1.0 + h.powi(4)).sqrt() / (1.0 + l.powi(4)).sqrt()
    }
}

/// The simulated array's signal, noise, front end and DAQ.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HydrophoneParams {
    /// Samples per second per channel, 150e3..=1e6 Hz (team DAQs).
    pub sample_rate_hz: f64,
    /// Block length, s; a block holds `round(sample_rate_hz * block_s)` samples per channel.
    pub block_s: f64,
    /// Speed of sound, m/s (sea water 1534; fresh 1482; Singapore 1541).
    pub sound_speed_m_s: f64,
    /// Pinger source level, dB re 1 uPa at 1 m (ALP-365 class: 160-177).
    pub source_level_db: f64,
    /// Ping length, s.
    pub ping_length_s: f64,
    /// Raised-cosine rise (and fall) time of a ping, s (0: rectangular).
    pub ping_rise_s: f64,
    /// Time between pings, s.
    pub ping_period_s: f64,
    /// Ambient noise level.
    pub noise: NoiseLevel,
    /// The surface-reflected path, if modelled.
    pub multipath: Option<Multipath>,
    /// The analog front end.
    pub front_end: FrontEnd,
    /// Pressure after the front end at int16 full scale (32767), Pa.
    pub full_scale_pa: f32,
}

impl Default for HydrophoneParams {
    /// The robotx values: 250 kS/s in 0.1 s blocks (25 000 samples per channel, the bus topic's
    /// capacity), sea water, a 170 dB pinger with 4 ms pings every 2 s, 0 dB per-sample SNR at
    /// 30 m (+30 dB after integrating a ping), no multipath, the paper's front end, and 1000 Pa
    /// full scale (a pinger 1 m away, after the x2 gain, is 63 % of it).
    fn default() -> Self {
        Self {
            sample_rate_hz: 250e3,
            block_s: 0.1,
            sound_speed_m_s: 1534.0,
            source_level_db: 170.0,
            ping_length_s: 4e-3,
            ping_rise_s: 0.2e-3,
            ping_period_s: 2.0,
            noise: NoiseLevel::Snr { snr_db: 0.0, reference_range_m: Some(NO_PINGER_RANGE_M) },
            multipath: None,
            front_end: FrontEnd::default(),
            full_scale_pa: 1000.0,
        }
    }
}

/// `Err` naming `{field}.{name}` unless `v` is finite and within `lo..=hi`.
fn check(field: &str, name: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<(), String> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(format!("{field}.{name}: {v} is outside {lo}..={hi}{unit}"))
    }
}

impl HydrophoneParams {
    /// Checks every number; `field` (e.g. `sensors.hydrophones`) prefixes the names in the error.
    pub fn validate(&self, field: &str) -> Result<(), String> {
        let fs = self.sample_rate_hz;
        check(field, "sample_rate_hz", fs, 150e3, 1e6, " Hz")?;
        check(field, "block_s", self.block_s, 1e-3, 1.0, " s")?;
        check(field, "sound_speed_m_s", self.sound_speed_m_s, 1300.0, 1700.0, " m/s")?;
        check(field, "source_level_db", self.source_level_db, 100.0, 230.0, " dB re 1 uPa at 1 m")?;
        check(field, "ping_length_s", self.ping_length_s, 1e-4, 0.1, " s")?;
        check(field, "ping_rise_s", self.ping_rise_s, 0.0, 0.5 * self.ping_length_s, " s (half the ping)")?;
        check(field, "ping_period_s", self.ping_period_s, 2.0 * self.ping_length_s, 60.0, " s (from twice the ping)")?;
        match self.noise {
            NoiseLevel::Snr { snr_db, reference_range_m } => {
                check(field, "noise.snr_db", snr_db, -60.0, 100.0, " dB")?;
                if let Some(r) = reference_range_m {
                    check(field, "noise.reference_range_m", r, 0.1, 10e3, " m")?;
                }
            }
            NoiseLevel::Absolute { sigma_pa } => check(field, "noise.sigma_pa", sigma_pa, 0.0, 1e5, " Pa")?,
        }
        if let Some(m) = self.multipath {
            check(field, "multipath.reflection", m.reflection, -1.0, 1.0, "")?;
        }
        let f = &self.front_end;
        // The bilinear map tan(pi f / fs) runs off to infinity at Nyquist: corners below 0.45 fs.
        check(field, "front_end.lowpass_hz", f.lowpass_hz, 1.0, 0.45 * fs, " Hz (0.45 of the sample rate)")?;
        check(field, "front_end.highpass_hz", f.highpass_hz, 1.0, f.lowpass_hz, " Hz (below the low-pass)")?;
        check(field, "front_end.gain", f.gain, 1e-3, 1e4, "")?;
        check(field, "full_scale_pa", self.full_scale_pa as f64, 1e-3, 1e7, " Pa")?;
        Ok(())
    }

    /// Pinger source pressure amplitude at 1 m: `p0 = 1e-6 Pa * 10^(SL / 20)`.
    pub fn source_pa_at_1m(&self) -> f64 {
        1e-6 * 10f64.powf(self.source_level_db / 20.0)
    }

    /// The white-noise standard deviation at the hydrophone for a direct-path range `range_m`
    /// (ignored by [`NoiseLevel::Absolute`]): `sigma = A / sqrt(2 * 10^(SNR / 10))`, `A = p0 / r`.
    pub fn noise_sigma_pa(&self, range_m: f64) -> f64 {
        match self.noise {
            NoiseLevel::Absolute { sigma_pa } => sigma_pa,
            NoiseLevel::Snr { snr_db, reference_range_m } => {
                let a = self.source_pa_at_1m() / reference_range_m.unwrap_or(range_m).max(1e-3);
                a / (2.0 * 10f64.powf(snr_db / 10.0)).sqrt()
            }
        }
    }
}

/// The pinger as the node places it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PingerSource {
    /// ENU position, m; z is up from the mean water level, so a pinger 2 m deep has z = -2.
    pub position_m: [f64; 3],
    /// Tone frequency, Hz (RobotX: 25-40 kHz).
    pub frequency_hz: f64,
    /// Emission time of ping 0, s of simulated time; pings follow every `ping_period_s`.
    pub first_ping_s: f64,
}

impl PingerSource {
    /// Checks the pinger against a sample rate: finite, in the water (z <= 0), below Nyquist.
    pub fn validate(&self, sample_rate_hz: f64) -> Result<(), String> {
        for (k, v) in self.position_m.iter().enumerate() {
            if !(v.is_finite() && v.abs() <= 1e6) {
                return Err(format!("position_m[{k}]: {v} is not finite or beyond 1e6 m"));
            }
        }
        if self.position_m[2] > 0.0 {
            return Err(format!("position_m[2]: {} is above the surface (depth is negative z)", self.position_m[2]));
        }
        let nyq = 0.5 * sample_rate_hz;
        if !(self.frequency_hz.is_finite() && self.frequency_hz > 0.0 && self.frequency_hz < nyq) {
            return Err(format!("frequency_hz: {} is outside (0, {nyq}) Hz", self.frequency_hz));
        }
        if !(self.first_ping_s.is_finite() && self.first_ping_s.abs() <= 1e9) {
            return Err(format!("first_ping_s: {} is not finite", self.first_ping_s));
        }
        Ok(())
    }
}

/// A 2nd-order Butterworth section by the bilinear transform with prewarping, as
/// `H(z) = g (1 + c1 z^-1 + z^-2) / (1 + a1 z^-1 + a2 z^-2)`: `K = tan(pi fc / fs)`,
/// `D = 1 + sqrt2 K + K^2`, `a1 = 2 (K^2 - 1) / D`, `a2 = (1 - sqrt2 K + K^2) / D`; low-pass
/// `g = K^2 / D`, `c1 = 2`; high-pass `g = 1 / D`, `c1 = -2`. Returns `(g, a1, a2)`.
fn butterworth(fc_hz: f64, fs_hz: f64, highpass: bool) -> (f64, f64, f64) {
    let k = (PI * fc_hz / fs_hz).tan();
    let d = 1.0 + SQRT_2 * k + k * k;
    let g = if highpass { 1.0 / d } else { k * k / d };
    (g, 2.0 * (k * k - 1.0) / d, (1.0 - SQRT_2 * k + k * k) / d)
}

/// The front end on four lanes: high-pass, then low-pass (the gain and the Pa-to-counts scale
/// folded into its numerator), in direct form I with the high-pass output history shared as
/// the low-pass input history. Each section's feedback is `y = f - a1 y1` with `f` computed
/// off the recursion, so the loop-carried chain is one multiply and one subtract.
#[derive(Clone, Copy, Debug, Default)]
struct FrontEnd4 {
    /// High-pass `(g, a1, a2)`; low-pass `(g, a1, a2)`.
    hp: [f32; 3],
    lp: [f32; 3],
    /// Input, high-pass output and low-pass output, one and two samples back.
    x1: [f32; 4],
    x2: [f32; 4],
    h1: [f32; 4],
    h2: [f32; 4],
    y1: [f32; 4],
    y2: [f32; 4],
}

impl FrontEnd4 {
    fn new(fe: &FrontEnd, fs_hz: f64, scale: f64) -> Self {
        let (gh, a1h, a2h) = butterworth(fe.highpass_hz, fs_hz, true);
        let (gl, a1l, a2l) = butterworth(fe.lowpass_hz, fs_hz, false);
        let gl = gl * fe.gain * scale;
        Self { hp: [gh as f32, a1h as f32, a2h as f32], lp: [gl as f32, a1l as f32, a2l as f32], ..Self::default() }
    }

    #[inline(always)]
    fn step(&mut self, x: [f32; 4]) -> [f32; 4] {
        let [gh, a1h, a2h] = self.hp;
        let [gl, a1l, a2l] = self.lp;
        let (mut h, mut y) = ([0.0f32; 4], [0.0f32; 4]);
        for l in 0..4 {
            let fh = gh * ((x[l] + self.x2[l]) - 2.0 * self.x1[l]) - a2h * self.h2[l];
            h[l] = fh - a1h * self.h1[l];
            let fl = gl * ((h[l] + self.h2[l]) + 2.0 * self.h1[l]) - a2l * self.y2[l];
            y[l] = fl - a1l * self.y1[l];
        }
        (self.x2, self.x1, self.h2, self.h1, self.y2, self.y1) = (self.x1, x, self.h1, h, self.y1, y);
        y
    }

    /// Zeroes state below 1e-30 (Pa or counts, far under one count). Without noise a ping's
    /// ringing decays into subnormal floats, where a recursive filter can sit in a limit cycle
    /// forever and every operation costs about a hundred times more.
    fn flush_tiny(&mut self) {
        for v in [&mut self.x1, &mut self.x2, &mut self.h1, &mut self.h2, &mut self.y1, &mut self.y2] {
            for l in v.iter_mut() {
                if l.abs() < 1e-30 {
                    *l = 0.0;
                }
            }
        }
    }
}

/// Four approximately normal deviates from 128 random bits: each the sum of four uniform bytes
/// (Irwin-Hall, as [`FastRng::normal4_f32`] but from 32 bits rather than 64), centred and scaled
/// to unit variance: a byte has variance `(256^2 - 1) / 12`, four `(256^2 - 1) / 3`. Half the
/// generator calls of `normal4_f32`, which is most of the synthesis cost; the values are on a
/// grid of 0.0068 sigma with tails at +-3.45 sigma, which the front end smooths into a Gaussian.
#[inline(always)]
fn normal4(rng: &mut FastRng) -> [f32; 4] {
    const MEAN: i32 = 510;
    const SCALE: f32 = 0.006_765_9; // sqrt(3 / (256^2 - 1))
    const BYTES: u64 = 0x00FF_00FF_00FF_00FF;
    const HALVES: u64 = 0x0000_FFFF_0000_FFFF;
    let w = [rng.next_u64(), rng.next_u64()];
    // Adjacent bytes summed into 16-bit lanes, then adjacent lanes into 32-bit sums (0..=1020).
    let mut quads = [0u64; 2];
    for k in 0..2 {
        let pairs = (w[k] & BYTES) + ((w[k] >> 8) & BYTES);
        quads[k] = (pairs & HALVES) + ((pairs >> 16) & HALVES);
    }
    let sums = [quads[0] as u32, (quads[0] >> 32) as u32, quads[1] as u32, (quads[1] >> 32) as u32];
    let mut z = [0.0f32; 4];
    for l in 0..4 {
        z[l] = (sums[l] as i32 - MEAN) as f32 * SCALE;
    }
    z
}

/// `x + sigma z`, lane by lane (written out: `[T; 4]::map` is not always inlined).
#[inline(always)]
fn add_noise(x: [f32; 4], z: [f32; 4], sigma: f32) -> [f32; 4] {
    [x[0] + z[0] * sigma, x[1] + z[1] * sigma, x[2] + z[2] * sigma, x[3] + z[3] * sigma]
}

/// int16 full scale.
const FULL_SCALE: f32 = 32767.0;

/// Rounds counts to int16 (to nearest, ties to even), saturating at +-32767; returns it and
/// whether it clipped. Adding `1.5 * 2^23` leaves the rounded integer in the low mantissa bits:
/// no float-to-int conversion, so loops of it vectorise.
#[inline(always)]
fn quantise(y: f32) -> (i16, u32) {
    const MAGIC: f32 = 12_582_912.0;
    let c = y.clamp(-FULL_SCALE, FULL_SCALE);
    let q = (c + MAGIC).to_bits().wrapping_sub(MAGIC.to_bits()) as i16;
    (q, (y.abs() >= FULL_SCALE + 0.5) as u32)
}

/// [`quantise`] on four lanes, counting clips in the first `lanes`.
#[inline(always)]
fn quantise4(y: [f32; 4], lanes: usize) -> ([i16; 4], u32) {
    let mut q = [0i16; 4];
    let mut clipped = 0u32;
    for l in 0..4 {
        let (v, c) = quantise(y[l]);
        q[l] = v;
        clipped += if l < lanes { c } else { 0 };
    }
    (q, clipped)
}

/// The front end over one lane group's frames, in place (Pa in, counts out), flushing its state
/// every [`FLUSH_EVERY`] frames.
#[inline(always)]
fn run_front_end<'a>(filter: &mut FrontEnd4, frames: impl Iterator<Item = &'a mut [f32; 4]>) {
    let mut f = *filter;
    for (i, x) in frames.enumerate() {
        *x = f.step(*x);
        if i % FLUSH_EVERY == FLUSH_EVERY - 1 {
            f.flush_tiny();
        }
    }
    f.flush_tiny();
    *filter = f;
}

/// Frames between flushes of the front end's tiny state.
const FLUSH_EVERY: usize = 256;

/// int16 samples from counts with no padding lanes, zeroing the buffer; as a flat loop it
/// vectorises. Returns the samples clipped.
fn quantise_flat(counts: &mut [f32], out: &mut [i16]) -> u32 {
    let mut clipped = 0;
    for (y, o) in counts.iter_mut().zip(out.iter_mut()) {
        let (q, c) = quantise(std::mem::take(y));
        *o = q;
        clipped += c;
    }
    clipped
}

/// int16 frames of `M <= 4` channels from one lane group's counts, zeroing the buffer.
/// Returns the samples clipped.
fn quantise_block<const M: usize>(counts: &mut [[f32; 4]], out: &mut [i16]) -> u32 {
    let mut clipped = 0;
    for (y, o) in counts.iter_mut().zip(out.chunks_exact_mut(M)) {
        let (q, c) = quantise4(std::mem::take(y), M);
        o.copy_from_slice(&q[..M]);
        clipped += c;
    }
    clipped
}

/// The simulated hydrophone array, front end and DAQ, producing consecutive blocks.
#[derive(Clone, Debug)]
pub struct HydrophoneSim {
    params: HydrophoneParams,
    /// Element positions, body frame, m.
    elements: Vec<[f64; 3]>,
    /// Lane groups of four channels (the last padded).
    groups: usize,
    samples_per_block: usize,
    /// Index of the next block's first sample; sample `n` is at `n / fs` s.
    next_sample: u64,
    seq: u64,
    /// Samples per channel skipped since the last block delivered.
    pending_gap: u64,
    rng: FastRng,
    /// Per lane group: the front end, its output in counts.
    filters: Vec<FrontEnd4>,
    /// The block's pings at the hydrophones, Pa, frame `n`, group `g` at `n * groups + g`; zero
    /// between blocks.
    input: Vec<[f32; 4]>,
    /// The last block's input pressure, interleaved like the output, when tapped.
    tap: Option<Vec<f32>>,
    noise_gain: f64,
    /// The noise level before the gain, Pa (kept when there is no pinger).
    sigma_pa: f64,
    clipped: u64,
}

/// A source of sound: the pinger or its surface image.
#[derive(Clone, Copy, Debug)]
struct Path {
    source_m: [f64; 3],
    /// `p0` times the reflection coefficient, Pa at 1 m.
    amplitude_pa_m: f64,
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

impl HydrophoneSim {
    /// A simulator of `params` for elements at `elements_body_m` (body frame: x forward, y port,
    /// z up), noise from `seed`.
    pub fn new(params: HydrophoneParams, elements_body_m: &[[f64; 3]], seed: u64) -> Result<Self, HydrophoneError> {
        params.validate("hydrophones").map_err(HydrophoneError::Params)?;
        let m = elements_body_m.len();
        if !(1..=MAX_ELEMENTS).contains(&m) {
            return Err(HydrophoneError::Elements(format!("{m} elements, allowed 1..={MAX_ELEMENTS}")));
        }
        for (i, e) in elements_body_m.iter().enumerate() {
            if !e.iter().all(|v| v.is_finite() && v.abs() <= 100.0) {
                return Err(HydrophoneError::Elements(format!("element {i}: {e:?} is not finite or beyond 100 m")));
            }
        }
        let fs = params.sample_rate_hz;
        let samples_per_block = (fs * params.block_s).round() as usize;
        let groups = m.div_ceil(4);
        let fe = &params.front_end;
        let counts_per_pa = FULL_SCALE as f64 / params.full_scale_pa as f64;
        let filter = FrontEnd4::new(fe, fs, counts_per_pa);
        Ok(Self {
            sigma_pa: params.noise_sigma_pa(NO_PINGER_RANGE_M),
            params,
            elements: elements_body_m.to_vec(),
            groups,
            samples_per_block,
            next_sample: 0,
            seq: 0,
            pending_gap: 0,
            rng: FastRng::stream(seed, 0x4859_4452), // "HYDR"
            filters: vec![filter; groups],
            input: vec![[0.0; 4]; samples_per_block * groups],
            tap: None,
            noise_gain: 1.0,
            clipped: 0,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &HydrophoneParams {
        &self.params
    }

    /// Channels (one per element).
    pub fn channels(&self) -> usize {
        self.elements.len()
    }

    /// Samples per channel in every block.
    pub fn samples_per_block(&self) -> usize {
        self.samples_per_block
    }

    /// A block's duration, `samples_per_block / fs`, s.
    pub fn block_duration_s(&self) -> f64 {
        self.samples_per_block as f64 / self.params.sample_rate_hz
    }

    /// Time of the next block's first sample, s (blocks start at 0 and follow without gaps).
    pub fn block_start_s(&self) -> f64 {
        self.next_sample as f64 / self.params.sample_rate_hz
    }

    /// Samples clipped at full scale so far (all channels).
    pub fn clipped_samples(&self) -> u64 {
        self.clipped
    }

    /// The white-noise standard deviation at the hydrophones in the last block, gain included, Pa.
    pub fn noise_sigma_pa(&self) -> f64 {
        self.sigma_pa * self.noise_gain
    }

    /// Fault hook, a noise burst: multiplies the ambient noise's standard deviation by `gain`
    /// from the next block on (1: normal). The noise sequence does not depend on it.
    pub fn set_noise_gain(&mut self, gain: f64) -> Result<(), HydrophoneError> {
        if !(gain.is_finite() && (0.0..=1e4).contains(&gain)) {
            return Err(HydrophoneError::Fault(format!("noise gain {gain} is outside 0..=1e4")));
        }
        self.noise_gain = gain;
        Ok(())
    }

    /// Keeps (or stops keeping) each block's input pressure before the front end, for tests and
    /// for measuring the true SNR.
    pub fn set_input_tap(&mut self, on: bool) {
        self.tap = on.then(Vec::new);
    }

    /// The last block's pressure at the hydrophones (signal plus noise, before the front end),
    /// Pa, interleaved like the output; empty unless [`Self::set_input_tap`] is on.
    pub fn input_tap(&self) -> &[f32] {
        self.tap.as_deref().unwrap_or(&[])
    }

    /// Fault hook, a dropout: the next block is lost. Time advances, nothing is produced, the
    /// block counter moves on, and the next delivered block reports the loss in `gap_samples`.
    /// The front end keeps its state (the analog board ran on). Returns the samples skipped
    /// per channel.
    pub fn skip_block(&mut self) -> u32 {
        self.next_sample += self.samples_per_block as u64;
        self.pending_gap += self.samples_per_block as u64;
        self.seq += 1;
        self.samples_per_block as u32
    }

    /// The next block, with `body` the body state at the block's first sample
    /// ([`Self::block_start_s`]); see [`Self::next_block_at`].
    pub fn next_block(
        &mut self,
        pinger: Option<&PingerSource>,
        body: &BodyState,
        out: &mut Vec<i16>,
    ) -> Result<HydrophoneBlockMeta, HydrophoneError> {
        let t0 = self.block_start_s();
        self.next_block_at(pinger, body, t0, out)
    }

    /// The next block of `samples_per_block` samples per channel from [`Self::block_start_s`]
    /// into `out` (interleaved int16, resized), with the body at `body.advanced(t - body_time_s)`
    /// at each instant `t` (so `body` may be the state at the block's end). `None`: no pinger,
    /// noise only.
    pub fn next_block_at(
        &mut self,
        pinger: Option<&PingerSource>,
        body: &BodyState,
        body_time_s: f64,
        out: &mut Vec<i16>,
    ) -> Result<HydrophoneBlockMeta, HydrophoneError> {
        let fs = self.params.sample_rate_hz;
        if let Some(p) = pinger {
            p.validate(fs).map_err(HydrophoneError::Pinger)?;
        }
        check_body(body, body_time_s)?;
        let (n0, n) = (self.next_sample, self.samples_per_block);
        let t0 = n0 as f64 / fs;

        if let Some(p) = pinger {
            let centre = self.array_centre_world(body, t0 - body_time_s);
            self.sigma_pa = self.params.noise_sigma_pa(distance(p.position_m, centre));
        } else if let NoiseLevel::Absolute { sigma_pa } = self.params.noise {
            self.sigma_pa = sigma_pa;
        }
        // The pings into the (all-zero) input buffer; the synthesis loop below adds the noise,
        // runs the front end, and leaves the buffer zero again for the next block.
        if let Some(p) = pinger {
            let p0 = self.params.source_pa_at_1m();
            let direct = Path { source_m: p.position_m, amplitude_pa_m: p0 };
            self.add_path(p, direct, body, body_time_s);
            if let Some(mp) = self.params.multipath {
                let [x, y, z] = p.position_m;
                self.add_path(p, Path { source_m: [x, y, -z], amplitude_pa_m: mp.reflection * p0 }, body, body_time_s);
            }
        }

        let m = self.elements.len();
        out.clear();
        out.resize(n * m, 0);
        let mut tap = self.tap.take();
        let clipped = self.synthesise((self.sigma_pa * self.noise_gain) as f32, out, tap.as_mut());
        self.tap = tap;
        self.clipped += clipped as u64;

        let meta = HydrophoneBlockMeta {
            stamp: Stamp::from_secs_f64(t0),
            seq: self.seq,
            sample_rate_hz: fs,
            channels: m as u16,
            samples_per_channel: n as u32,
            full_scale_pa: self.params.full_scale_pa,
            gap_samples: self.pending_gap.min(u32::MAX as u64) as u32,
        };
        self.next_sample += n as u64;
        self.seq += 1;
        self.pending_gap = 0;
        Ok(meta)
    }

    /// Noise, front end and quantiser over the block, in three passes that each compile to a
    /// tight loop: noise added to the pings, the front end per lane group, then int16 out (the
    /// input buffer left zero). Returns the samples clipped.
    fn synthesise(&mut self, sigma: f32, out: &mut [i16], tap: Option<&mut Vec<f32>>) -> u32 {
        let mut rng = self.rng.clone();
        for frame in &mut self.input {
            *frame = add_noise(*frame, normal4(&mut rng), sigma);
        }
        self.rng = rng;
        let m = self.elements.len();
        if let Some(t) = tap {
            t.clear();
            t.extend(self.input.chunks_exact(self.groups).flat_map(|f| f.as_flattened()[..m].iter().copied()));
        }
        if self.groups == 1 {
            run_front_end(&mut self.filters[0], self.input.iter_mut());
        } else {
            for (g, filter) in self.filters.iter_mut().enumerate() {
                run_front_end(filter, self.input.iter_mut().skip(g).step_by(self.groups));
            }
        }
        match m {
            1 => quantise_block::<1>(&mut self.input, out),
            2 => quantise_block::<2>(&mut self.input, out),
            3 => quantise_block::<3>(&mut self.input, out),
            4 => quantise_flat(self.input.as_flattened_mut(), out),
            _ => {
                let mut clipped = 0;
                for (frame, o) in self.input.chunks_exact_mut(self.groups).zip(out.chunks_exact_mut(m)) {
                    for (g, y) in frame.iter_mut().enumerate() {
                        let lanes = (m - 4 * g).min(4);
                        let (q, c) = quantise4(std::mem::take(y), lanes);
                        o[4 * g..4 * g + lanes].copy_from_slice(&q[..lanes]);
                        clipped += c;
                    }
                }
                clipped
            }
        }
    }

    /// The mean of the element positions in the world, `dt` s after the body state.
    fn array_centre_world(&self, body: &BodyState, dt: f64) -> [f64; 3] {
        let iso = body.advanced(dt).world_from_body();
        let mut c = [0.0; 3];
        for e in &self.elements {
            let w = iso.apply(*e);
            for k in 0..3 {
                c[k] += w[k] / self.elements.len() as f64;
            }
        }
        c
    }

    /// Adds the pings of `path` that reach each element during this block to the input.
    fn add_path(&mut self, pinger: &PingerSource, path: Path, body: &BodyState, body_time_s: f64) {
        let prm = &self.params;
        let (fs, c, len, period) = (prm.sample_rate_hz, prm.sound_speed_m_s, prm.ping_length_s, prm.ping_period_s);
        let rise = prm.ping_rise_s;
        let (n0, n) = (self.next_sample, self.samples_per_block as u64);
        let (t0, t1) = (n0 as f64 / fs, (n0 + n) as f64 / fs);
        let omega = TAU * pinger.frequency_hz;
        for (m, e) in self.elements.iter().enumerate() {
            let range_at = |t: f64| distance(path.source_m, body.advanced(t - body_time_s).world_from_body().apply(*e));
            // Pings emitted in [t0 - L - r_max / c, t1] can be heard in the block; r_max bounds
            // the range over it with a metre to spare for rotation about the array.
            let (r0, r1) = (range_at(t0), range_at(t1));
            let r_max = r0.max(r1) + 1.0;
            let k_lo = ((t0 - len - r_max / c - pinger.first_ping_s) / period).ceil().max(0.0);
            let k_hi = ((t1 - pinger.first_ping_s) / period).floor();
            let mut k = k_lo;
            while k <= k_hi {
                let t_e = pinger.first_ping_s + k * period;
                k += 1.0;
                // Arrival of the ping's start and end: t = t_e + r(t) / c by fixed-point
                // iteration (contraction v / c ~ 1e-3, so three steps are exact).
                let arrival = |t_emit: f64| {
                    let mut r = r0;
                    for _ in 0..3 {
                        r = range_at(t_emit + r / c);
                    }
                    (t_emit + r / c, r)
                };
                let (t_a, r_a) = arrival(t_e);
                let (t_b, r_b) = arrival(t_e + len);
                let s_lo = ((t_a * fs).floor() as i64 - 1).max(n0 as i64);
                let s_hi = ((t_b * fs).ceil() as i64 + 2).min((n0 + n) as i64);
                if s_lo >= s_hi {
                    continue;
                }
                let slope = (r_b - r_a) / (t_b - t_a);
                for s in s_lo..s_hi {
                    let t = s as f64 / fs;
                    let r = r_a + slope * (t - t_a);
                    let tau = t - t_e - r / c;
                    if !(0.0..=len).contains(&tau) {
                        continue;
                    }
                    let edge = tau.min(len - tau);
                    let w = if edge < rise { 0.5 * (1.0 - (PI * edge / rise).cos()) } else { 1.0 };
                    let x = path.amplitude_pa_m / r * w * (omega * tau).sin();
                    let i = (s as u64 - n0) as usize * self.groups + m / 4;
                    self.input[i][m % 4] += x as f32;
                }
            }
        }
    }
}

/// `Err` unless the body state and its time are finite.
fn check_body(body: &BodyState, body_time_s: f64) -> Result<(), HydrophoneError> {
    let p = &body.pose;
    let values = [p.x, p.y, p.z, p.roll, p.pitch, p.yaw, body.velocity[0], body.velocity[1], body.yaw_rate];
    if values.iter().chain(body.attitude_rate.iter()).all(|v| v.is_finite()) && body_time_s.is_finite() {
        Ok(())
    } else {
        Err(HydrophoneError::Body(format!("{body:?} at {body_time_s} s is not finite")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Steady-state gain of the front end for a sine at `f`: run 40 ms and demodulate the last
    /// 20 ms (Hann window).
    fn chain_gain(fe: &FrontEnd, fs: f64, f: f64) -> f64 {
        let mut filter = FrontEnd4::new(fe, fs, 1.0);
        let n = (0.04 * fs) as usize;
        let (mut re, mut im, mut wsum) = (0.0, 0.0, 0.0);
        for i in 0..n {
            let t = i as f64 / fs;
            let x = (TAU * f * t).sin() as f32;
            let y = filter.step([x, x, x, x])[2] as f64;
            if i >= n / 2 {
                let w = 0.5 - 0.5 * (TAU * (i - n / 2) as f64 / (n / 2) as f64).cos();
                re += w * y * (TAU * f * t).cos();
                im += w * y * (TAU * f * t).sin();
                wsum += w;
            }
        }
        2.0 * (re * re + im * im).sqrt() / wsum
    }

    #[test]
    fn biquads_follow_the_prewarped_butterworth() {
        let fe = FrontEnd::default();
        for fs in [250e3, 1e6] {
            for f in [5e3, 10e3, 30e3, 50e3, 80e3] {
                // Independent of `magnitude`: the analog Butterworth at the warped frequency.
                let w = |fc: f64| (PI * f / fs).tan() / (PI * fc / fs).tan();
                let (h, l) = (w(10e3), w(50e3));
                let want = 2.0 * (h.powi(4) / (1.0 + h.powi(4))).sqrt() / (1.0 + l.powi(4)).sqrt();
                let got = chain_gain(&fe, fs, f);
                assert!((got / want - 1.0).abs() < 2e-3, "fs {fs} f {f}: {got} vs {want}");
                assert!((fe.magnitude(f, fs) / want - 1.0).abs() < 1e-12);
            }
        }
        // At the corners a Butterworth section is -3 dB (x2 gain: sqrt 2 at 10 kHz, less the LP).
        let at_hp = FrontEnd::default().magnitude(10e3, 1e6);
        assert!((at_hp - 2.0 / SQRT_2).abs() < 0.01, "{at_hp}");
    }

    #[test]
    fn ringing_ends_in_zeros_not_subnormals() {
        for fs in [150e3, 1e6] {
            let mut f = FrontEnd4::new(&FrontEnd::default(), fs, 32.767);
            let mut frames = vec![[0.0f32; 4]; 20_000];
            frames[0] = [300.0, -300.0, 1.0, 1e-20];
            run_front_end(&mut f, frames.iter_mut());
            assert!(frames[1..50].iter().any(|y| y[0] != 0.0), "the impulse rings");
            let state = [f.x1, f.x2, f.h1, f.h2, f.y1, f.y2];
            assert!(state.iter().flatten().all(|&v| v == 0.0), "fs {fs}: state left {state:?}");
            assert!(frames[10_000..].iter().flatten().all(|&v| v == 0.0 || v.is_normal()));
        }
    }

    #[test]
    fn defaults_are_valid_and_bad_values_name_their_field() {
        HydrophoneParams::default().validate("h").unwrap();
        type Spoil = fn(&mut HydrophoneParams);
        let cases: [(Spoil, &str); 8] = [
            (|p| p.sample_rate_hz = 100e3, "h.sample_rate_hz"),
            (|p| p.block_s = f64::NAN, "h.block_s"),
            (|p| p.ping_rise_s = 0.003, "h.ping_rise_s"),
            (|p| p.ping_period_s = 0.005, "h.ping_period_s"),
            (|p| p.front_end.lowpass_hz = 130e3, "h.front_end.lowpass_hz"),
            (|p| p.front_end.highpass_hz = 60e3, "h.front_end.highpass_hz"),
            (|p| p.multipath = Some(Multipath { reflection: -1.5 }), "h.multipath.reflection"),
            (|p| p.noise = NoiseLevel::Snr { snr_db: 0.0, reference_range_m: Some(-1.0) }, "h.noise.reference_range_m"),
        ];
        for (spoil, field) in cases {
            let mut p = HydrophoneParams::default();
            spoil(&mut p);
            let e = p.validate("h").unwrap_err();
            assert!(e.starts_with(&format!("{field}:")), "{e}");
        }
    }

    #[test]
    fn params_read_from_toml_with_defaults_and_refuse_unknown_keys() {
        let p: HydrophoneParams = toml::from_str(
            "sample_rate_hz = 1e6\nnoise = { kind = \"snr\", snr_db = -5.0 }\nmultipath = { reflection = -0.9 }\n\
             [front_end]\nlowpass_hz = 45e3\n",
        )
        .unwrap();
        assert_eq!(p.sample_rate_hz, 1e6);
        assert_eq!(p.noise, NoiseLevel::Snr { snr_db: -5.0, reference_range_m: None });
        assert_eq!(p.multipath, Some(Multipath { reflection: -0.9 }));
        assert_eq!(p.front_end, FrontEnd { lowpass_hz: 45e3, ..FrontEnd::default() });
        assert_eq!(p.block_s, HydrophoneParams::default().block_s);
        let a: HydrophoneParams = toml::from_str("noise = { kind = \"absolute\", sigma_pa = 0.5 }").unwrap();
        assert_eq!(a.noise, NoiseLevel::Absolute { sigma_pa: 0.5 });
        for bad in [
            "sample_rate = 1e6",
            "noise = { kind = \"absolute\", sigma = 0.5 }",
            "noise = { kind = \"loud\" }",
            "[front_end]\ngain_db = 6\n",
            "multipath = {}",
        ] {
            assert!(toml::from_str::<HydrophoneParams>(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn quantiser_rounds_and_saturates() {
        let (q, c) = quantise4([1.4, -1.6, 2.5, 32767.4], 4);
        assert_eq!((q, c), ([1, -2, 2, 32767], 0));
        let (q, c) = quantise4([40000.0, -1e9, -32767.6, 1e9], 3);
        assert_eq!((q, c), ([32767, -32767, -32767, 32767], 3), "the fourth lane is padding, not counted");
    }
}
