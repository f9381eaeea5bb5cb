//! Perception outputs: features, colours, obstacles, gates, placards, the light sequence,
//! acoustic bearings and the pinger estimate.

use crate::fixed::FixedVec;
use crate::geo::{Point2, Pose2};
use crate::time::Stamp;
use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Most features in one list.
pub const MAX_FEATURES: usize = 256;
/// Most obstacles in one list.
pub const MAX_OBSTACLES: usize = 256;
/// Most vertices of one obstacle polygon.
pub const MAX_POLYGON: usize = 24;
/// Most gates in one list.
pub const MAX_GATES: usize = 16;

/// Object colour classes of the RobotX course.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub enum Colour {
    /// Not (yet) decided.
    #[default]
    Unknown,
    /// Red.
    Red,
    /// Green.
    Green,
    /// Orange.
    Orange,
    /// Yellow.
    Yellow,
    /// Blue.
    Blue,
    /// White.
    White,
    /// Black.
    Black,
}

/// An object Algorithm 1 detected in the local ENU frame (`perception/features`).
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct Feature {
    /// Stable id of Algorithm 1's persistent cluster.
    pub id: u32,
    /// Last time it was seen, ns.
    pub stamp: Stamp,
    /// Centroid, ENU m.
    pub position: Point2,
    /// Centroid height above the water, m.
    pub z: f32,
    /// Bounding-box extent along east, north, up, m.
    pub extent: [f32; 3],
    /// Highest point above the water, m.
    pub height: f32,
    /// Points in the cluster.
    pub point_count: u32,
    /// Mean lidar intensity of the cluster, 0..255.
    pub mean_intensity: f32,
    /// Persistence lifetime (Algorithm 1's K).
    pub hits: u32,
    /// Decided colour.
    pub colour: Colour,
    /// Confidence in `colour`, 0..1.
    pub colour_confidence: f32,
    /// Confidence that this is a real object, 0..1.
    pub confidence: f32,
}

/// Features of one lidar cycle, on `perception/features`.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct FeatureList {
    /// Time of the data the list was made from, ns.
    pub stamp: Stamp,
    /// The features.
    pub features: FixedVec<Feature, MAX_FEATURES>,
}

/// An object the tracker follows across lidar cycles, in the local ENU frame
/// (`tracking/features`). Its `id` is the track's and outlives the lidar's clusters, which may
/// split, merge or be renumbered under it; `feature_id` is the cluster last associated.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct Track {
    /// The track's id.
    pub id: u32,
    /// The `perception/features` id last associated with it.
    pub feature_id: u32,
    /// Last time it was seen, ns.
    pub stamp: Stamp,
    /// Smoothed position, ENU m.
    pub position: Point2,
    /// Centroid height above the water at the last sighting, m.
    pub z: f32,
    /// Bounding-box extent along east, north, up at the last sighting, m.
    pub extent: [f32; 3],
    /// Highest point above the water at the last sighting, m.
    pub height: f32,
    /// Lidar cycles it was seen in.
    pub hits: u32,
    /// Decided colour.
    pub colour: Colour,
    /// Confidence in `colour`, 0..1.
    pub colour_confidence: f32,
    /// Confidence that this is a real object, 0..1.
    pub confidence: f32,
}

/// The tracks of one cycle, on `tracking/features`.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct TrackList {
    /// Time of the lidar data of the cycle, ns.
    pub stamp: Stamp,
    /// The tracks, the most seen first.
    pub tracks: FixedVec<Track, MAX_FEATURES>,
}

/// One colour vote for a feature, made by back-projecting it into a camera image.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct ColourVote {
    /// The feature voted on (`perception/features` id).
    pub feature_id: u32,
    /// The colour seen.
    pub colour: Colour,
    /// Confidence, 0..1.
    pub confidence: f32,
    /// Pixel column of the projected centroid.
    pub u: f32,
    /// Pixel row of the projected centroid.
    pub v: f32,
}

/// Colour votes from one camera frame, on `perception/colours`.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct ColourVotes {
    /// The image's stamp, ns.
    pub stamp: Stamp,
    /// The votes.
    pub votes: FixedVec<ColourVote, MAX_FEATURES>,
}

/// An obstacle: the buffered convex hull of a tracked feature's recent positions.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct Obstacle {
    /// Stable obstacle id.
    pub id: u32,
    /// The tracked feature it comes from.
    pub feature_id: u32,
    /// Counter-clockwise polygon vertices (hull plus buffer), ENU m.
    pub polygon: FixedVec<Point2, MAX_POLYGON>,
    /// How far the track's hull was grown: the object's half-size plus the buffer, m (the
    /// buffer smaller than configured where a passage had to stay open). The helm's sweep check
    /// draws the polygon back in by it to find the object.
    pub buffer_m: f32,
    /// Colour of the feature.
    pub colour: Colour,
}

/// All obstacles, on `tracking/obstacles`, every obstacle-manager cycle.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct ObstacleList {
    /// Time, ns.
    pub stamp: Stamp,
    /// The live obstacles.
    pub obstacles: FixedVec<Obstacle, MAX_OBSTACLES>,
    /// Ids resolved (retired) since the previous list.
    pub resolved: FixedVec<u32, 32>,
}

