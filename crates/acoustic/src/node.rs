//! The acoustic nodes: [`BearingNode`] (`sensors/hydrophones` and the navigation in,
//! `acoustic/bearing` out, one message per ping) and [`PingerNode`] (`acoustic/bearing` in,
//! `acoustic/pinger` out after each bearing fused).

use crate::beam::Beamformer;
use crate::detect::{DetectorParams, Ping, PingDetector};
use crate::fusion::{BearingObs, FusionError, FusionParams, ParticleFilter, gauss_newton};
use robotx_bus::{BusError, Context, Input, Node, NodeError, Output, Setup, SliceInput, Trigger};
use robotx_calib::HydrophoneArrayCalib;
use robotx_msgs::{Bearing, FixedVec, PingerEstimate, PingerParticles, Point2, Pose2, Stamp, topic, wrap_pi};
use robotx_nav::{NavPorts, NavSource};

/// What the bearing node needs besides the array.
#[derive(Clone, Debug, PartialEq)]
pub struct BearingParams {
    /// Ping detection.
    pub detector: DetectorParams,
    /// Speed of sound, m/s (sea water about 1534, fresh about 1482; the task's water; range
    /// [`crate::AcousticConfig::SOUND_SPEED_M_S`]).
    pub sound_speed_m_s: f64,
    /// The heading's 1-sigma error, rad: an ENU bearing's sigma is the beam's and this, in
    /// quadrature (in degrees, range [`crate::AcousticConfig::HEADING_SIGMA_DEG`]).
    pub heading_sigma_rad: f64,
}

impl Default for BearingParams {
    /// Sea water, and a V102-class GPS compass (0.3 deg).
    fn default() -> Self {
        Self { detector: DetectorParams::default(), sound_speed_m_s: 1534.0, heading_sigma_rad: 0.3f64.to_radians() }
    }
}

/// Pings to bearings: the matched filter and CFAR on the stream, delay-and-sum on each ping,
/// the heading at the ping's time to make the bearing ENU.
pub struct BearingNode {
    params: BearingParams,
    beam: Beamformer,
    channels: usize,
    detector: Option<PingDetector>,
    nav: NavSource,
    pings: Vec<Ping>,
    ports: Option<(SliceInput<topic::Hydrophones>, NavPorts, Output<topic::Bearing>)>,
    counts: BearingCounts,
}

/// What the bearing node has done, for its log and the tests.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BearingCounts {
    /// Blocks processed.
    pub blocks: u64,
    /// Blocks dropped: the wrong channel count, a bad sample rate or scale.
    pub bad_blocks: u64,
    /// Pings detected.
    pub pings: u64,
    /// Bearings published.
    pub bearings: u64,
    /// Pings without a bearing: no pose at the ping's time, or no direction.
    pub unplaced: u64,
}

impl BearingNode {
    /// A node for the array `array`.
    pub fn new(array: &HydrophoneArrayCalib, params: BearingParams) -> Result<Self, String> {
        let beam = Beamformer::new(&array.elements_m, params.sound_speed_m_s)?;
        Ok(Self {
            params,
            beam,
            channels: array.elements_m.len(),
            detector: None,
            nav: NavSource::new(),
            pings: Vec::new(),
            ports: None,
            counts: BearingCounts::default(),
        })
    }

    /// What it has done so far.
    pub fn counts(&self) -> BearingCounts {
        self.counts
    }
}

impl Node for BearingNode {
    fn name(&self) -> &str {
        "acoustic_bearing"
    }

    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        self.ports = Some((
            s.subscribe_slice::<topic::Hydrophones>(Trigger::Wake)?,
            NavPorts::setup(s)?,
            s.publish::<topic::Bearing>()?,
        ));
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let Some((blocks, nav, out)) = self.ports else { return Err("acoustic bearing node not set up".into()) };
        nav.read(ctx, &mut self.nav);
        let (params, channels, detector, pings, counts) =
            (&self.params, self.channels, &mut self.detector, &mut self.pings, &mut self.counts);
        ctx.read_slice(&blocks, |meta, samples| {
            let fs = meta.sample_rate_hz;
            let n = meta.samples_per_channel as usize * meta.channels as usize;
            // The detector is made for the stream's rate, and made again if it changes.
            if meta.channels as usize != channels || samples.len() < n || n == 0 {
                counts.bad_blocks += 1;
                return;
            }
            if detector.as_ref().map(|d| d.sample_rate_hz()) != Some(fs) {
                match PingDetector::new(params.detector.clone(), fs, channels) {
                    Ok(d) => *detector = Some(d),
                    Err(e) => {
                        tracing::warn!(error = %e, "hydrophone block dropped");
                        counts.bad_blocks += 1;
                        return;
                    }
                }
            }
            let Some(det) = detector.as_mut() else { return };
            let scale = meta.full_scale_pa as f64 / 32767.0;
            match det.process(&samples[..n], scale, meta.stamp.secs_f64(), meta.gap_samples, pings) {
                Ok(()) => counts.blocks += 1,
                Err(e) => {
                    tracing::warn!(error = %e, "hydrophone block dropped");
                    counts.bad_blocks += 1;
                }
            }
        });
        for ping in self.pings.drain(..) {
            self.counts.pings += 1;
            let stamp = Stamp::from_secs_f64(ping.time_s);
            let (Some(pose), Some(d)) = (self.nav.pose().map(|p| p.at(stamp)), self.beam.direction(&ping)) else {
                self.counts.unplaced += 1;
                continue;
            };
            let msg = Bearing {
                stamp,
                azimuth: wrap_pi(pose.yaw + d.azimuth),
                azimuth_body: d.azimuth,
                elevation: d.elevation,
                sigma: d.sigma.hypot(self.params.heading_sigma_rad) as f32,
                quality: d.quality as f32,
                snr_db: ping.snr_db as f32,
                frequency_hz: ping.frequency_hz as f32,
                vehicle: Pose2 { x: pose.x, y: pose.y, yaw: pose.yaw },
            };
            ctx.publish(&out, &msg);
            self.counts.bearings += 1;
        }
        Ok(())
    }
}

