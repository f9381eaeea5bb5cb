//! The bus node: `sensors/lidar`, the navigation and `mission/briefing` in, `perception/dock`
//! out, one estimate per scan (valid or not).
//!
//! A scan goes through Algorithm 1's cull ([`crate::cull`]) and into the world with the
//! navigation's pose at each point's firing time ([`crate::world`]), the pose the helm steers
//! by, so the bays come out where the helm will look for them. The node idles (publishes
//! nothing, forgets its track) without a briefing that names a docking area, or while the boat
//! is more than `idle_range_m` from that area. It reads no `sim/*` topic and no course. An
//! estimate is stamped with its scan's last firing (`stamp_end`), as `perception/features` is.

use super::config::{CullConfig, DockConfig, NodeConfig};
use super::fit::{DockFit, DockFitter, FitCheck};
use super::model::DockModel;
use crate::config::ConfigError;
use crate::cull::{CullParams, cull_into};
use crate::grid::Bounds;
use crate::math::{LevelPoint, Transform};
use crate::world::{LEVEL, to_world};
use robotx_bus::{BusError, Context, Input, Node, NodeError, Output, Setup, SliceInput, Trigger};
use robotx_config::Config as _;
use robotx_msgs::{DockEstimate, LidarPoint, LidarScanMeta, Point2, Region, Stamp, TaskId, topic};
use robotx_nav::{NavPorts, NavPose, NavSource};

/// A scan more than this from the navigation pose's time is not fitted, ns.
const MAX_POSE_AGE_NS: u64 = 5_000_000_000;

#[derive(Clone, Copy)]
struct Ports {
    scan: SliceInput<topic::LidarScan>,
    nav: NavPorts,
    briefing: Input<topic::Briefing>,
    out: Output<topic::Dock>,
}

/// The dock fitter on the bus.
pub struct DockNode {
    fitter: DockFitter,
    cull: CullParams,
    node: NodeConfig,
    ports: Option<Ports>,
    nav: NavSource,
    area: Option<Region>,
    level: Vec<LevelPoint>,
    world: Vec<[f64; 3]>,
    ready: Vec<DockEstimate>,
    last: Option<DockFit>,
    published: u64,
}

impl DockNode {
    /// A node running `config`.
    pub fn new(config: DockConfig) -> Result<Self, ConfigError> {
        config.validate()?;
        let model = DockModel::from_config(&config.model)?;
        Ok(Self {
            fitter: DockFitter::new(model, config.fit)?,
            cull: CullConfig::params(&config.cull),
            node: config.node,
            ports: None,
            nav: NavSource::new(),
            area: None,
            level: Vec::new(),
            world: Vec::new(),
            ready: Vec::new(),
            last: None,
            published: 0,
        })
    }

    /// The newest scan's fit (for tests and diagnostics).
    pub fn last_fit(&self) -> Option<DockFit> {
        self.last
    }

    /// Estimates published.
    pub fn published(&self) -> u64 {
        self.published
    }

    /// One scan: cull, world, fit; the estimate, or `None` while idle.
    fn scan(&mut self, meta: &LidarScanMeta, points: &[LidarPoint], pose: &NavPose) -> Option<DockEstimate> {
        let area = self.area.filter(|a| !a.is_empty())?;
        if area.distance([pose.x, pose.y]) > self.node.idle_range_m {
            self.fitter.reset();
            return None;
        }
        // A scan far from the pose's time (a clock fault) cannot be put in the world.
        if meta.stamp.0.checked_sub(pose.stamp.0).is_none_or(|d| d.unsigned_abs() > MAX_POSE_AGE_NS) {
            let fit = DockFit {
                pose: self.fitter.track().unwrap_or_default(),
                check: FitCheck::NoPose,
                ..Default::default()
            };
            self.last = Some(fit);
            return Some(self.estimate(meta.stamp_end, &fit));
        }
        let level = Transform::level_from_sensor(&meta.mount, LEVEL.0, LEVEL.1);
        if self.level.len() < points.len() {
            self.level.resize(points.len(), LevelPoint::default());
        }
        let mut bounds = Bounds::EMPTY;
        let kept = cull_into(points, &self.cull, &level, &mut self.level, &mut bounds);
        self.world.clear();
        for p in &self.level[..kept] {
            // Firing times within a turn (a NaN becomes 0).
            let dt = ((p.time as f64).clamp(0.0, 1.0) * 1e9) as i64;
            let at = pose.at(Stamp(meta.stamp.0.saturating_add(dt)));
            let w = to_world(&at, p.p);
            self.world.push([w[0], w[1], p.p[2] as f64]);
        }
        let mid = Stamp(
            meta.stamp.0.saturating_add(meta.stamp_end.0.saturating_sub(meta.stamp.0).clamp(0, 1_000_000_000) / 2),
        );
        let sensor = to_world(&pose.at(mid), [meta.mount.x, meta.mount.y, meta.mount.z]);
        let fit = self.fitter.fit(&self.world, sensor, &area);
        self.last = Some(fit);
        Some(self.estimate(meta.stamp_end, &fit))
    }

