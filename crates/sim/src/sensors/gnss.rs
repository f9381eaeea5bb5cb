//! The simulated GPS compass (a Hemisphere Vector V102-class unit: GPS position plus a
//! two-antenna heading): fixes and headings at 10-20 Hz, delivered `latency_s` after the instant
//! they describe, stamped with that instant (as the driver stamps receiver time).
//!
//! Errors per axis are a first-order Gauss-Markov process (the slowly wandering error of real
//! GPS, time constant `correlation_s`) plus white noise: `e[k+1] = a e[k] + sqrt(1 - a^2) s_c w`,
//! `a = exp(-dt / tau)`, with `s_c = 0.8 s` and a white part `0.6 s`, so the total is `s`.

use crate::sensors::faults::SensorCondition;
use crate::sensors::noise::FastRng;
use robotx_msgs::{FixQuality, GeoOrigin, GpsFix, Heading, Stamp, wrap_pi};
use serde::Deserialize;
use std::collections::VecDeque;

/// Parameters of the GPS compass.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GnssParams {
    /// Fix rate, Hz.
    pub rate_hz: f64,
    /// Horizontal position error, 1 sigma per axis, m.
    pub sigma_m: f64,
    /// Time constant of the wandering part of the position error, s.
    pub correlation_s: f64,
    /// Speed error, 1 sigma, m/s.
    pub velocity_sigma_m_s: f64,
    /// Delay from the instant described to delivery, s.
    pub latency_s: f64,
    /// Heading rate, Hz.
    pub heading_rate_hz: f64,
    /// Heading error, 1 sigma, degrees.
    pub heading_sigma_deg: f64,
    /// Yaw-rate error, 1 sigma, rad/s.
    pub yaw_rate_sigma: f64,
    /// Delay of headings, s.
    pub heading_latency_s: f64,
    /// Antenna height above the ellipsoid reported, m.
    pub altitude_m: f64,
}

impl Default for GnssParams {
    /// A V102-class unit: ~0.6 m, heading ~0.3 deg, 20 Hz, ~50 ms latency.
    fn default() -> Self {
        Self {
            rate_hz: 20.0,
            sigma_m: 0.6,
            correlation_s: 30.0,
            velocity_sigma_m_s: 0.05,
            latency_s: 0.05,
            heading_rate_hz: 20.0,
            heading_sigma_deg: 0.3,
            yaw_rate_sigma: 0.005,
            heading_latency_s: 0.05,
            altitude_m: 20.0,
        }
    }
}

impl GnssParams {
    /// Checks every value; `field` prefixes the names.
    pub fn validate(&self, field: &str) -> Result<(), String> {
        for (name, v, lo, hi) in [
            ("rate_hz", self.rate_hz, 0.1, 100.0),
            ("sigma_m", self.sigma_m, 0.0, 100.0),
            ("correlation_s", self.correlation_s, 0.01, 3600.0),
            ("velocity_sigma_m_s", self.velocity_sigma_m_s, 0.0, 10.0),
            ("latency_s", self.latency_s, 0.0, 2.0),
            ("heading_rate_hz", self.heading_rate_hz, 0.1, 100.0),
            ("heading_sigma_deg", self.heading_sigma_deg, 0.0, 30.0),
            ("yaw_rate_sigma", self.yaw_rate_sigma, 0.0, 1.0),
            ("heading_latency_s", self.heading_latency_s, 0.0, 2.0),
            ("altitude_m", self.altitude_m, -500.0, 10_000.0),
        ] {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return Err(format!("{field}.{name}: {v} is outside {lo}..={hi}"));
            }
        }
        Ok(())
    }
}

/// A wandering error plus white noise, per axis.
#[derive(Clone, Debug)]
struct ErrorProcess {
    state: f64,
}

impl ErrorProcess {
    fn step(&mut self, rng: &mut FastRng, sigma: f64, dt: f64, tau: f64) -> f64 {
        let a = (-dt / tau).exp();
        self.state = a * self.state + (1.0 - a * a).sqrt() * 0.8 * sigma * rng.normal();
        self.state + 0.6 * sigma * rng.normal()
    }
}

/// The truth the GPS compass measures at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GnssTruth {
    /// ENU position of the antenna, m.
    pub position_m: [f64; 2],
    /// ENU velocity, m/s.
    pub velocity_m_s: [f64; 2],
    /// ENU yaw, rad.
    pub yaw: f64,
    /// Yaw rate, rad/s.
    pub yaw_rate: f64,
}

