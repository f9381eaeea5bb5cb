//! Nodes shared by the bus's integration tests.
#![allow(dead_code)]

use robotx_bus::{BusError, Context, Input, Node, NodeError, Output, Setup, SliceInput, SliceOutput, Trigger};
use robotx_msgs::*;
use std::time::Duration;

/// xorshift64*: a deterministic noise source.
pub struct Rng(pub u64);
impl Rng {
    pub fn next_f64(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Publishes a noisy random-walk NavState at 10 Hz and a lidar scan every 5th tick, until `stop_at`.
pub struct Source {
    pub rng: Rng,
    pub pose: Pose2,
    pub k: u64,
    pub stop_at: Option<Stamp>,
    nav: Option<Output<topic::NavState>>,
    scan: Option<SliceOutput<topic::LidarScan>>,
}

impl Source {
    pub fn new(seed: u64) -> Self {
        Self { rng: Rng(seed), pose: Pose2::default(), k: 0, stop_at: None, nav: None, scan: None }
    }
}

impl Node for Source {
    fn name(&self) -> &str {
        "source"
    }
    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        self.nav = Some(s.publish::<topic::NavState>()?);
        self.scan = Some(s.publish_slice::<topic::LidarScan>()?);
        s.period(Duration::from_millis(100));
        Ok(())
    }
    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let now = ctx.now();
        if self.stop_at.is_some_and(|t| now >= t) {
            return Ok(());
        }
        self.pose.yaw = wrap_pi(self.pose.yaw + (self.rng.next_f64() - 0.5) * 0.2);
        self.pose.x += self.pose.yaw.cos() * 0.2 + (self.rng.next_f64() - 0.5) * 0.01;
        self.pose.y += self.pose.yaw.sin() * 0.2 + (self.rng.next_f64() - 0.5) * 0.01;
        let nav = NavState {
            stamp: now,
            pose: self.pose,
            vx: 2.0 * self.pose.yaw.cos(),
            vy: 2.0 * self.pose.yaw.sin(),
            valid: true,
            ..Default::default()
        };
        if let Some(o) = &self.nav {
            ctx.publish(o, &nav);
        }
        if self.k.is_multiple_of(5)
            && let Some(o) = &self.scan
        {
            let n = 500 + (self.rng.next_f64() * 500.0) as usize;
            let meta = LidarScanMeta {
                stamp: now,
                seq: self.k / 5,
                points: n as u32,
                model: LidarModel::Simulated,
                beams: 16,
                ..Default::default()
            };
            let mut pts = Vec::with_capacity(n);
            for i in 0..n {
                let a = i as f32 * 0.0123;
                let r = 5.0 + self.rng.next_f64() as f32 * 50.0;
                pts.push(LidarPoint {
                    x: r * a.cos(),
                    y: r * a.sin(),
                    z: self.rng.next_f64() as f32 - 0.5,
                    intensity: (self.rng.next_f64() * 255.0) as f32,
                    time: i as f32 * 1e-5,
                    ring: (i % 16) as u16,
                    ..Default::default()
                });
            }
            ctx.publish_slice(o, &meta, &pts);
        }
        self.k += 1;
        Ok(())
    }
}

/// Woken by NavState: publishes a smoothed heading; counts lidar points into a feature list.
pub struct Filter {
    pub smoothed: f64,
    pub received: u64,
    pub scans: u64,
    nav: Option<Input<topic::NavState>>,
    scan: Option<SliceInput<topic::LidarScan>>,
    heading: Option<Output<topic::Heading>>,
    features: Option<Output<topic::LidarFeatures>>,
}

impl Filter {
    pub fn new() -> Self {
        Self { smoothed: 0.0, received: 0, scans: 0, nav: None, scan: None, heading: None, features: None }
    }
}

