//! The bus nodes: [`ColourNode`] (`sensors/camera` and `perception/features` in,
//! `perception/colours` out), [`LightNode`] (`sensors/camera` in,
//! `perception/light_sequence` out) and [`PlacardNode`] (`sensors/camera` in,
//! `perception/placards` out). The first two take the pose from [`robotx_nav::NavSource`] at
//! the frame's stamp; placards need none (their bearings are in the body frame).

use crate::camera::CameraModel;
use crate::colour::{ColourParams, Locator, RgbImage, classify};
use crate::light::{LedThresholds, LightSequence, SequenceParams, led_colour};
use crate::placard::{Placard, PlacardDetector, PlacardParams};
use crate::window::{Margin, ObjectExtent, feature_window};
use robotx_bus::{BusError, Context, Input, Node, NodeError, Output, Setup, SliceInput, Trigger};
use robotx_calib::CameraCalib;
use robotx_calib::Pose3;
use robotx_msgs::{
    CameraFrameMeta, Colour, ColourVote, ColourVotes, FeatureList, LightSequence as LightMsg, PixelFormat,
    PlacardDetection, PlacardDetections, topic,
};
use robotx_nav::{NavPorts, NavSource};

/// The camera pose for a frame at `meta`'s stamp, or `None` without navigation.
fn frame_pose(nav: &mut NavSource, meta: &CameraFrameMeta) -> Option<Pose3> {
    let p = nav.pose()?.at(meta.stamp);
    Some(Pose3 { x: p.x, y: p.y, yaw: p.yaw, ..Default::default() })
}

/// True when a frame is an RGB image of the calibrated size.
fn usable(meta: &CameraFrameMeta, pixels: &[u8], calib: &CameraCalib) -> bool {
    meta.format == PixelFormat::Rgb8
        && meta.width == calib.width
        && meta.height == calib.height
        && pixels.len() >= 3 * meta.width as usize * meta.height as usize
}

#[derive(Clone, Copy)]
struct ColourPorts {
    frames: SliceInput<topic::CameraFrame>,
    features: Input<topic::LidarFeatures>,
    nav: NavPorts,
    out: Output<topic::Colours>,
}

/// Buoy colour by back-projection: each lidar feature within range is looked for in each
/// frame, and its colour voted on.
pub struct ColourNode {
    cam: CameraModel,
    params: ColourParams,
    margin: Margin,
    max_range_m: f64,
    nav: NavSource,
    features: FeatureList,
    locator: Locator,
    ports: Option<ColourPorts>,
    out: Box<ColourVotes>,
    frames: u64,
    skipped: u64,
}

impl ColourNode {
    /// A node for the camera `calib`.
    pub fn new(calib: CameraCalib) -> Self {
        Self {
            cam: CameraModel::new(calib),
            params: ColourParams::default(),
            margin: Margin::default(),
            max_range_m: 40.0,
            nav: NavSource::new(),
            features: FeatureList::default(),
            locator: Locator::default(),
            ports: None,
            out: Box::default(),
            frames: 0,
            skipped: 0,
        }
    }

    /// Frames voted on, and frames skipped (no pose, or not an RGB frame of the calibrated size).
    pub fn counts(&self) -> (u64, u64) {
        (self.frames, self.skipped)
    }
}

impl Node for ColourNode {
    fn name(&self) -> &str {
        "vision_colour"
    }

    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        self.ports = Some(ColourPorts {
            frames: s.subscribe_slice::<topic::CameraFrame>(Trigger::Wake)?,
            features: s.subscribe::<topic::LidarFeatures>(Trigger::Poll)?,
            nav: NavPorts::setup(s)?,
            out: s.publish::<topic::Colours>()?,
        });
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let Some(ColourPorts { frames, features, nav, out }) = self.ports else {
            return Err("vision colour node not set up".into());
        };
        nav.read(ctx, &mut self.nav);
        if let Some(f) = ctx.latest(&features) {
            self.features = f;
        }
        let mut publish = false;
        let (cam, params, margin, max_range) = (&self.cam, &self.params, &self.margin, self.max_range_m);
        let (nav_source, feats, votes, done, skipped, locator) =
            (&mut self.nav, &self.features, &mut self.out, &mut self.frames, &mut self.skipped, &mut self.locator);
        ctx.read_slice(&frames, |meta, pixels| {
            let Some(pose) = frame_pose(nav_source, meta).filter(|_| usable(meta, pixels, cam.calib())) else {
                *skipped += 1;
                return;
            };
            let img = RgbImage { width: meta.width, height: meta.height, data: pixels };
            let t = cam.world_from_optical(&pose);
            votes.stamp = meta.stamp;
            votes.votes.clear();
            for f in feats.features.iter() {
                let c = [f.position.x, f.position.y];
                if (c[0] - pose.x).hypot(c[1] - pose.y) > max_range {
                    continue;
                }
                let width = f.extent[0].max(f.extent[1]).max(0.3) as f64;
                let e = ObjectExtent { centre: c, base_m: 0.0, height_m: f.height.max(0.3) as f64, width_m: width };
                let (Some(search), Some(expected)) = (
                    feature_window(cam, &t, &e, margin),
                    feature_window(cam, &t, &e, &Margin { px: 1.0, ..Margin::NONE }),
                ) else {
                    continue;
                };
                let sigma = 0.5 * (search.width() - expected.width()).max(2) as f64;
                let Some(w) = locator.locate(&img, &search, expected.width(), expected.height(), sigma, params) else {
                    continue;
                };
                let vote = classify(&img, &w, params);
                if vote.colour == Colour::Unknown {
                    continue;
                }
                let v = ColourVote {
                    feature_id: f.id,
                    colour: vote.colour,
                    confidence: vote.confidence,
                    u: 0.5 * (w.x0 + w.x1) as f32,
                    v: 0.5 * (w.y0 + w.y1) as f32,
                };
                if votes.votes.push(v).is_err() {
                    break;
                }
            }
            *done += 1;
            publish = true;
        });
        if publish {
            ctx.publish(&out, &self.out);
        }
        Ok(())
    }
}