/// The GPS compass model.
pub struct GnssSim {
    params: GnssParams,
    origin: GeoOrigin,
    rng: FastRng,
    err: [ErrorProcess; 2],
    heading_err: ErrorProcess,
    next_fix_s: f64,
    next_heading_s: f64,
    pending_fixes: VecDeque<(f64, GpsFix)>,
    pending_headings: VecDeque<(f64, Heading)>,
    last_fix: Option<GpsFix>,
    last_heading: Option<Heading>,
}

impl GnssSim {
    /// A GPS compass reporting geodetic positions about `origin`.
    pub fn new(params: GnssParams, origin: GeoOrigin, seed: u64) -> Result<Self, String> {
        params.validate("gnss")?;
        Ok(Self {
            params,
            origin,
            rng: FastRng::stream(seed, 0x6A55),
            err: [ErrorProcess { state: 0.0 }, ErrorProcess { state: 0.0 }],
            heading_err: ErrorProcess { state: 0.0 },
            next_fix_s: 0.0,
            next_heading_s: 0.0,
            pending_fixes: VecDeque::new(),
            pending_headings: VecDeque::new(),
            last_fix: None,
            last_heading: None,
        })
    }

    /// Samples at `t_s` what is due (fixes at `rate_hz`, headings at `heading_rate_hz`), for
    /// delivery after the latency. `gps` and `compass` are the two outputs' fault conditions.
    pub fn sample(&mut self, t_s: f64, truth: &GnssTruth, gps: &SensorCondition, compass: &SensorCondition) {
        let p = self.params;
        if t_s + 1e-9 >= self.next_fix_s {
            let dt = 1.0 / p.rate_hz;
            self.next_fix_s += dt * ((t_s - self.next_fix_s) / dt).floor().max(0.0) + dt;
            let sigma = p.sigma_m * gps.noise_gain;
            let ex = self.err[0].step(&mut self.rng, sigma, dt, p.correlation_s);
            let ey = self.err[1].step(&mut self.rng, sigma, dt, p.correlation_s);
            let e = truth.position_m[0] + ex + gps.offset_m[0];
            let n = truth.position_m[1] + ey + gps.offset_m[1];
            let (lat, lon) = self.origin.to_geodetic(e, n);
            let sv = p.velocity_sigma_m_s * gps.noise_gain;
            let vx = truth.velocity_m_s[0] + sv * self.rng.normal();
            let vy = truth.velocity_m_s[1] + sv * self.rng.normal();
            let fresh = GpsFix {
                stamp: Stamp::from_secs_f64(t_s),
                lat_deg: lat,
                lon_deg: lon,
                alt_m: p.altitude_m + 0.5 * sigma * self.rng.normal(),
                quality: FixQuality::Simulated,
                satellites: 12,
                hdop: 0.8,
                sigma_h_m: (sigma * std::f64::consts::SQRT_2) as f32,
                velocity_valid: true,
                sog_mps: vx.hypot(vy) as f32,
                cog_rad: vy.atan2(vx) as f32,
                receive_latency_s: p.latency_s as f32,
                stale: false,
                jump: false,
            };
            let fix = match (gps.frozen, self.last_fix) {
                (true, Some(last)) => GpsFix { stamp: fresh.stamp, stale: true, ..last },
                _ => fresh,
            };
            self.last_fix = Some(fix);
            if !gps.dropout {
                self.pending_fixes.push_back((t_s + p.latency_s, fix));
            }
        }
        if t_s + 1e-9 >= self.next_heading_s {
            let dt = 1.0 / p.heading_rate_hz;
            self.next_heading_s += dt * ((t_s - self.next_heading_s) / dt).floor().max(0.0) + dt;
            let sigma = p.heading_sigma_deg.to_radians() * compass.noise_gain;
            let e = self.heading_err.step(&mut self.rng, sigma, dt, p.correlation_s);
            let fresh = Heading {
                stamp: Stamp::from_secs_f64(t_s),
                yaw: wrap_pi(truth.yaw + e),
                yaw_rate: (truth.yaw_rate + p.yaw_rate_sigma * compass.noise_gain * self.rng.normal()) as f32,
                rate_valid: true,
                sigma: sigma as f32,
                receive_latency_s: p.heading_latency_s as f32,
                stale: false,
            };
            let h = match (compass.frozen, self.last_heading) {
                (true, Some(last)) => Heading { stamp: fresh.stamp, stale: true, ..last },
                _ => fresh,
            };
            self.last_heading = Some(h);
            if !compass.dropout {
                self.pending_headings.push_back((t_s + p.heading_latency_s, h));
            }
        }
    }

