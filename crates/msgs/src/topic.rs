//! Topics: each a name bound to one message type, defined once for every producer and consumer.
//!
//! A fixed-size topic carries one [`Message`]; a slice topic carries a [`Message`] header and a
//! slice of [`Element`]s (scans, images, audio). The marker types here are what nodes and the bus
//! are generic over: `bus.publisher::<topic::NavState>()`.
//!
//! [`TABLE`] is the one place a topic is defined: name, type, queue depth and writer. The writer
//! is the stack's node for it; in simulation the simulator (`sim`) stands in for the drivers
//! (`gps`, `velodyne`, `camera`, `hydrophones`) and a test harness may stand in for any node,
//! but never beside it: the executors refuse a second writer of a topic at set-up.

use core::fmt::Debug;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use schemars::JsonSchema;
use serde::Serialize;
use serde::de::DeserializeOwned;

/// A fixed-size message: plain data that can live in shared memory and be logged as JSON.
pub trait Message:
    ZeroCopySend + Copy + Debug + Default + PartialEq + Serialize + DeserializeOwned + JsonSchema + Send + Sync + 'static
{
}
impl<T> Message for T where
    T: ZeroCopySend
        + Copy
        + Debug
        + Default
        + PartialEq
        + Serialize
        + DeserializeOwned
        + JsonSchema
        + Send
        + Sync
        + 'static
{
}

/// An element of a slice payload: plain old data with no padding, so it is its own byte image.
pub trait Element: ZeroCopySend + bytemuck::Pod + Debug + Default + PartialEq + Send + Sync + 'static {}
impl<T> Element for T where T: ZeroCopySend + bytemuck::Pod + Debug + Default + PartialEq + Send + Sync + 'static {}

/// A topic of fixed-size messages.
pub trait Topic: Send + Sync + 'static {
    /// The name (also the iceoryx2 service name below the run's prefix and the MCAP topic).
    const NAME: &'static str;
    /// Subscriber queue depth: how many unread messages a subscriber keeps before the oldest is
    /// lost (and counted). Rate times the longest a reader may fall behind.
    const DEPTH: usize;
    /// The one node allowed to write it (the executor refuses a second writer).
    const WRITER: &'static str;
    /// The message type.
    type Msg: Message;
}

/// A topic of a header plus a slice of elements.
pub trait SliceTopic: Send + Sync + 'static {
    /// The name.
    const NAME: &'static str;
    /// Subscriber queue depth (samples).
    const DEPTH: usize;
    /// The one node allowed to write it.
    const WRITER: &'static str;
    /// The metadata header.
    type Meta: Message;
    /// The slice element.
    type Elem: Element;
    /// Elements a publisher reserves at first; more are allocated (power of two) when needed.
    const INITIAL_LEN: usize;
}

/// What the table says of a topic: everything a tool needs without the type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TopicInfo {
    /// The name.
    pub name: &'static str,
    /// True for a slice topic.
    pub slice: bool,
    /// The message (or slice header) type's name.
    pub msg: &'static str,
    /// Subscriber queue depth.
    pub depth: usize,
    /// The node that writes it.
    pub writer: &'static str,
}