/// The light buoy's LED panels as the design gives them: how high and how large. Where the
/// buoy is comes at run time, on `mission/light_target`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PanelDesign {
    /// Height of the panels' centre above the water, m.
    pub z_m: f64,
    /// A panel's width and height, m.
    pub size_m: [f64; 2],
}

impl Default for PanelDesign {
    /// The RobotX (VRX) light buoy: 0.19 x 0.39 m panels centred 1.3 m above the water.
    fn default() -> Self {
        Self { z_m: 1.3, size_m: [0.19, 0.39] }
    }
}

/// The light buoy's sequence: the panel's colour each frame, Algorithm 2 over the frames. It
/// watches the buoy the mission names on `mission/light_target` and idles while there is none;
/// a target moved by more than `retarget_m` (another buoy) starts Algorithm 2 afresh.
pub struct LightNode {
    cam: CameraModel,
    design: PanelDesign,
    target: Option<[f64; 2]>,
    nav: NavSource,
    algo: LightSequence,
    ports: Option<LightPorts>,
    frames: u64,
}

#[derive(Clone, Copy)]
struct LightPorts {
    frames: SliceInput<topic::CameraFrame>,
    nav: NavPorts,
    target: Input<topic::LightTarget>,
    out: Output<topic::LightSequence>,
}

/// A target this far from the last starts the sequence again, m.
const RETARGET_M: f64 = 3.0;

impl LightNode {
    /// A node watching panels of `design` with the camera `calib`.
    pub fn new(calib: CameraCalib, design: PanelDesign) -> Self {
        Self {
            cam: CameraModel::new(calib),
            design,
            target: None,
            nav: NavSource::new(),
            algo: LightSequence::new(SequenceParams::default(), LedThresholds::default()),
            ports: None,
            frames: 0,
        }
    }

    /// Algorithm 2's state.
    pub fn sequence(&self) -> &LightSequence {
        &self.algo
    }

    /// Frames looked at (a target known, a pose, an RGB frame of the calibrated size).
    pub fn frames(&self) -> u64 {
        self.frames
    }
}

impl Node for LightNode {
    fn name(&self) -> &str {
        "vision_light"
    }

    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        self.ports = Some(LightPorts {
            frames: s.subscribe_slice::<topic::CameraFrame>(Trigger::Wake)?,
            nav: NavPorts::setup(s)?,
            target: s.subscribe::<topic::LightTarget>(Trigger::Poll)?,
            out: s.publish::<topic::LightSequence>()?,
        });
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let Some(LightPorts { frames, nav, target, out }) = self.ports else {
            return Err("vision light node not set up".into());
        };
        nav.read(ctx, &mut self.nav);
        if let Some(t) = ctx.latest(&target) {
            let p = [t.position.x, t.position.y];
            let valid = t.valid && p.iter().all(|v| v.is_finite());
            match (self.target, valid) {
                (_, false) => self.target = None,
                (Some(old), true) if (old[0] - p[0]).hypot(old[1] - p[1]) <= RETARGET_M => self.target = Some(p),
                (_, true) => {
                    self.algo = LightSequence::new(SequenceParams::default(), LedThresholds::default());
                    self.target = Some(p);
                }
            }
        }
        let Some(centre) = self.target else {
            // Nothing to watch: the frames are let go unread.
            ctx.read_slice(&frames, |_, _| {});
            return Ok(());
        };
        let mut reports = Vec::new();
        let (cam, design, nav_source, algo, looked) =
            (&self.cam, self.design, &mut self.nav, &mut self.algo, &mut self.frames);
        ctx.read_slice(&frames, |meta, pixels| {
            let Some(pose) = frame_pose(nav_source, meta).filter(|_| usable(meta, pixels, cam.calib())) else { return };
            let t = cam.world_from_optical(&pose);
            let [w, h] = design.size_m;
            let e = ObjectExtent { centre, base_m: design.z_m - 0.5 * h, height_m: design.z_m + 0.5 * h, width_m: 0.6 };
            let (Some(window), Some(face)) = (
                feature_window(cam, &t, &e, &Margin::default()),
                feature_window(cam, &t, &ObjectExtent { width_m: w, ..e }, &Margin::NONE),
            ) else {
                return;
            };
            *looked += 1;
            let img = RgbImage { width: meta.width, height: meta.height, data: pixels };
            let (colour, _) = led_colour(&img, &window, face.area() as f64, algo.thresholds());
            if let Some(r) = algo.observe(meta.stamp, colour) {
                reports.push(LightMsg {
                    stamp: meta.stamp,
                    colours: r.colours,
                    complete: true,
                    confidence: r.confidence,
                });
            }
        });
        for r in &reports {
            ctx.publish(&out, r);
        }
        Ok(())
    }
}

