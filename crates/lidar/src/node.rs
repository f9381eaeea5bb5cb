//! The bus node: `sensors/lidar` and the navigation state in, `perception/features` out.
//!
//! The pose comes from `nav/state` when a valid one has arrived; otherwise from `nav/fix`
//! (made local with the ENU origin the node is given) and `nav/heading`, which is all the
//! simulator and the raw drivers publish. A fix's position carries white noise (a V102: a
//! third of a metre each fix) that would move every world-frame centroid by that much from scan
//! to scan and break the persistent list's association of buoys 1.5 m apart, so fixes go
//! through [`FixSmoother`]; a nav filter's `nav/state` needs none. Neither source carries roll
//! or pitch, so the node treats the boat as level; [`crate::Detector`] takes them when a source
//! has them. One feature list goes out per tick that received scans (the newest scan's, all
//! scans processed).

use crate::config::{ConfigError, LidarConfig};
use crate::detector::{Detector, ScanStats};
use crate::world::VehiclePose;
use robotx_bus::{BusError, Context, Input, Node, NodeError, Output, Setup, SliceInput, Trigger};
use robotx_msgs::{FeatureList, FixQuality, GeoOrigin, GpsFix, Heading, NavState, topic};

/// A constant-velocity smoother of GPS positions: predict with the fix's own velocity (over
/// ground, accurate to centimetres a second), then move a fraction `alpha = 1 - exp(-dt / tau)`
/// of the way to the new fix. White noise of `s` per fix is cut to about `s sqrt(alpha / 2)`
/// while slow errors and real motion are followed within `tau`.
#[derive(Clone, Copy, Debug, Default)]
pub struct FixSmoother {
    tau_s: f64,
    state: Option<(robotx_msgs::Stamp, [f64; 2])>,
}

impl FixSmoother {
    /// A smoother with time constant `tau_s` (> 0).
    pub fn new(tau_s: f64) -> Self {
        Self { tau_s, state: None }
    }

    /// Takes the fix at `stamp`, position `z` (ENU m), velocity `v` (m/s); returns the smoothed
    /// position. A fix older than the last, or a gap over `5 tau`, restarts it at the fix.
    pub fn update(&mut self, stamp: robotx_msgs::Stamp, z: [f64; 2], v: [f64; 2]) -> [f64; 2] {
        let p = match self.state {
            Some((t, p)) if stamp.0 == t.0 => p,
            Some((t, p)) if stamp.0 > t.0 && stamp.secs_since(t) < 5.0 * self.tau_s => {
                let dt = stamp.secs_since(t);
                let alpha = 1.0 - (-dt / self.tau_s).exp();
                let q = [p[0] + v[0] * dt, p[1] + v[1] * dt];
                [q[0] + alpha * (z[0] - q[0]), q[1] + alpha * (z[1] - q[1])]
            }
            _ => z,
        };
        self.state = Some((stamp, p));
        p
    }
}

#[derive(Clone, Copy)]
struct Ports {
    scan: SliceInput<topic::LidarScan>,
    nav: Input<topic::NavState>,
    fix: Input<topic::Fix>,
    heading: Input<topic::Heading>,
    out: Output<topic::LidarFeatures>,
}

/// Algorithm 1 on the bus.
pub struct LidarNode {
    detector: Detector,
    origin: GeoOrigin,
    ports: Option<Ports>,
    nav: Option<NavState>,
    fix: Option<GpsFix>,
    heading: Option<Heading>,
    smoother: FixSmoother,
    out: Box<FeatureList>,
    last: ScanStats,
    scans: u64,
    skipped: u64,
}

impl LidarNode {
    /// A node running `config`; `origin` makes `nav/fix` local when no `nav/state` comes.
    pub fn new(config: LidarConfig, origin: GeoOrigin) -> Result<Self, ConfigError> {
        Ok(Self {
            detector: Detector::new(config)?,
            origin,
            ports: None,
            nav: None,
            fix: None,
            heading: None,
            smoother: FixSmoother::new(2.0),
            out: Box::default(),
            last: ScanStats::default(),
            scans: 0,
            skipped: 0,
        })
    }

    /// The algorithm's state (for tests and diagnostics).
    pub fn detector(&self) -> &Detector {
        &self.detector
    }

