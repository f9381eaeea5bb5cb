//! Every sensor of the boat together: scheduled at its rate on the simulator's clock, fed the
//! world's truth, faults applied, outputs handed to a [`SensorSink`] (the simulator node
//! publishes them on the drivers' topics; a test or a bench can collect them directly).

use crate::catalogue::Catalogue;
use crate::course::Course;
use crate::sensors::camera::CameraSim;
use crate::sensors::config::SensorConfig;
use crate::sensors::faults::{FaultPlan, SensorCondition, SensorId};
use crate::sensors::gnss::{GnssSim, GnssTruth};
use crate::sensors::hydrophone::{HydrophoneSim, PingerSource};
use crate::sensors::lidar::{LidarSim, SHORE, WATER};
use crate::sensors::motion::{BodyState, WaveMotion};
use crate::sensors::noise::FastRng;
use crate::sensors::scene::{Scene, SceneBuilder};
use crate::world::SimWorld;
use robotx_calib::Calibration;
use robotx_msgs::{
    CameraFrameMeta, FixedVec, GpsFix, Heading, HydrophoneBlockMeta, LidarHits, LidarPoint, LidarScanMeta,
    ObjectLidarHits, Stamp,
};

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
    /// A camera frame (RGB8 bytes).
    fn camera(&mut self, meta: &CameraFrameMeta, pixels: &[u8]);
    /// A block of hydrophone samples (interleaved int16).
    fn hydrophones(&mut self, meta: &HydrophoneBlockMeta, samples: &[i16]);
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
    camera: Option<CameraSim>,
    next_camera_s: f64,
    pixels: Vec<u8>,
    last_frame: Option<CameraFrameMeta>,
    hydrophones: Option<HydrophoneSim>,
    pinger: PingerSource,
    samples: Vec<i16>,
    last_block: Option<HydrophoneBlockMeta>,
    noise_gain: f64,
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
        let camera = match config.enabled.camera {
            true => {
                let calib = calib.camera(&config.camera.name)?.clone();
                Some(
                    CameraSim::new(calib, config.camera.clone(), seed)
                        .map_err(|e| SensorError::Invalid(e.to_string()))?,
                )
            }
            false => None,
        };
        // Frames half a lidar period after the turns, so the two heavy sensors alternate.
        let first_camera = 1.0 / config.camera.rate_hz + 0.5 * config.lidar.period_s();
        let hydrophones = match config.enabled.hydrophones {
            true => {
                let array = calib.hydrophone_array("t_array")?;
                let sim = HydrophoneSim::new(config.hydrophones, &array.elements_m, seed)
                    .map_err(|e| SensorError::Invalid(e.to_string()))?;
                Some(sim)
            }
            false => None,
        };
        // The pinger starts at a random phase of its period: the boat cannot know when.
        let p = &course.tasks.acoustic.pinger;
        let phase = FastRng::stream(seed, 0x9146).uniform() * config.hydrophones.ping_period_s;
        let pinger = PingerSource {
            position_m: [p.position_m[0], p.position_m[1], -p.depth_m],
            frequency_hz: p.frequency_hz as f64,
            first_ping_s: phase,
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
            camera,
            next_camera_s: first_camera,
            pixels: Vec::new(),
            last_frame: None,
            hydrophones,
            pinger,
            samples: Vec::new(),
            last_block: None,
            noise_gain: 1.0,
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
        if self.camera.is_some() && t + 1e-9 >= self.next_camera_s {
            self.next_camera_s += 1.0 / self.config.camera.rate_hz;
            let cond = self.condition(SensorId::Camera, t);
            if !cond.dropout {
                self.camera_frame(world, &body, now, &cond, sink);
            }
        }
        self.hydrophone_blocks(t, &body, sink);
    }

    fn camera_frame(
        &mut self,
        world: &SimWorld,
        body: &BodyState,
        now: Stamp,
        cond: &SensorCondition,
        sink: &mut impl SensorSink,
    ) {
        if let (true, Some(last)) = (cond.frozen, self.last_frame.as_mut()) {
            last.stamp = now;
            last.seq += 1;
            sink.camera(last, &self.pixels);
            return;
        }
        self.pose_scene(world);
        let Some(cam) = self.camera.as_mut() else { return };
        // A noise burst (spray, interference) scales the sensor's noise, as the hydrophones'.
        if cam.set_noise_gain(cond.noise_gain as f32).is_err() {
            tracing::warn!(gain = cond.noise_gain, "camera noise gain refused");
        }
        let meta = cam.render(&self.scene, body, now, &mut self.pixels);
        sink.camera(&meta, &self.pixels);
        self.last_frame = Some(meta);
    }

    /// Every hydrophone block that has ended by `t`.
    fn hydrophone_blocks(&mut self, t: f64, body: &BodyState, sink: &mut impl SensorSink) {
        let cond = self.condition(SensorId::Hydrophones, t);
        let Some(h) = self.hydrophones.as_mut() else { return };
        while t + 1e-9 >= h.block_start_s() + h.block_duration_s() {
            if cond.dropout {
                h.skip_block();
                continue;
            }
            if let (true, Some(last)) = (cond.frozen, self.last_block.as_mut()) {
                // A hung DAQ: the last block again, under the next block's time.
                last.stamp = Stamp::from_secs_f64(h.block_start_s());
                h.skip_block();
                last.seq += 1;
                last.gap_samples = 0;
                sink.hydrophones(last, &self.samples);
                continue;
            }
            if cond.noise_gain != self.noise_gain && h.set_noise_gain(cond.noise_gain).is_ok() {
                self.noise_gain = cond.noise_gain;
            }
            match h.next_block_at(Some(&self.pinger), body, t, &mut self.samples) {
                Ok(meta) => {
                    sink.hydrophones(&meta, &self.samples);
                    self.last_block = Some(meta);
                }
                Err(e) => {
                    // Only a non-finite body state gets here: drop the block, say so.
                    tracing::warn!(error = %e, "hydrophone block dropped");
                    h.skip_block();
                }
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