/// The dock's placards: decoded symbols on `perception/placards`, an empty list when it
/// abstains, each with its body-frame bearing for the mission to pick the bay by. It looks at
/// frames at most `rate_hz` a second (the paper's ran at 2); a message for each frame looked at.
pub struct PlacardNode {
    cam: CameraModel,
    detector: PlacardDetector,
    period_ns: i64,
    next_ns: i64,
    found: Vec<Placard>,
    ports: Option<(SliceInput<topic::CameraFrame>, Output<topic::Placards>)>,
    out: Box<PlacardDetections>,
    frames: u64,
    skipped: u64,
}

impl PlacardNode {
    /// A node for the camera `calib`, looking at up to `rate_hz` frames a second (at least
    /// 0.1; `f64::INFINITY`: every frame).
    pub fn new(calib: CameraCalib, params: PlacardParams, rate_hz: f64) -> Self {
        let period_s = 1.0 / rate_hz.max(0.1);
        Self {
            cam: CameraModel::new(calib),
            detector: PlacardDetector::new(params),
            // Less a microsecond, so frames stamped at exactly the period are all taken.
            period_ns: ((period_s * 1e9) as i64).saturating_sub(1_000).max(0),
            next_ns: i64::MIN,
            found: Vec::new(),
            ports: None,
            out: Box::default(),
            frames: 0,
            skipped: 0,
        }
    }

    /// Frames looked at, and frames skipped (not an RGB frame of the calibrated size; frames
    /// between two looks are not counted).
    pub fn counts(&self) -> (u64, u64) {
        (self.frames, self.skipped)
    }
}

impl Node for PlacardNode {
    fn name(&self) -> &str {
        "vision_placards"
    }

    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        self.ports = Some((s.subscribe_slice::<topic::CameraFrame>(Trigger::Wake)?, s.publish::<topic::Placards>()?));
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let Some((frames, out)) = self.ports else { return Err("vision placard node not set up".into()) };
        let mut publish = false;
        let (cam, detector, found) = (&self.cam, &mut self.detector, &mut self.found);
        let (done, skipped, msg) = (&mut self.frames, &mut self.skipped, &mut self.out);
        let (period, next) = (self.period_ns, &mut self.next_ns);
        ctx.read_slice(&frames, |meta, pixels| {
            if meta.stamp.nanos() < *next {
                return;
            }
            *next = meta.stamp.nanos().saturating_add(period);
            if !usable(meta, pixels, cam.calib()) {
                *skipped += 1;
                return;
            }
            detector.detect(&RgbImage { width: meta.width, height: meta.height, data: pixels }, found);
            msg.stamp = meta.stamp;
            msg.frame_seq = meta.seq;
            msg.detections.clear();
            for p in found.iter() {
                let [x0, y0, x1, y1] = p.bbox;
                let d = PlacardDetection {
                    shape: p.shape,
                    confidence: p.confidence,
                    bbox: [x0, y0, x1 - x0 + 1, y1 - y0 + 1],
                    bearing: bearing_of(cam, p.centre),
                };
                if msg.detections.push(d).is_err() {
                    break;
                }
            }
            *done += 1;
            publish = true;
        });
        if publish {
            ctx.publish(&out, &self.out);
        }
        Ok(())
    }
}

/// Body-frame bearing (from +x, counter-clockwise) of pixel `centre`.
fn bearing_of(cam: &CameraModel, centre: [f32; 2]) -> f32 {
    let iso = cam.calib().body_from_optical();
    let ray = iso.apply(cam.calib().ray_optical(centre[0] as f64, centre[1] as f64));
    let o = iso.apply([0.0; 3]);
    (ray[1] - o[1]).atan2(ray[0] - o[0]) as f32
}