/// The pinger's position from the bearings: the particle filter, with the Gauss-Newton fix
/// over the same bearings as the cross-check. Bearings under `min_quality` (a mirror the ping
/// could not resolve, too little SNR) are counted and left out.
pub struct PingerNode {
    filter: ParticleFilter,
    min_quality: f32,
    obs: Vec<BearingObs>,
    ports: Option<(Input<topic::Bearing>, Output<topic::Pinger>, Output<topic::PingerParticles>)>,
    counts: PingerCounts,
}

/// What the pinger node has done.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PingerCounts {
    /// Bearings fused.
    pub fused: u64,
    /// Bearings left out for their quality.
    pub low_quality: u64,
    /// Bearings the filter refused (not finite, the first missing the boundary).
    pub refused: u64,
}

impl PingerNode {
    /// A node fusing with `params` inside the task's `boundary` (ENU m); bearings of quality
    /// under `min_quality` are left out.
    pub fn new(params: FusionParams, boundary: &[[f64; 2]], min_quality: f32) -> Result<Self, FusionError> {
        Ok(Self {
            filter: ParticleFilter::new(params, boundary)?,
            min_quality,
            obs: Vec::new(),
            ports: None,
            counts: PingerCounts::default(),
        })
    }

    /// What it has done so far.
    pub fn counts(&self) -> PingerCounts {
        self.counts
    }
}

impl Node for PingerNode {
    fn name(&self) -> &str {
        "acoustic_pinger"
    }

    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        self.ports = Some((
            s.subscribe::<topic::Bearing>(Trigger::Wake)?,
            s.publish::<topic::Pinger>()?,
            s.publish::<topic::PingerParticles>()?,
        ));
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let Some((bearings, out, cloud)) = self.ports else { return Err("acoustic pinger node not set up".into()) };
        let mut batch = Vec::new();
        ctx.read(&bearings, |b| batch.push(*b));
        let mut last = None;
        for b in batch {
            if b.quality < self.min_quality || !b.quality.is_finite() {
                self.counts.low_quality += 1;
                continue;
            }
            let obs = BearingObs { observer: [b.vehicle.x, b.vehicle.y], azimuth: b.azimuth, sigma: b.sigma as f64 };
            match self.filter.update(&obs) {
                Ok(_) => {
                    self.counts.fused += 1;
                    self.obs.push(obs);
                    last = Some(b.stamp);
                }
                Err(e) => {
                    tracing::debug!(error = %e, "bearing not fused");
                    self.counts.refused += 1;
                }
            }
        }
        let (Some(stamp), Some(est)) = (last, self.filter.estimate()) else { return Ok(()) };
        let sigma_floor = self.filter.params().sigma_floor_rad;
        let cross = gauss_newton(&self.obs, sigma_floor).map_or(est.position, |g| g.position);
        ctx.publish(
            &out,
            &PingerEstimate {
                stamp,
                position: Point2 { x: est.position[0], y: est.position[1] },
                covariance: est.covariance,
                n_eff: est.n_eff as f32,
                bearings: est.bearings,
                converged: est.converged,
                cross_check: Point2 { x: cross[0], y: cross[1] },
            },
        );
        let (x, y, w) = self.filter.particles();
        ctx.publish(&cloud, &PingerParticles { stamp, total: x.len() as u32, particles: systematic_draw(x, y, w) });
        Ok(())
    }
}

/// [`PingerParticles::DRAW`] particles drawn by weight with one evenly spaced comb (systematic
/// resampling, offset half a step): the k-th pick is the particle whose cumulative weight
/// first passes `(k + 0.5) / DRAW` of the total. No random numbers, so a run repeats bit for
/// bit. Weights that are not finite or sum to zero give every particle the same weight.
pub fn systematic_draw(x: &[f64], y: &[f64], w: &[f64]) -> FixedVec<Point2, { PingerParticles::DRAW }> {
    let mut out = FixedVec::new();
    let n = x.len().min(y.len()).min(w.len());
    if n == 0 {
        return out;
    }
    let total: f64 = w[..n].iter().filter(|v| v.is_finite() && **v > 0.0).sum();
    let weight = |i: usize| if total > 0.0 { if w[i].is_finite() { w[i].max(0.0) } else { 0.0 } } else { 1.0 };
    let sum = if total > 0.0 { total } else { n as f64 };
    let step = sum / PingerParticles::DRAW as f64;
    let (mut i, mut acc) = (0, weight(0));
    for k in 0..PingerParticles::DRAW {
        let target = (k as f64 + 0.5) * step;
        while acc < target && i + 1 < n {
            i += 1;
            acc += weight(i);
        }
        // Capacity is DRAW: the push cannot fail.
        let _ = out.push(Point2 { x: x[i], y: y[i] });
    }
    out
}
