//! What the console knows of the boat: the newest of each topic that crosses the link, and the
//! boat's trail. Fed the bytes as they arrive (`robotx/<vehicle>/bus/<topic>`, the logs' JSON),
//! so the same state is built from a live link or a replayed log.

use robotx_bus::log::{FixedFormat, SliceFormat};
use robotx_link::bridge::Received;
use robotx_msgs::{
    Bearing, Briefing, CameraFrameMeta, ColourVotes, DockEstimate, EStop, FeatureList, GateList, HelmCommand,
    HelmDecision, HelmGridMeta, LightSequence, NavState, NodeEvent, NodeHealth, ObstacleList, PingerEstimate,
    PingerParticles, PlacardDetections, TaskReport, TaskStatus, ThrustCommand, TrackList, topic,
};
use std::collections::{BTreeMap, VecDeque};

/// Trail points kept (at 10 Hz, close to three hours).
pub const TRAIL: usize = 100_000;
/// Bearing lines kept on the map.
pub const BEARINGS: usize = 20;
/// Detection messages kept to find the crossing camera frame's own (15 Hz: four seconds).
pub const DETECTIONS: usize = 64;
/// Supervision events kept.
pub const EVENTS: usize = 20;
/// The window a topic's rate is measured over, s.
pub const RATE_WINDOW_S: f64 = 5.0;
/// Link latencies kept per topic.
const LATENCIES: usize = 100;

/// How one topic arrives over the link.
#[derive(Clone, Debug, Default)]
pub struct TopicLink {
    /// Messages received.
    pub count: u64,
    /// Arrival times within the last [`RATE_WINDOW_S`], console UTC ns.
    arrivals: VecDeque<i64>,
    /// The first arrival, ns.
    first_ns: Option<i64>,
    /// The newest link latencies (arrival minus the gateway's send time), ns.
    latencies: VecDeque<i64>,
}

impl TopicLink {
    fn note(&mut self, now_ns: i64, sent_ns: Option<i64>) {
        self.count += 1;
        self.first_ns.get_or_insert(now_ns);
        self.arrivals.push_back(now_ns);
        self.forget(now_ns);
        if let Some(s) = sent_ns {
            push_capped(&mut self.latencies, now_ns - s, LATENCIES);
        }
    }

    fn forget(&mut self, now_ns: i64) {
        let from = now_ns - (RATE_WINDOW_S * 1e9) as i64;
        while self.arrivals.front().is_some_and(|&t| t <= from) {
            self.arrivals.pop_front();
        }
    }

    /// Messages a second over the last [`RATE_WINDOW_S`] (or since the first, if later): falls
    /// to zero when the topic stops.
    pub fn rate_hz(&self, now_ns: i64) -> f64 {
        let Some(first) = self.first_ns else { return 0.0 };
        let from = now_ns - (RATE_WINDOW_S * 1e9) as i64;
        let n = self.arrivals.iter().filter(|&&t| t > from && t <= now_ns).count();
        let span_s = (now_ns - first.max(from)) as f64 * 1e-9;
        if span_s <= 0.0 { 0.0 } else { n as f64 / span_s }
    }

    /// Median and largest of the newest link latencies, s (`None`: no send times came).
    pub fn latency_s(&self) -> Option<(f64, f64)> {
        let mut v: Vec<i64> = self.latencies.iter().copied().collect();
        if v.is_empty() {
            return None;
        }
        v.sort_unstable();
        Some((v[v.len() / 2] as f64 * 1e-9, v[v.len() - 1] as f64 * 1e-9))
    }
}

