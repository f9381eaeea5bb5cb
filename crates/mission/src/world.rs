//! What the mission knows: the briefing, the boat's pose and what perception reports, as of
//! the last tick. Nothing here comes from the simulator's truth; every field is one of the
//! stack's topics.

use robotx_msgs::{
    Briefing, Colour, DockEstimate, Gate, GateList, HelmDecision, LightSequence, PingerEstimate, PlacardDetections,
    Shape, Stamp, TrackList,
};
use robotx_nav::{NavPose, NavSource};

/// A tracked object as the mission uses it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Track {
    /// The tracker's id.
    pub id: u32,
    /// Smoothed position, ENU m.
    pub position: [f64; 2],
    /// Decided colour, and the share of the votes for it.
    pub colour: Colour,
    /// Confidence in `colour`, 0..1.
    pub colour_confidence: f32,
    /// Highest point above the water, m.
    pub height: f32,
    /// Largest horizontal extent, m.
    pub size: f32,
    /// Detections so far.
    pub hits: u32,
    /// Last seen.
    pub stamp: Stamp,
}

/// One placard reading placed in the world: the ray from the camera through the symbol.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlacardRay {
    /// The frame's time.
    pub stamp: Stamp,
    /// The camera's position, ENU m.
    pub origin: [f64; 2],
    /// The ray's ENU bearing, rad.
    pub bearing: f64,
    /// The symbol read.
    pub shape: Shape,
    /// The detector's confidence.
    pub confidence: f32,
}

/// The camera's forward offset from the boat's centre, m (`data/calib/wamv.toml`).
pub const CAMERA_FORWARD_M: f64 = 0.75;
/// Placard readings kept.
const PLACARDS_KEPT: usize = 512;

/// The mission's picture of the course.
#[derive(Debug)]
pub struct World {
    /// Now.
    pub now: Stamp,
    /// The judges' announcement, once heard.
    pub briefing: Option<Briefing>,
    /// Where the navigation says the boat is.
    pub nav: NavSource,
    /// The boat's pose this tick.
    pub pose: Option<NavPose>,
    /// The tracker's newest list.
    pub tracks: Vec<Track>,
    /// The tracker's newest gates.
    pub gates: Vec<Gate>,
    /// The newest pinger estimate.
    pub pinger: Option<PingerEstimate>,
    /// The newest valid dock fit, and when the last fit (valid or not) came.
    pub dock: Option<DockEstimate>,
    /// Placard readings, oldest first.
    pub placards: Vec<PlacardRay>,
    /// Complete light sequences, oldest first.
    pub light: Vec<LightSequence>,
    /// The helm's newest decision.
    pub decision: Option<HelmDecision>,
}

impl World {
    /// An empty picture; `nav` turns fixes local.
    pub fn new(nav: NavSource) -> Self {
        Self {
            now: Stamp::ZERO,
            briefing: None,
            nav,
            pose: None,
            tracks: Vec::new(),
            gates: Vec::new(),
            pinger: None,
            dock: None,
            placards: Vec::new(),
            light: Vec::new(),
            decision: None,
        }
    }

    /// The tracker's list.
    pub fn on_tracks(&mut self, l: &TrackList) {
        self.tracks.clear();
        for f in l.tracks.iter() {
            if !(f.position.x.is_finite() && f.position.y.is_finite()) {
                continue;
            }
            self.tracks.push(Track {
                id: f.id,
                position: [f.position.x, f.position.y],
                colour: f.colour,
                colour_confidence: f.colour_confidence,
                height: f.height,
                size: f.extent[0].max(f.extent[1]),
                hits: f.hits,
                stamp: f.stamp,
            });
        }
    }

    /// The tracker's gates.
    pub fn on_gates(&mut self, g: &GateList) {
        self.gates.clear();
        self.gates.extend(g.gates.iter().copied());
    }

    /// A dock fit: kept when valid.
    pub fn on_dock(&mut self, d: &DockEstimate) {
        if d.valid && d.pose.x.is_finite() && d.pose.y.is_finite() && d.pose.yaw.is_finite() {
            self.dock = Some(*d);
        }
    }

    /// A frame's placards, each placed as a ray with the pose at the frame's time.
    pub fn on_placards(&mut self, p: &PlacardDetections) {
        let Some(pose) = self.nav.pose().map(|n| n.at(p.stamp)) else { return };
        let (s, c) = pose.yaw.sin_cos();
        let origin = [pose.x + CAMERA_FORWARD_M * c, pose.y + CAMERA_FORWARD_M * s];
        for d in p.detections.iter() {
            if d.shape == Shape::Unknown || !d.bearing.is_finite() {
                continue;
            }
            if self.placards.len() == PLACARDS_KEPT {
                self.placards.remove(0);
            }
            self.placards.push(PlacardRay {
                stamp: p.stamp,
                origin,
                bearing: pose.yaw + d.bearing as f64,
                shape: d.shape,
                confidence: d.confidence,
            });
        }
    }

    /// A light sequence: kept when complete and every colour known.
    pub fn on_light(&mut self, l: &LightSequence) {
        if l.complete && l.colours.iter().all(|c| *c != Colour::Unknown) {
            self.light.push(*l);
        }
    }

    /// The track with this id.
    pub fn track(&self, id: u32) -> Option<&Track> {
        self.tracks.iter().find(|t| t.id == id)
    }
}
