//! Every sensor of the boat together: scheduled at its rate on the simulator's clock, fed the
//! world's truth, faults applied, outputs handed to a [`SensorSink`] (the simulator node
//! publishes them on the drivers' topics; a test or a bench can collect them directly).

use crate::catalogue::Catalogue;
use crate::course::Course;
use crate::sensors::config::SensorConfig;
use crate::sensors::faults::{FaultPlan, SensorCondition, SensorId};
use crate::sensors::gnss::{GnssSim, GnssTruth};
use crate::sensors::lidar::{LidarSim, SHORE, WATER};
use crate::sensors::motion::{BodyState, WaveMotion};
use crate::sensors::scene::{Scene, SceneBuilder};
use crate::world::SimWorld;
use robotx_calib::Calibration;
use robotx_msgs::{FixedVec, GpsFix, Heading, LidarHits, LidarPoint, LidarScanMeta, ObjectLidarHits, Stamp};

/// Why the sensors could not be built.
#[derive(Debug, thiserror::Error)]
pub enum SensorError {
    /// The calibration lacks a sensor or is invalid.
    #[error(transparent)]
    Calib(#[from] robotx_calib::CalibError),
    /// A parameter out of range (names the field).
    #[error("sensors: {0}")]
    Invalid(String),
}

/// Where sensor outputs go.
pub trait SensorSink {
    /// A GPS fix.
    fn fix(&mut self, fix: &GpsFix);
    /// A heading.
    fn heading(&mut self, heading: &Heading);
    /// A lidar turn and its ground truth.
    fn lidar(&mut self, meta: &LidarScanMeta, points: &[LidarPoint], hits: &LidarHits);
}

/// The GPS antenna's place on the body (assumed: above the hull centre).
const GPS_ANTENNA_M: [f64; 2] = [0.0, 0.0];

/// Every simulated sensor.
pub struct SensorSuite {
    config: SensorConfig,
    scene_builder: SceneBuilder,
    scene: Scene,
    scene_time: f64,
    motion: WaveMotion,
    faults: FaultPlan,
    lidar: Option<LidarSim>,
    gnss: Option<GnssSim>,
    next_lidar_s: f64,
    points: Vec<LidarPoint>,
    last_lidar: Option<(LidarScanMeta, LidarHits)>,
}

impl SensorSuite {
    /// The sensors of `calib` with `config` in the world built from `course`, seeded.
    pub fn new(
        world: &SimWorld,
        catalogue: &Catalogue,
        course: &Course,
        config: SensorConfig,
        calib: &Calibration,
        seed: u64,
    ) -> Result<Self, SensorError> {
        config.validate().map_err(|e| SensorError::Invalid(e.to_string()))?;
        let faults = FaultPlan::new(course.faults.clone()).map_err(SensorError::Invalid)?;
        let lidar = match config.enabled.lidar {
            true => Some(LidarSim::new(calib.lidar("top")?, config.lidar, seed).map_err(SensorError::Invalid)?),
            false => None,
        };
        let gnss = match config.enabled.gnss {
            true => Some(GnssSim::new(config.gnss, course.origin, seed).map_err(SensorError::Invalid)?),
            false => None,
        };
        let first_lidar = config.lidar.period_s();
        Ok(Self {
            motion: WaveMotion::new(&config.motion, seed),
            scene_builder: SceneBuilder::new(world, catalogue, course, seed),
            scene: Scene::default(),
            scene_time: f64::NAN,
            faults,
            lidar,
            gnss,
            next_lidar_s: first_lidar,
            points: Vec::new(),
            last_lidar: None,
            config,
        })
    }

    /// The parameters.
    pub fn config(&self) -> &SensorConfig {
        &self.config
    }

    /// The fault plan (tests add faults here).
    pub fn faults_mut(&mut self) -> &mut FaultPlan {
        &mut self.faults
    }