/// The console's picture of the boat.
#[derive(Clone, Debug, Default)]
pub struct BoatState {
    /// The judges' announcement: the course's name and boundary (sent every second).
    pub briefing: Option<Briefing>,
    /// Navigation.
    pub nav: Option<NavState>,
    /// Where the boat has been (east, north), oldest first, at most [`TRAIL`].
    pub trail: VecDeque<[f64; 2]>,
    /// Tracked features.
    pub tracks: TrackList,
    /// The lidar's features of its newest scan (before tracking).
    pub features: FeatureList,
    /// Obstacle hulls.
    pub obstacles: ObstacleList,
    /// Recognised gates.
    pub gates: GateList,
    /// The pinger estimate.
    pub pinger: Option<PingerEstimate>,
    /// The newest acoustic bearings, oldest first, at most [`BEARINGS`].
    pub bearings: VecDeque<Bearing>,
    /// The dock as the lidar fits it.
    pub dock: Option<DockEstimate>,
    /// The helm's decision.
    pub decision: Option<HelmDecision>,
    /// The helm's combined objective: its metadata and the utilities, `[course][speed]`.
    pub helm_grid: Option<(HelmGridMeta, Vec<f32>)>,
    /// The motors' command.
    pub thrust: Option<ThrustCommand>,
    /// The OCU's e-stop state.
    pub estop: Option<EStop>,
    /// The shore's e-stop state, as the boat's gate holds it.
    pub shore_estop: Option<EStop>,
    /// Task status, by task.
    pub tasks: BTreeMap<String, TaskStatus>,
    /// Reports made, in order.
    pub reports: Vec<TaskReport>,
    /// Health, by node.
    pub health: BTreeMap<String, NodeHealth>,
    /// The mission's order to the helm: its waypoints, station point, gate.
    pub command: Option<HelmCommand>,
    /// A draw of the pinger filter's particles.
    pub particles: Option<PingerParticles>,
    /// The newest camera frame that crossed (the gateway thins it to 1 Hz).
    pub camera: Option<(CameraFrameMeta, Vec<u8>)>,
    /// The newest placard detections, at most [`DETECTIONS`], oldest first.
    pub placards: VecDeque<PlacardDetections>,
    /// The newest colour votes, at most [`DETECTIONS`], oldest first.
    pub colours: VecDeque<ColourVotes>,
    /// The light buoy's sequence.
    pub light: Option<LightSequence>,
    /// How each topic arrives over the link.
    pub link: BTreeMap<String, TopicLink>,
    /// The supervisor's newest events (a node panicked, restarted, stalled), at most [`EVENTS`].
    pub events: VecDeque<NodeEvent>,
    /// Messages taken.
    pub messages: u64,
    /// Messages of topics the console does not draw (yet): counted, not decoded.
    pub ignored: u64,
    /// Messages that did not decode.
    pub refused: u64,
}

impl BoatState {
    /// Takes one message off the link at `now_ns` (the console's UTC clock), noting its rate
    /// and latency.
    pub fn receive(&mut self, r: &Received, now_ns: i64) {
        self.link.entry(r.topic.clone()).or_default().note(now_ns, r.sent_ns);
        self.apply(&r.topic, &r.bytes);
    }

    /// Takes one message of `topic` (JSON bytes).
    pub fn apply(&mut self, topic_name: &str, bytes: &[u8]) {
        match self.apply_inner(topic_name, bytes) {
            Ok(true) => self.messages += 1,
            Ok(false) => self.ignored += 1,
            Err(()) => self.refused += 1,
        }
    }

