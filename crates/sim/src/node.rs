//! The simulator on the bus: one node that steps the world at its fixed step, takes thrust
//! commands and task reports from the bus like the real boat's motor driver and judges' link,
//! publishes ground truth, and feeds the judge.
//!
//! Under `LockStep` the node ticks every `dt` (10 ms); the tick at time `t` first applies the
//! newest `control/thrust` command, then advances the world from `t - dt` to `t`, so everything
//! it publishes is stamped with the time it describes.

use crate::judge::{ContactEvent, ContactHow, Judge, JudgeConfig, JudgeError, Scorecard};
use crate::sensors::config::SensorConfig;
use crate::sensors::suite::{SensorError, SensorSink, SensorSuite};
use crate::world::{SimWorld, WorldError};
use crate::{Catalogue, CatalogueError, Course, Environment};
use robotx_bus::{BusError, Context, Input, Node, NodeError, Output, Setup, SliceOutput, Trigger};
use robotx_calib::Calibration;
use robotx_msgs::{
    CameraFrameMeta, FixedStr, GpsFix, Heading, HydrophoneBlockMeta, LidarHits, LidarPoint, LidarScanMeta, NavState,
    Point2, Pose2, SimContact, SimScore, Stamp, TaskId, ThrustSource, TruthObject, TruthObjects, topic, wrap_pi,
};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Why the simulator node could not be built.
#[derive(Debug, thiserror::Error)]
pub enum SimNodeError {
    /// The world.
    #[error(transparent)]
    World(#[from] WorldError),
    /// The judge.
    #[error(transparent)]
    Judge(#[from] JudgeError),
    /// The catalogue.
    #[error(transparent)]
    Catalogue(#[from] CatalogueError),
    /// The sensors.
    #[error(transparent)]
    Sensors(#[from] SensorError),
}

/// The judge's scorecard, readable while and after the node runs. What the judges saw beyond
/// it (contacts, the true track) is on their topics, gathered by [`crate::JudgeView`].
#[derive(Clone)]
pub struct SimHandle {
    judge: Arc<Mutex<Judge>>,
}

impl SimHandle {
    /// The scorecard now.
    pub fn scorecard(&self) -> Scorecard {
        match self.judge.lock() {
            Ok(j) => j.scorecard(),
            Err(p) => p.into_inner().scorecard(),
        }
    }
}

struct Ports {
    thrust: Input<topic::Thrust>,
    reports: Input<topic::TaskReport>,
    status: Input<topic::TaskStatus>,
    truth: Output<topic::TruthNav>,
    objects: Output<topic::TruthObjects>,
    contacts: Output<topic::Contacts>,
    /// `None` when not announcing: the node is then not the topic's writer.
    briefing: Option<Output<topic::Briefing>>,
    score: Output<topic::Score>,
    sensors: Option<SensorPorts>,
}

#[derive(Clone, Copy)]
struct SensorPorts {
    fix: Output<topic::Fix>,
    heading: Output<topic::Heading>,
    lidar: SliceOutput<topic::LidarScan>,
    lidar_hits: Output<topic::LidarHits>,
    camera: SliceOutput<topic::CameraFrame>,
    hydrophones: SliceOutput<topic::Hydrophones>,
}

/// Publishes the sensors' outputs from inside a tick.
struct BusSink<'a, 'b> {
    ctx: &'a mut Context<'b>,
    ports: SensorPorts,
}

impl SensorSink for BusSink<'_, '_> {
    fn fix(&mut self, fix: &GpsFix) {
        self.ctx.publish(&self.ports.fix, fix);
    }
    fn heading(&mut self, heading: &Heading) {
        self.ctx.publish(&self.ports.heading, heading);
    }
    fn lidar(&mut self, meta: &LidarScanMeta, points: &[LidarPoint], hits: &LidarHits) {
        self.ctx.publish_slice(&self.ports.lidar, meta, points);
        self.ctx.publish(&self.ports.lidar_hits, hits);
    }
    fn camera(&mut self, meta: &CameraFrameMeta, pixels: &[u8]) {
        self.ctx.publish_slice(&self.ports.camera, meta, pixels);
    }
    fn hydrophones(&mut self, meta: &HydrophoneBlockMeta, samples: &[i16]) {
        self.ctx.publish_slice(&self.ports.hydrophones, meta, samples);
    }
}

/// The simulator node.
pub struct SimNode {
    world: SimWorld,
    judge: Arc<Mutex<Judge>>,
    task_of: Vec<Option<TaskId>>,
    ports: Option<Ports>,
    ticks: u64,
    objects_every: u64,
    sensors: Option<SensorSuite>,
    briefing: robotx_msgs::Briefing,
    /// Publish the announcement (off: a test plays the judges itself, or none at all).
    announce: bool,
    /// The card last published on `sim/score`.
    last_score: Option<SimScore>,
}

/// Which task an object belongs to, from its field path in the course.
fn task_of_path(path: &str) -> Option<TaskId> {
    let t = path.strip_prefix("tasks.")?;
    let name = t.split(['.', '[']).next()?;
    Some(match name {
        "navigation" => TaskId::Navigation,
        "acoustic" => TaskId::Acoustic,
        "docking" => TaskId::Docking,
        "light_buoy" => TaskId::LightBuoy,
        "obstacles" => TaskId::Obstacles,
        _ => return None,
    })
}

impl SimNode {
    /// A simulator of `course` in `env`, judged with the default rules.
    pub fn new(course: &Course, env: Environment) -> Result<(Self, SimHandle), SimNodeError> {
        Self::from_world(SimWorld::robotx(course, env)?, course)
    }

    /// A simulator of a world built by hand (`SimWorld::from_objects`: a test's buoy field, a
    /// different vehicle), judged against `course`'s rules.
    pub fn from_world(world: SimWorld, course: &Course) -> Result<(Self, SimHandle), SimNodeError> {
        let judge = Arc::new(Mutex::new(Judge::new(course, JudgeConfig::default())?));
        let task_of = world.objects().iter().map(|o| task_of_path(&o.path)).collect();
        let briefing = course.briefing(JudgeConfig::default().dock_dwell_s);
        let node = Self {
            world,
            judge: judge.clone(),
            task_of,
            ports: None,
            ticks: 0,
            objects_every: 10,
            sensors: None,
            briefing,
            announce: true,
            last_score: None,
        };
        Ok((node, SimHandle { judge }))
    }

    /// A simulator that also runs the boat's sensors (`config`, mounted as `calib` says), noise
    /// seeded by `seed`, and publishes them on the drivers' topics (`nav/fix`, `nav/heading`,
    /// `sensors/*`) with their ground truth on `sim/lidar_hits`.
    pub fn with_sensors(
        course: &Course,
        env: Environment,
        config: SensorConfig,
        calib: &Calibration,
        seed: u64,
    ) -> Result<(Self, SimHandle), SimNodeError> {
        let (mut node, handle) = Self::new(course, env)?;
        let suite = SensorSuite::new(&node.world, &Catalogue::robotx()?, course, config, calib, seed)?;
        node.sensors = Some(suite);
        Ok((node, handle))
    }

    /// Turns the announcement on `mission/briefing` off (or on): for tests that play the
    /// judges with another briefing, or with none. Set it before the node is added: without
    /// it the node does not declare itself the topic's writer, so the test's judges can be.
    pub fn set_announce(&mut self, on: bool) {
        self.announce = on;
    }

    /// The sensors, when running.
    pub fn sensors(&self) -> Option<&SensorSuite> {
        self.sensors.as_ref()
    }

    /// The sensors, mutable (tests schedule faults here).
    pub fn sensors_mut(&mut self) -> Option<&mut SensorSuite> {
        self.sensors.as_mut()
    }

    /// The world (ground truth for tests).
    pub fn world(&self) -> &SimWorld {
        &self.world
    }

    fn truth_nav(&self, stamp: Stamp) -> NavState {
        let b = self.world.boat();
        let p = b.pose();
        let v = b.world_velocity();
        NavState {
            stamp,
            pose: Pose2 { x: p.x, y: p.y, yaw: wrap_pi(p.yaw) },
            vx: v[0],
            vy: v[1],
            yaw_rate: b.yaw_rate(),
            valid: true,
            position_age_s: 0.0,
            ..Default::default()
        }
    }

    fn truth_objects(&self, stamp: Stamp) -> TruthObjects {
        let mut list = TruthObjects { stamp, ..Default::default() };
        for (i, o) in self.world.objects().iter().enumerate() {
            let Some(t) = self.world.truth(i) else { continue };
            let obj = TruthObject {
                id: i as u32,
                kind: FixedStr::truncated(&o.kind),
                colour: o.colour,
                position: Point2 { x: t.position_m[0], y: t.position_m[1] },
                yaw: t.yaw_rad,
            };
            if list.objects.push(obj).is_err() {
                break;
            }
        }
        list
    }
}

impl Node for SimNode {
    fn name(&self) -> &str {
        "sim"
    }

    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        self.ports = Some(Ports {
            thrust: s.subscribe::<topic::Thrust>(Trigger::Poll)?,
            reports: s.subscribe::<topic::TaskReport>(Trigger::Poll)?,
            status: s.subscribe::<topic::TaskStatus>(Trigger::Poll)?,
            truth: s.publish::<topic::TruthNav>()?,
            objects: s.publish::<topic::TruthObjects>()?,
            contacts: s.publish::<topic::Contacts>()?,
            briefing: if self.announce { Some(s.publish::<topic::Briefing>()?) } else { None },
            score: s.publish::<topic::Score>()?,
            sensors: match self.sensors {
                Some(_) => Some(SensorPorts {
                    fix: s.publish::<topic::Fix>()?,
                    heading: s.publish::<topic::Heading>()?,
                    lidar: s.publish_slice::<topic::LidarScan>()?,
                    lidar_hits: s.publish::<topic::LidarHits>()?,
                    camera: s.publish_slice::<topic::CameraFrame>()?,
                    hydrophones: s.publish_slice::<topic::Hydrophones>()?,
                }),
                None => None,
            },
        });
        s.period(Duration::from_secs_f64(self.world.boat().dt()));
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let Some(ports) = self.ports.as_ref() else { return Err("sim node not set up".into()) };
        let (thrust, reports, status) = (ports.thrust, ports.reports, ports.status);
        let (truth, objects, contacts, briefing) = (ports.truth, ports.objects, ports.contacts, ports.briefing);
        let score = ports.score;
        let sensor_ports = ports.sensors;
        let now = ctx.now();
        // Commands: the newest wins; an e-stop command is zero thrust. No command for the
        // vehicle's timeout and the thrusters stop by themselves (BoatWorld).
        if let Some(cmd) = ctx.latest(&thrust) {
            let c = cmd.clamped();
            let (l, r) = if cmd.source == ThrustSource::EStop { (0.0, 0.0) } else { (c.left, c.right) };
            self.world.boat_mut().set_command(l as f64, r as f64);
        }
        if self.ticks > 0 {
            self.world.step();
        }
        self.ticks += 1;
        let t = now.secs_f64();
        let mut judge = match self.judge.lock() {
            Ok(j) => j,
            Err(p) => p.into_inner(),
        };
        ctx.read(&status, |s| judge.status(s.task, s.state, s.stamp.secs_f64()));
        ctx.read(&reports, |r| judge.report(t, r));
        let touched = self.world.drain_contacts();
        let (pose, motion) = (self.world.boat().pose(), self.world.boat().body_velocity());
        let events: Vec<ContactEvent> = touched
            .iter()
            .map(|c| ContactEvent {
                time_s: c.time_s,
                object: c.object,
                in_task: self.task_of.get(c.object).copied().flatten(),
                how: Some(ContactHow::new(pose, c.position, motion.u, motion.r)),
            })
            .collect();
        judge.observe(t, self.world.boat().pose(), &events);
        // The card on `sim/score` when it changes, and every second for late subscribers.
        let every = (1.0 / self.world.boat().dt()).round().max(1.0) as u64;
        let card = judge.scorecard().to_msg(now);
        drop(judge);
        let changed = self.last_score.is_none_or(|l| SimScore { stamp: now, ..l } != card);
        if changed || self.ticks % every == 1 {
            ctx.publish(&score, &card);
            self.last_score = Some(card);
        }
        for c in &touched {
            let msg = SimContact {
                stamp: Stamp::from_secs_f64(c.time_s),
                object: c.object as u32,
                kind: FixedStr::truncated(&c.kind),
                position: Point2 { x: c.position[0], y: c.position[1] },
            };
            ctx.publish(&contacts, &msg);
        }
        // The judges' announcement, at the start and every second after (a retained message).
        if let Some(briefing) = &briefing
            && self.ticks % every == 1
        {
            self.briefing.stamp = now;
            ctx.publish(briefing, &self.briefing);
        }
        let nav = self.truth_nav(now);
        ctx.publish(&truth, &nav);
        if self.ticks % self.objects_every == 1 {
            let list = self.truth_objects(now);
            ctx.publish(&objects, &list);
        }
        if let (Some(suite), Some(ports)) = (self.sensors.as_mut(), sensor_ports) {
            suite.step(&self.world, &mut BusSink { ctx, ports });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn object_paths_map_to_their_task() {
        assert_eq!(task_of_path("tasks.navigation.gates[0].red"), Some(TaskId::Navigation));
        assert_eq!(task_of_path("tasks.obstacles.buoys[12]"), Some(TaskId::Obstacles));
        assert_eq!(task_of_path("tasks.docking.dock"), Some(TaskId::Docking));
        assert_eq!(task_of_path("tasks.light_buoy.buoy"), Some(TaskId::LightBuoy));
        assert_eq!(task_of_path("objects[0]"), None);
    }
}