    /// The scene as last posed (ground truth for tests).
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The body's 3D state now: the world's planar truth plus the sea's motion.
    pub fn body_state(&self, world: &SimWorld) -> BodyState {
        let b = world.boat();
        let p = b.pose();
        self.motion.body_state(world.time_s(), p.x, p.y, p.yaw, b.world_velocity(), b.yaw_rate())
    }

    /// What the last lidar turn hit, per point: object index, [`WATER`] or [`SHORE`].
    pub fn lidar_labels(&self) -> &[u32] {
        self.lidar.as_ref().map_or(&[], |l| l.labels())
    }

    fn pose_scene(&mut self, world: &SimWorld) {
        if self.scene_time != world.time_s() {
            self.scene_builder.update(world, &mut self.scene);
            self.scene_time = world.time_s();
        }
    }

    fn condition(&self, sensor: SensorId, t: f64) -> SensorCondition {
        self.faults.condition(sensor, t)
    }

    /// Runs every sensor due at the world's current time; outputs go to `sink`.
    pub fn step(&mut self, world: &SimWorld, sink: &mut impl SensorSink) {
        let t = world.time_s();
        let now = Stamp::from_secs_f64(t);
        let body = self.body_state(world);
        if self.gnss.is_some() {
            let (gps, compass) = (self.condition(SensorId::Gps, t), self.condition(SensorId::Compass, t));
            let (s, c) = body.pose.yaw.sin_cos();
            let [ax, ay] = GPS_ANTENNA_M;
            let truth = GnssTruth {
                position_m: [body.pose.x + c * ax - s * ay, body.pose.y + s * ax + c * ay],
                velocity_m_s: body.velocity,
                yaw: body.pose.yaw,
                yaw_rate: body.yaw_rate,
            };
            if let Some(g) = self.gnss.as_mut() {
                g.sample(t, &truth, &gps, &compass);
                while let Some(f) = g.pop_fix(t) {
                    sink.fix(&f);
                }
                while let Some(h) = g.pop_heading(t) {
                    sink.heading(&h);
                }
            }
        }
        if self.lidar.is_some() && t + 1e-9 >= self.next_lidar_s {
            let period = self.config.lidar.period_s();
            self.next_lidar_s += period;
            let cond = self.condition(SensorId::Lidar, t);
            if !cond.dropout {
                self.lidar_turn(world, &body, now, &cond, sink);
            }
        }
    }

    fn lidar_turn(
        &mut self,
        world: &SimWorld,
        body: &BodyState,
        now: Stamp,
        cond: &SensorCondition,
        sink: &mut impl SensorSink,
    ) {
        if let (true, Some((meta, hits))) = (cond.frozen, self.last_lidar.as_mut()) {
            // A hung driver: the same points again under a new stamp.
            let span = meta.stamp_end.0 - meta.stamp.0;
            meta.stamp_end = now;
            meta.stamp = Stamp(now.0 - span);
            meta.seq += 1;
            hits.stamp = meta.stamp;
            hits.seq = meta.seq;
            sink.lidar(meta, &self.points, hits);
            return;
        }
        self.pose_scene(world);
        let Some(lidar) = self.lidar.as_mut() else { return };
        let meta = lidar.scan(&self.scene, body, now, cond.noise_gain, &mut self.points);
        let mut hits = LidarHits { stamp: meta.stamp, seq: meta.seq, ..Default::default() };
        for &l in lidar.labels() {
            match l {
                WATER => hits.water_points += 1,
                SHORE => hits.shore_points += 1,
                _ => {}
            }
        }
        let mut objects = FixedVec::new();
        for h in lidar.hits() {
            if objects.push(ObjectLidarHits { object: h.object, points: h.points, rings: h.rings }).is_err() {
                break;
            }
        }
        hits.objects = objects;
        sink.lidar(&meta, &self.points, &hits);
        self.last_lidar = Some((meta, hits));
    }
}