    /// `Ok(false)` for a topic the console does not draw.
    fn apply_inner(&mut self, name: &str, b: &[u8]) -> Result<bool, ()> {
        fn dec<T: FixedFormat>(b: &[u8]) -> Result<T::Msg, ()> {
            T::decode(b).map_err(|_| ())
        }
        match name {
            "nav/state" => {
                let n = dec::<topic::NavState>(b)?;
                self.push_trail([n.pose.x, n.pose.y]);
                self.nav = Some(n);
            }
            "tracking/features" => self.tracks = dec::<topic::Tracks>(b)?,
            "perception/features" => self.features = dec::<topic::LidarFeatures>(b)?,
            "tracking/obstacles" => self.obstacles = dec::<topic::Obstacles>(b)?,
            "tracking/gates" => self.gates = dec::<topic::Gates>(b)?,
            "mission/briefing" => self.briefing = Some(dec::<topic::Briefing>(b)?),
            "acoustic/pinger" => self.pinger = Some(dec::<topic::Pinger>(b)?),
            "acoustic/bearing" => push_capped(&mut self.bearings, dec::<topic::Bearing>(b)?, BEARINGS),
            "perception/dock" => self.dock = Some(dec::<topic::Dock>(b)?),
            "helm/command" => self.command = Some(dec::<topic::HelmCommand>(b)?),
            "acoustic/particles" => self.particles = Some(dec::<topic::PingerParticles>(b)?),
            "sensors/camera" => {
                let (m, px) = <topic::CameraFrame as SliceFormat>::decode(b).map_err(|_| ())?;
                if m.format != robotx_msgs::PixelFormat::Rgb8
                    || m.stride != m.width * 3
                    || px.len() != m.stride as usize * m.height as usize
                {
                    return Err(());
                }
                self.camera = Some((m, px));
            }
            "perception/placards" => push_capped(&mut self.placards, dec::<topic::Placards>(b)?, DETECTIONS),
            "perception/colours" => push_capped(&mut self.colours, dec::<topic::Colours>(b)?, DETECTIONS),
            "perception/light_sequence" => self.light = Some(dec::<topic::LightSequence>(b)?),
            "system/events" => push_capped(&mut self.events, dec::<topic::Events>(b)?, EVENTS),
            "helm/decision" => self.decision = Some(dec::<topic::HelmDecision>(b)?),
            "helm/grid" => {
                let (m, g) = <topic::HelmGrid as SliceFormat>::decode(b).map_err(|_| ())?;
                if g.len() != m.courses as usize * m.speeds as usize || m.courses == 0 || m.speeds == 0 {
                    return Err(());
                }
                self.helm_grid = Some((m, g));
            }
            "control/thrust" => self.thrust = Some(dec::<topic::Thrust>(b)?),
            "system/estop" => self.estop = Some(dec::<topic::EStop>(b)?),
            "shore/estop" => self.shore_estop = Some(dec::<topic::ShoreEStop>(b)?),
            "mission/status" => {
                let s = dec::<topic::TaskStatus>(b)?;
                if s.task != robotx_msgs::TaskId::None {
                    self.tasks.insert(format!("{:?}", s.task), s);
                }
            }
            "mission/report" => self.reports.push(dec::<topic::TaskReport>(b)?),
            "system/health" => {
                let h = dec::<topic::Health>(b)?;
                self.health.insert(h.node.as_str().to_owned(), h);
            }
            _ => return Ok(false),
        }
        Ok(true)
    }

    /// Adds a point to the trail, dropping the oldest beyond [`TRAIL`].
    pub fn push_trail(&mut self, p: [f64; 2]) {
        push_capped(&mut self.trail, p, TRAIL);
    }

    /// The placard detections and colour votes made on the camera frame shown (same stamp).
    pub fn frame_detections(&self) -> (Option<&PlacardDetections>, Option<&ColourVotes>) {
        let Some((m, _)) = &self.camera else { return (None, None) };
        (
            self.placards.iter().rev().find(|p| p.stamp == m.stamp),
            self.colours.iter().rev().find(|c| c.stamp == m.stamp),
        )
    }

    /// True when either e-stop is engaged.
    pub fn estopped(&self) -> bool {
        self.estop.is_some_and(|e| e.engaged) || self.shore_estop.is_some_and(|e| e.engaged)
    }
}

/// Appends `v`, dropping the oldest so that at most `cap` stay.
fn push_capped<T>(q: &mut VecDeque<T>, v: T, cap: usize) {
    while q.len() >= cap {
        q.pop_front();
    }
    q.push_back(v);
}