    /// The newest scan's statistics.
    pub fn last_stats(&self) -> ScanStats {
        self.last
    }

    /// Scans processed, and scans skipped for want of a pose.
    pub fn counts(&self) -> (u64, u64) {
        (self.scans, self.skipped)
    }

    /// The vehicle pose from the newest navigation messages, if there is one.
    fn pose(&mut self) -> Option<VehiclePose> {
        if let Some(nav) = self.nav.filter(|n| n.valid) {
            return Some(VehiclePose::from_nav(&nav));
        }
        let (fix, heading) = (self.fix?, self.heading?);
        if fix.quality == FixQuality::NoFix || !(fix.lat_deg.is_finite() && fix.lon_deg.is_finite()) {
            return None;
        }
        let (x, y) = self.origin.to_enu(fix.lat_deg, fix.lon_deg);
        let rate = if heading.rate_valid { heading.yaw_rate as f64 } else { 0.0 };
        let yaw = heading.yaw + rate * fix.stamp.secs_since(heading.stamp);
        let velocity = if fix.velocity_valid {
            let (s, c) = (fix.cog_rad as f64).sin_cos();
            [fix.sog_mps as f64 * c, fix.sog_mps as f64 * s]
        } else {
            [0.0, 0.0]
        };
        let [x, y] = self.smoother.update(fix.stamp, [x, y], velocity);
        yaw.is_finite().then_some(VehiclePose {
            stamp: fix.stamp,
            x,
            y,
            yaw: robotx_msgs::wrap_pi(yaw),
            velocity,
            yaw_rate: rate,
            ..Default::default()
        })
    }
}

impl Node for LidarNode {
    fn name(&self) -> &str {
        "lidar"
    }

    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        self.ports = Some(Ports {
            scan: s.subscribe_slice::<topic::LidarScan>(Trigger::Wake)?,
            nav: s.subscribe::<topic::NavState>(Trigger::Poll)?,
            fix: s.subscribe::<topic::Fix>(Trigger::Poll)?,
            heading: s.subscribe::<topic::Heading>(Trigger::Poll)?,
            out: s.publish::<topic::LidarFeatures>()?,
        });
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let Some(p) = self.ports else { return Err("lidar node not set up".into()) };
        if let Some(n) = ctx.latest(&p.nav) {
            self.nav = Some(n);
        }
        if let Some(f) = ctx.latest(&p.fix) {
            self.fix = Some(f);
        }
        if let Some(h) = ctx.latest(&p.heading) {
            self.heading = Some(h);
        }
        let pose = self.pose();
        let mut newest = None;
        let (detector, last, scans, skipped) = (&mut self.detector, &mut self.last, &mut self.scans, &mut self.skipped);
        ctx.read_slice(&p.scan, |meta, points| {
            let Some(pose) = pose else {
                *skipped += 1;
                return;
            };
            *last = detector.process(meta.stamp, points, &meta.mount, &pose);
            *scans += 1;
            newest = Some(meta.stamp_end);
        });
        match newest {
            Some(stamp) => {
                self.detector.features(stamp, &mut self.out);
                ctx.publish(&p.out, &self.out);
            }
            None if pose.is_none() && self.skipped > 0 => {
                tracing::debug!(skipped = self.skipped, "lidar scans skipped: no navigation state yet");
            }
            None => {}
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use robotx_msgs::Stamp;

    #[test]
    fn the_smoother_cuts_white_noise_and_follows_motion() {
        // 2 m/s east, fixes at 20 Hz with +-0.35 m of alternating (worst-case white) error.
        let mut s = FixSmoother::new(2.0);
        let mut worst: f64 = 0.0;
        for k in 0..400 {
            let t = k as f64 * 0.05;
            let e = if k % 2 == 0 { 0.35 } else { -0.35 };
            let p = s.update(Stamp::from_secs_f64(t), [2.0 * t + e, e], [2.0, 0.0]);
            if k > 200 {
                worst = worst.max((p[0] - 2.0 * t).abs()).max(p[1].abs());
            }
        }
        assert!(worst < 0.02, "{worst}");
        // A fix after a long gap is taken as it is.
        let p = s.update(Stamp::from_secs_f64(100.0), [5.0, 5.0], [0.0, 0.0]);
        assert_eq!(p, [5.0, 5.0]);
    }
}