/// A gate: a pair of buoys to pass between.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct Gate {
    /// Stable gate id.
    pub id: u32,
    /// Buoy to be left on the port side when passing in `direction`, ENU m.
    pub left: Point2,
    /// Buoy to be left to starboard, ENU m.
    pub right: Point2,
    /// Track id of the left buoy.
    pub left_id: u32,
    /// Track id of the right buoy.
    pub right_id: u32,
    /// Colour of the left buoy.
    pub left_colour: Colour,
    /// Colour of the right buoy.
    pub right_colour: Colour,
    /// ENU yaw of the passing direction (perpendicular to the gate line), rad.
    pub direction: f64,
    /// Confidence, 0..1.
    pub confidence: f32,
}

/// Recognised gates, on `tracking/gates`.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct GateList {
    /// Time, ns.
    pub stamp: Stamp,
    /// The gates.
    pub gates: FixedVec<Gate, MAX_GATES>,
}

/// Dock placard symbols.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub enum Shape {
    /// Nothing decided.
    #[default]
    Unknown,
    /// Circle.
    Circle,
    /// Triangle.
    Triangle,
    /// Cross.
    Cross,
}

/// One decoded placard in an image.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct PlacardDetection {
    /// The symbol.
    pub shape: Shape,
    /// Confidence, 0..1.
    pub confidence: f32,
    /// Bounding box of the symbol: left, top, width, height, px.
    pub bbox: [u16; 4],
    /// Body-frame bearing of the symbol's centre (from +x, counter-clockwise), rad.
    pub bearing: f32,
}

/// Placards found in one frame, on `perception/placards`.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct PlacardDetections {
    /// The image's stamp, ns.
    pub stamp: Stamp,
    /// The image's sequence number.
    pub frame_seq: u64,
    /// The detections (an empty list is an abstention, not an error).
    pub detections: FixedVec<PlacardDetection, 8>,
}

/// The light buoy's colour sequence (paper Algorithm 2), on `perception/light_sequence`.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct LightSequence {
    /// Time, ns.
    pub stamp: Stamp,
    /// The colours in order; `Unknown` while not yet seen.
    pub colours: [Colour; 3],
    /// True once all three were seen after a dark gap.
    pub complete: bool,
    /// Confidence, 0..1.
    pub confidence: f32,
}

/// A bearing to the pinger from one ping, on `acoustic/bearing`.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct Bearing {
    /// Arrival time of the ping, ns.
    pub stamp: Stamp,
    /// Bearing in ENU (from East, counter-clockwise), rad.
    pub azimuth: f64,
    /// Bearing relative to the bow (from +x, counter-clockwise), rad.
    pub azimuth_body: f64,
    /// Elevation below the horizontal, rad (positive = the pinger is below the array).
    pub elevation: f64,
    /// Estimated 1-sigma error of `azimuth` (the beam's and the heading's), rad.
    pub sigma: f32,
    /// Quality 0..1 (peak-to-sidelobe of the beam pattern and SNR).
    pub quality: f32,
    /// Matched-filter SNR, dB.
    pub snr_db: f32,
    /// Ping frequency, Hz.
    pub frequency_hz: f32,
    /// Vehicle pose at the ping, ENU.
    pub vehicle: Pose2,
}

/// The fused pinger position, on `acoustic/pinger`.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct PingerEstimate {
    /// Time, ns.
    pub stamp: Stamp,
    /// Estimated position, ENU m.
    pub position: Point2,
    /// Covariance [xx, xy, yy], m^2.
    pub covariance: [f64; 3],
    /// Effective particle count (eq. 11), 0 for a least-squares estimate.
    pub n_eff: f32,
    /// Bearings fused so far.
    pub bearings: u32,
    /// True when the 95 % ellipse is under the configured size.
    pub converged: bool,
    /// Least-squares cross-check position, ENU m.
    pub cross_check: Point2,
}

/// Particles drawn from the pinger filter's posterior, on `acoustic/particles`: for the console's
/// map, to show the shape of the belief the 95 % ellipse summarises (a two-mode belief, a
/// ridge along a bearing). A systematic draw by weight, so density is probability.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct PingerParticles {
    /// Time of the last bearing fused, ns.
    pub stamp: Stamp,
    /// The filter's particle count.
    pub total: u32,
    /// The draw, ENU m.
    pub particles: FixedVec<Point2, { PingerParticles::DRAW }>,
}

impl PingerParticles {
    /// Particles in one message (8 KiB of positions).
    pub const DRAW: usize = 512;
}

/// The dock as the lidar fits it, on `perception/dock`: the pose of the dock's own frame (its
/// origin at the bays' mouth on the middle bay's axis, +x into the bays), and each bay's
/// centre and placard, numbered from the right as the boat enters.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct DockEstimate {
    /// Time of the scan it was fitted to, ns.
    pub stamp: Stamp,
    /// False until a fit passes its checks.
    pub valid: bool,
    /// The dock frame in ENU: position of its origin, yaw of its +x (into the bays).
    pub pose: Pose2,
    /// Each bay's centre, ENU m (bay 0 on the right when entering).
    pub bays: FixedVec<Point2, 4>,
    /// Each bay's placard centre, ENU m, and its height above the water.
    pub placards: FixedVec<Point2, 4>,
    /// Placard centre height, m.
    pub placard_z_m: f32,
    /// Root-mean-square distance of the fitted points to the dock's outline, m.
    pub rms_m: f32,
    /// Points the fit used.
    pub points: u32,
}