    /// The next fix whose latency has passed by `t_s`.
    pub fn pop_fix(&mut self, t_s: f64) -> Option<GpsFix> {
        if self.pending_fixes.front().is_some_and(|(due, _)| *due <= t_s + 1e-9) {
            return self.pending_fixes.pop_front().map(|(_, f)| f);
        }
        None
    }

    /// The next heading whose latency has passed by `t_s`.
    pub fn pop_heading(&mut self, t_s: f64) -> Option<Heading> {
        if self.pending_headings.front().is_some_and(|(due, _)| *due <= t_s + 1e-9) {
            return self.pending_headings.pop_front().map(|(_, h)| h);
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensors::faults::SensorCondition as C;

    fn origin() -> GeoOrigin {
        GeoOrigin { lat_deg: -33.724223, lon_deg: 150.679736, alt_m: 0.0 }
    }

    fn run(g: &mut GnssSim, seconds: f64, truth: &GnssTruth, gps: &C) -> (Vec<GpsFix>, Vec<Heading>) {
        let (mut f, mut h) = (Vec::new(), Vec::new());
        for k in 0..(seconds * 100.0) as usize {
            let t = k as f64 * 0.01;
            g.sample(t, truth, gps, &C::HEALTHY);
            while let Some(x) = g.pop_fix(t) {
                assert!(t - x.stamp.secs_f64() >= 0.05 - 1e-6, "delivered before its latency");
                f.push(x);
            }
            while let Some(x) = g.pop_heading(t) {
                h.push(x);
            }
        }
        (f, h)
    }

    #[test]
    fn errors_have_the_set_size_and_rate() {
        let mut g = GnssSim::new(GnssParams { correlation_s: 1.0, ..Default::default() }, origin(), 3).unwrap();
        let truth = GnssTruth { position_m: [10.0, -20.0], velocity_m_s: [1.0, 0.0], yaw: 3.1, yaw_rate: 0.0 };
        let (fixes, headings) = run(&mut g, 600.0, &truth, &C::HEALTHY);
        assert!((fixes.len() as f64 - 600.0 * 20.0).abs() < 3.0, "{} fixes", fixes.len());
        let o = origin();
        let (mut sx, mut sy) = (0.0, 0.0);
        for f in &fixes {
            let (e, n) = o.to_enu(f.lat_deg, f.lon_deg);
            sx += (e - 10.0).powi(2);
            sy += (n + 20.0).powi(2);
        }
        let (rx, ry) = ((sx / fixes.len() as f64).sqrt(), (sy / fixes.len() as f64).sqrt());
        assert!((rx - 0.6).abs() < 0.08 && (ry - 0.6).abs() < 0.08, "{rx} {ry}");
        // Headings wrap across +-pi and scatter 0.3 deg.
        let s: f64 = headings.iter().map(|h| wrap_pi(h.yaw - 3.1).powi(2)).sum::<f64>() / headings.len() as f64;
        assert!((s.sqrt().to_degrees() - 0.3).abs() < 0.05, "{}", s.sqrt().to_degrees());
    }

    #[test]
    fn faults_drop_freeze_and_jump() {
        let truth = GnssTruth { position_m: [0.0, 0.0], velocity_m_s: [0.0, 0.0], yaw: 0.0, yaw_rate: 0.0 };
        let mut g = GnssSim::new(GnssParams::default(), origin(), 1).unwrap();
        let dead = C { dropout: true, ..C::HEALTHY };
        assert!(run(&mut g, 2.0, &truth, &dead).0.is_empty());
        let mut g = GnssSim::new(GnssParams::default(), origin(), 1).unwrap();
        let frozen = C { frozen: true, ..C::HEALTHY };
        let (f, _) = run(&mut g, 2.0, &truth, &frozen);
        assert!(f.windows(2).all(|w| w[0].lat_deg == w[1].lat_deg && w[0].stamp < w[1].stamp));
        let mut g = GnssSim::new(GnssParams::default(), origin(), 1).unwrap();
        let jump = C { offset_m: [25.0, 0.0], ..C::HEALTHY };
        let (f, _) = run(&mut g, 1.0, &truth, &jump);
        let (e, _) = origin().to_enu(f[5].lat_deg, f[5].lon_deg);
        assert!((e - 25.0).abs() < 3.0);
    }
}