    fn estimate(&self, stamp: Stamp, fit: &DockFit) -> DockEstimate {
        let model = self.fitter.model();
        let mut e = DockEstimate {
            stamp,
            valid: fit.valid,
            pose: fit.pose,
            placard_z_m: model.placard_z_m() as f32,
            rms_m: fit.rms_m as f32,
            points: fit.points,
            ..Default::default()
        };
        let world = |p: &[f64; 2]| {
            let w = fit.pose.to_world(*p);
            Point2 { x: w[0], y: w[1] }
        };
        // The model holds at most four of each (validated), the message's capacity.
        for b in model.bays() {
            let _ = e.bays.push(world(b));
        }
        for p in model.placards() {
            let _ = e.placards.push(world(p));
        }
        e
    }
}

impl Node for DockNode {
    fn name(&self) -> &str {
        "dock"
    }

    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        self.ports = Some(Ports {
            scan: s.subscribe_slice::<topic::LidarScan>(Trigger::Wake)?,
            nav: NavPorts::setup(s)?,
            briefing: s.subscribe::<topic::Briefing>(Trigger::Poll)?,
            out: s.publish::<topic::Dock>()?,
        });
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let Some(p) = self.ports else { return Err("dock node not set up".into()) };
        p.nav.read(ctx, &mut self.nav);
        if let Some(b) = ctx.latest(&p.briefing) {
            self.area = b.task(TaskId::Docking).map(|t| t.area);
        }
        let pose = self.nav.pose();
        let mut ready = std::mem::take(&mut self.ready);
        ready.clear();
        ctx.read_slice(&p.scan, |meta, points| {
            if let Some(e) = pose.as_ref().and_then(|pose| self.scan(meta, points, pose)) {
                ready.push(e);
            }
        });
        if self.area.is_none() {
            self.fitter.reset();
        }
        for e in &ready {
            ctx.publish(&p.out, e);
            self.published += 1;
        }
        self.ready = ready;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn node_with_area() -> DockNode {
        let mut n = DockNode::new(DockConfig::default()).unwrap();
        n.area = Some(Region::from_corners(&[[-20.0, -25.0], [30.0, -25.0], [30.0, 25.0], [-20.0, 25.0]]));
        n
    }

    #[test]
    fn broken_scans_give_invalid_estimates_and_no_panic() {
        let mut n = node_with_area();
        let pose = NavPose { x: -15.0, stamp: Stamp(1_000_000_000), ..Default::default() };
        let meta = LidarScanMeta { stamp: Stamp(1_000_000_000), stamp_end: Stamp(1_100_000_000), ..Default::default() };
        let nan = f32::NAN;
        let junk = [
            LidarPoint { x: nan, y: 1.0, z: 0.0, intensity: 90.0, ..Default::default() },
            LidarPoint { x: 10.0, y: 1.0, z: 0.0, intensity: 90.0, time: nan, ..Default::default() },
            LidarPoint { x: 1e30, y: -1e30, z: 0.0, intensity: 90.0, time: 1e30, ..Default::default() },
        ];
        for points in [&[][..], &junk[..]] {
            let e = n.scan(&meta, points, &pose).unwrap();
            assert!(!e.valid && e.pose.x.is_finite(), "{e:?}");
        }
        // Stamps from another clock, or at the ends of time.
        for (a, b) in [(0, 0), (i64::MIN, i64::MAX), (i64::MAX, i64::MIN)] {
            let meta = LidarScanMeta { stamp: Stamp(a), stamp_end: Stamp(b), ..Default::default() };
            let e = n.scan(&meta, &junk, &pose).unwrap();
            assert!(!e.valid, "{e:?}");
        }
        assert_eq!(n.last_fit().map(|f| f.check), Some(FitCheck::NoPose));
    }

    #[test]
    fn it_idles_without_an_area_or_far_from_it() {
        let mut n = node_with_area();
        let meta = LidarScanMeta { stamp: Stamp(0), stamp_end: Stamp(100_000_000), ..Default::default() };
        let near = NavPose { x: -15.0, ..Default::default() };
        assert!(n.scan(&meta, &[], &near).is_some());
        let far = NavPose { x: -100.0, ..Default::default() };
        assert!(n.scan(&meta, &[], &far).is_none(), "80 m from the area");
        n.area = Some(Region::default());
        assert!(n.scan(&meta, &[], &near).is_none(), "an empty area");
        n.area = None;
        assert!(n.scan(&meta, &[], &near).is_none(), "no briefing");
    }
}