/// The topic table: every topic of the stack, once. Each line gives the marker type, the
/// message type, the name, the subscriber queue depth and the one node allowed to write it, and
/// generates the marker, [`TABLE`] and the exported [`for_each_topic!`] that the recorder,
/// replay and codec iterate, so none of them can miss a topic.
macro_rules! topic_table {
    (
        $d:tt
        fixed {
            $($(#[$fdoc:meta])* $fm:ident : $fmsg:ty = $fname:literal, depth $fdepth:literal, writer $fw:literal;)*
        }
        slice {
            $($(#[$sdoc:meta])* $sm:ident : $smeta:ty, [$selem:ty; $slen:expr] = $sname:literal, depth $sdepth:literal, writer $sw:literal;)*
        }
    ) => {
        $(
            $(#[$fdoc])*
            #[derive(Debug, Clone, Copy)]
            pub struct $fm;
            impl Topic for $fm {
                const NAME: &'static str = $fname;
                const DEPTH: usize = $fdepth;
                const WRITER: &'static str = $fw;
                type Msg = $fmsg;
            }
        )*
        $(
            $(#[$sdoc])*
            #[derive(Debug, Clone, Copy)]
            pub struct $sm;
            impl SliceTopic for $sm {
                const NAME: &'static str = $sname;
                const DEPTH: usize = $sdepth;
                const WRITER: &'static str = $sw;
                type Meta = $smeta;
                type Elem = $selem;
                const INITIAL_LEN: usize = $slen;
            }
        )*

        /// Every topic of the stack, in table order.
        pub const TABLE: &[TopicInfo] = &[
            $(TopicInfo { name: $fname, slice: false, msg: stringify!($fmsg), depth: $fdepth, writer: $fw },)*
            $(TopicInfo { name: $sname, slice: true, msg: stringify!($smeta), depth: $sdepth, writer: $sw },)*
        ];

        /// Calls `$m!(fixed Marker)` or `$m!(slice Marker)` for every topic of the table, so
        /// code that handles "every topic" (the recorder, replay, the codec) cannot forget one.
        #[macro_export]
        macro_rules! for_each_topic {
            ($d m:ident) => {
                $( $d m!(fixed $fm); )*
                $( $d m!(slice $sm); )*
            };
        }
    };
}

topic_table! {
    $
    fixed {
    /// The run's clock, once per executor step.
    Clock: crate::ClockTick = "system/clock", depth 8, writer "executor";
    /// GPS fixes.
    Fix: crate::GpsFix = "nav/fix", depth 64, writer "gps";
    /// Heading.
    Heading: crate::Heading = "nav/heading", depth 64, writer "gps";
    /// Fused navigation state.
    NavState: crate::NavState = "nav/state", depth 64, writer "nav";
    /// Lidar features (Algorithm 1's output; ids are its persistent clusters').
    LidarFeatures: crate::FeatureList = "perception/features", depth 16, writer "lidar";
    /// Colour votes from the camera.
    Colours: crate::ColourVotes = "perception/colours", depth 16, writer "vision_colour";
    /// Placard detections.
    Placards: crate::PlacardDetections = "perception/placards", depth 64, writer "vision_placards";
    /// The light-buoy sequence.
    LightSequence: crate::LightSequence = "perception/light_sequence", depth 64, writer "vision_light";
    /// Acoustic bearings.
    Bearing: crate::Bearing = "acoustic/bearing", depth 64, writer "acoustic_bearing";
    /// The pinger estimate.
    Pinger: crate::PingerEstimate = "acoustic/pinger", depth 64, writer "acoustic_pinger";
    /// A draw of the pinger filter's particles (for the console).
    PingerParticles: crate::PingerParticles = "acoustic/particles", depth 16, writer "acoustic_pinger";
    /// Tracked objects (ids are the tracker's, not the lidar's).
    Tracks: crate::TrackList = "tracking/features", depth 16, writer "tracking";
    /// Obstacles (buffered hulls).
    Obstacles: crate::ObstacleList = "tracking/obstacles", depth 16, writer "tracking";
    /// Recognised gates.
    Gates: crate::GateList = "tracking/gates", depth 16, writer "tracking";
    /// The mission's order to the helm.
    HelmCommand: crate::HelmCommand = "helm/command", depth 64, writer "mission";
    /// The helm's decision.
    HelmDecision: crate::HelmDecision = "helm/decision", depth 64, writer "helm";
    /// Thrust requested by the autonomy (helm and observation mode).
    ThrustAuto: crate::ThrustCommand = "control/thrust_auto", depth 64, writer "helm";
    /// Thrust requested by a human (OCU or shore console).
    ThrustManual: crate::ThrustCommand = "control/thrust_manual", depth 64, writer "ocu";
    /// The thrust the motor driver applies: the e-stop chain's choice among the above.
    Thrust: crate::ThrustCommand = "control/thrust", depth 64, writer "estop_chain";
    /// The motor controller's telemetry and link health.
    Motors: crate::MotorTelemetry = "drivers/motors", depth 64, writer "roboteq";
    /// Task status.
    TaskStatus: crate::TaskStatus = "mission/status", depth 64, writer "mission";
    /// Task reports.
    TaskReport: crate::TaskReport = "mission/report", depth 64, writer "mission";
    /// The course announcement.
    Briefing: crate::Briefing = "mission/briefing", depth 64, writer "shore_link";
    /// The light buoy to watch.
    LightTarget: crate::LightTarget = "mission/light_target", depth 64, writer "mission";
    /// The dock as the lidar fits it.
    Dock: crate::DockEstimate = "perception/dock", depth 64, writer "dock";
    /// Heartbeats.
    Heartbeat: crate::Heartbeat = "system/heartbeat", depth 64, writer "shore_link";
    /// E-stop state.
    EStop: crate::EStop = "system/estop", depth 64, writer "ocu";
    /// The shore console's e-stop, from the commands the shore gate accepted.
    ShoreEStop: crate::EStop = "shore/estop", depth 64, writer "shore_gate";
    /// The shore console's thrust in manual mode (zero once the link is lost).
    ShoreThrust: crate::ThrustCommand = "shore/thrust", depth 64, writer "shore_gate";
    /// Executor statistics per node.
    Health: crate::NodeHealth = "system/health", depth 64, writer "executor";
    /// Supervision events: a node panicked, restarted, stalled, recovered, was given up.
    Events: crate::NodeEvent = "system/events", depth 64, writer "supervisor";
    /// Simulator ground truth: the boat's true state.
    TruthNav: crate::NavState = "sim/truth_nav", depth 64, writer "sim";
    /// Simulator ground truth: every course object.
    TruthObjects: crate::TruthObjects = "sim/objects", depth 16, writer "sim";
    /// Simulator ground truth: hull contacts.
    Contacts: crate::SimContact = "sim/contacts", depth 64, writer "sim";
    /// The judge's scorecard (test harnesses only, as all of `sim/*`).
    Score: crate::SimScore = "sim/score", depth 16, writer "sim";
    /// Simulator ground truth: what each lidar scan hit.
    LidarHits: crate::LidarHits = "sim/lidar_hits", depth 16, writer "sim";
    }
    slice {
    /// Lidar rotations. 65,536 points reserved (1.5 MiB a sample): an HDL-32E turn at 10 Hz is
    /// about 44,000; a larger one grows the publisher's segment (power of two).
    LidarScan: crate::LidarScanMeta, [crate::LidarPoint; 65_536] = "sensors/lidar", depth 4, writer "velodyne";
    /// Camera images (bytes).
    CameraFrame: crate::CameraFrameMeta, [u8; 1280 * 720 * 3] = "sensors/camera", depth 4, writer "camera";
    /// Hydrophone blocks (interleaved int16).
    Hydrophones: crate::HydrophoneBlockMeta, [i16; 4 * 25_000] = "sensors/hydrophones", depth 4, writer "hydrophones";
    /// The helm's combined objective grid (f32 utilities).
    HelmGrid: crate::HelmGridMeta, [f32; 360 * 21] = "helm/grid", depth 4, writer "helm";
    }
}

/// Every topic name, in table order.
pub fn all_names() -> Vec<&'static str> {
    TABLE.iter().map(|t| t.name).collect()
}

/// The table's entry for `name`.
pub fn info(name: &str) -> Option<&'static TopicInfo> {
    TABLE.iter().find(|t| t.name == name)
}

#[cfg(test)]
mod tests {
    #[test]
    fn names_are_unique_and_well_formed() {
        let names = super::all_names();
        let mut sorted = names.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), names.len(), "duplicate topic name");
        for n in names {
            assert!(
                n.split('/').count() == 2 && n.bytes().all(|b| b.is_ascii_lowercase() || b == b'/' || b == b'_'),
                "{n}"
            );
        }
    }
}