impl Node for Filter {
    fn name(&self) -> &str {
        "filter"
    }
    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        self.nav = Some(s.subscribe::<topic::NavState>(Trigger::Wake)?);
        self.scan = Some(s.subscribe_slice::<topic::LidarScan>(Trigger::Poll)?);
        self.heading = Some(s.publish::<topic::Heading>()?);
        self.features = Some(s.publish::<topic::LidarFeatures>()?);
        Ok(())
    }
    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let (Some(nav), Some(scan), Some(h), Some(f)) = (self.nav, self.scan, self.heading, self.features) else {
            return Err("not set up".into());
        };
        let mut msgs = Vec::new();
        ctx.read(&nav, |m| msgs.push(*m));
        for m in msgs {
            self.received += 1;
            self.smoothed = wrap_pi(self.smoothed + 0.3 * wrap_pi(m.pose.yaw - self.smoothed));
            ctx.publish(&h, &Heading { stamp: m.stamp, yaw: self.smoothed, sigma: 0.01, ..Default::default() });
        }
        let mut lists = Vec::new();
        ctx.read_slice(&scan, |meta, pts| {
            let mut l = FeatureList { stamp: meta.stamp, ..Default::default() };
            let far = pts.iter().filter(|p| p.range_xy() > 30.0).count() as u32;
            let mean = pts.iter().map(|p| p.intensity).sum::<f32>() / pts.len().max(1) as f32;
            let _ = l.features.push(Feature {
                id: meta.seq as u32,
                point_count: far,
                mean_intensity: mean,
                hits: pts.len() as u32,
                ..Default::default()
            });
            lists.push(l);
        });
        for l in lists {
            self.scans += 1;
            ctx.publish(&f, &l);
        }
        Ok(())
    }
}

/// Heartbeats at 10 Hz until `stop_at`.
pub struct Beater {
    pub stop_at: Stamp,
    pub seq: u64,
    out: Option<Output<topic::Heartbeat>>,
}
impl Beater {
    pub fn new(stop_at: Stamp) -> Self {
        Self { stop_at, seq: 0, out: None }
    }
}
impl Node for Beater {
    fn name(&self) -> &str {
        "beater"
    }
    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        self.out = Some(s.publish::<topic::Heartbeat>()?);
        s.period(Duration::from_millis(100));
        Ok(())
    }
    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        if ctx.now() < self.stop_at
            && let Some(o) = &self.out
        {
            self.seq += 1;
            ctx.publish(
                o,
                &Heartbeat { stamp: ctx.now(), seq: self.seq, state: VehicleState::Auto, ..Default::default() },
            );
        }
        Ok(())
    }
}

/// Engages the e-stop when heartbeats stop for `timeout`.
pub struct Watchdog {
    pub timeout: Duration,
    pub beats: u64,
    pub engaged_at: Option<Stamp>,
    hb: Option<Input<topic::Heartbeat>>,
    estop: Option<Output<topic::EStop>>,
}
impl Watchdog {
    pub fn new(timeout: Duration) -> Self {
        Self { timeout, beats: 0, engaged_at: None, hb: None, estop: None }
    }
}
impl Node for Watchdog {
    fn name(&self) -> &str {
        "watchdog"
    }
    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        self.hb = Some(s.subscribe::<topic::Heartbeat>(Trigger::WakeWithin(self.timeout))?);
        self.estop = Some(s.publish::<topic::EStop>()?);
        Ok(())
    }
    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let (Some(hb), Some(out)) = (self.hb, self.estop) else { return Err("not set up".into()) };
        self.beats += ctx.read(&hb, |_| {}) as u64;
        if ctx.timed_out(&hb) && self.engaged_at.is_none() {
            self.engaged_at = Some(ctx.now());
            let e = EStop {
                stamp: ctx.now(),
                engaged: true,
                source: EStopSource::Watchdog,
                reason: FixedStr::truncated("heartbeat lost"),
            };
            ctx.publish(&out, &e);
        }
        Ok(())
    }
}
