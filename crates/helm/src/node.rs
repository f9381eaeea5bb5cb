//! The helm on the bus: `helm/command`, `tracking/obstacles`, `tracking/gates` and the
//! navigation in; `helm/decision`, `control/thrust_auto` and the combined objective function
//! on `helm/grid` out, every tick (10 Hz by default; MOOS-IvP helms run at 4).
//!
//! Obstacle lists are handed to the helm as they are read, before the tick's decision, so an
//! obstacle is avoided in the first tick that can know of it.

use crate::helm::{BoatState, Helm, HelmConfig};
use robotx_bus::{BusError, Context, Input, Node, NodeError, Output, Setup, SliceOutput, TickCause, Trigger};
use robotx_msgs::{HelmGridMeta, Stamp, ThrustCommand, topic};
use robotx_nav::{NavPorts, NavSource};
use std::time::Duration;

#[derive(Clone, Copy)]
struct Ports {
    nav: NavPorts,
    command: Input<topic::HelmCommand>,
    obstacles: Input<topic::Obstacles>,
    gates: Input<topic::Gates>,
    decision: Output<topic::HelmDecision>,
    thrust: Output<topic::ThrustAuto>,
    grid: SliceOutput<topic::HelmGrid>,
}

/// A period tick this soon after the last decision (as a fraction of the period) is skipped.
const SKIP_FRACTION: f64 = 0.9;

/// The helm node.
pub struct HelmNode {
    helm: Helm,
    nav: NavSource,
    period: Duration,
    ports: Option<Ports>,
    /// The stamp of the newest obstacle list taken in (its lidar scan's), for the thrust.
    scan_stamp: Stamp,
    /// When the helm last decided.
    last_tick: Option<Stamp>,
}

/// Why the helm node could not be made.
#[derive(Debug, thiserror::Error)]
#[error("helm domain {0:?} is unusable (8..=4096 courses, 2..=256 speeds, speed_max > 0)")]
pub struct DomainError(pub crate::domain::Domain);

impl HelmNode {
    /// A helm with `cfg`, ticking every `period`.
    pub fn new(cfg: HelmConfig, period: Duration) -> Result<Self, DomainError> {
        let helm = Helm::new(cfg).ok_or(DomainError(cfg.domain))?;
        Ok(Self { helm, nav: NavSource::new(), period, ports: None, scan_stamp: Stamp::ZERO, last_tick: None })
    }

    /// The helm.
    pub fn helm(&self) -> &Helm {
        &self.helm
    }
}

impl Node for HelmNode {
    fn name(&self) -> &str {
        "helm"
    }

    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        self.ports = Some(Ports {
            nav: NavPorts::setup(s)?,
            command: s.subscribe::<topic::HelmCommand>(Trigger::Poll)?,
            // A new obstacle list wakes the helm (besides its period), so the decision after an
            // obstacle appears is made on it, not up to a period later.
            obstacles: s.subscribe::<topic::Obstacles>(Trigger::Wake)?,
            gates: s.subscribe::<topic::Gates>(Trigger::Poll)?,
            decision: s.publish::<topic::HelmDecision>()?,
            thrust: s.publish::<topic::ThrustAuto>()?,
            grid: s.publish_slice::<topic::HelmGrid>()?,
        });
        s.period(self.period);
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let Some(p) = self.ports else { return Err("helm node not set up".into()) };
        let now = ctx.now();
        // While obstacle lists keep waking it, the period is only a fallback: a period tick
        // just after a decision would make the next list wait for a whole tick of the helm.
        if ctx.cause() == TickCause::Period
            && self.last_tick.is_some_and(|t| now.secs_since(t) < SKIP_FRACTION * self.period.as_secs_f64())
        {
            return Ok(());
        }
        self.last_tick = Some(now);
        p.nav.read(ctx, &mut self.nav);
        let boat = self.nav.pose().map(|n| BoatState {
            stamp: n.stamp,
            position: [n.x, n.y],
            yaw: n.yaw,
            velocity: n.velocity,
            yaw_rate: n.yaw_rate,
        });
        let helm = &mut self.helm;
        ctx.read(&p.gates, |g| helm.on_gates(g));
        let scan = &mut self.scan_stamp;
        ctx.read(&p.obstacles, |o| {
            *scan = (*scan).max(o.stamp);
            helm.on_obstacles(o, now)
        });
        ctx.read(&p.command, |c| helm.on_command(c, now, boat.as_ref()));
        let d = self.helm.config().domain;
        let out = self.helm.tick(now, boat.as_ref());
        ctx.publish(&p.decision, out.decision);
        ctx.publish(&p.thrust, &ThrustCommand { scan_stamp: self.scan_stamp, ..out.thrust });
        if let Some((g, c)) = out.grid
            && d.cells() <= 360 * 21
        {
            let meta = HelmGridMeta {
                stamp: now,
                courses: d.courses as u16,
                speeds: d.speeds as u16,
                speed_max: d.speed_max as f32,
                best_course: c.course as u16,
                best_speed: c.speed as u16,
            };
            ctx.publish_slice(&p.grid, &meta, g.values());
        }
        Ok(())
    }
}
