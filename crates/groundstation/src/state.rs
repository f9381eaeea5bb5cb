//! What the console knows of the boat: the newest of each topic that crosses the link, and the
//! boat's trail. Fed the bytes as they arrive (`robotx/<vehicle>/bus/<topic>`, the logs' JSON),
//! so the same state is built from a live link or a replayed log.

use robotx_bus::log::{FixedFormat, SliceFormat};
use robotx_msgs::{
    Bearing, Briefing, DockEstimate, EStop, FeatureList, GateList, HelmDecision, HelmGridMeta, NavState, NodeHealth,
    ObstacleList, PingerEstimate, TaskReport, TaskStatus, ThrustCommand, TrackList, topic,
};
use std::collections::{BTreeMap, VecDeque};

/// Trail points kept (at 10 Hz, close to three hours).
pub const TRAIL: usize = 100_000;
/// Bearing lines kept on the map.
pub const BEARINGS: usize = 20;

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
    /// Messages taken.
    pub messages: u64,
    /// Messages of topics the console does not draw (yet): counted, not decoded.
    pub ignored: u64,
    /// Messages that did not decode.
    pub refused: u64,
}

impl BoatState {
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
            "acoustic/bearing" => {
                if self.bearings.len() == BEARINGS {
                    self.bearings.pop_front();
                }
                self.bearings.push_back(dec::<topic::Bearing>(b)?);
            }
            "perception/dock" => self.dock = Some(dec::<topic::Dock>(b)?),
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
        if self.trail.len() == TRAIL {
            self.trail.pop_front();
        }
        self.trail.push_back(p);
    }

    /// True when either e-stop is engaged.
    pub fn estopped(&self) -> bool {
        self.estop.is_some_and(|e| e.engaged) || self.shore_estop.is_some_and(|e| e.engaged)
    }
}
