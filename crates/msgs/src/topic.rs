//! Topics: each a name bound to one message type, defined once for every producer and consumer.
//!
//! A fixed-size topic carries one [`Message`]; a slice topic carries a [`Message`] header and a
//! slice of [`Element`]s (scans, images, audio). The marker types here are what nodes and the bus
//! are generic over: `bus.publisher::<topic::NavState>()`.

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
    /// The message type.
    type Msg: Message;
}

/// A topic of a header plus a slice of elements.
pub trait SliceTopic: Send + Sync + 'static {
    /// The name.
    const NAME: &'static str;
    /// The metadata header.
    type Meta: Message;
    /// The slice element.
    type Elem: Element;
    /// Elements a publisher reserves at first; more are allocated (power of two) when needed.
    const INITIAL_LEN: usize;
}

macro_rules! fixed_topics {
    ($($(#[$doc:meta])* $marker:ident : $msg:ty = $name:literal;)*) => {
        $(
            $(#[$doc])*
            #[derive(Debug, Clone, Copy)]
            pub struct $marker;
            impl Topic for $marker {
                const NAME: &'static str = $name;
                type Msg = $msg;
            }
        )*
    };
}

macro_rules! slice_topics {
    ($($(#[$doc:meta])* $marker:ident : $meta:ty, [$elem:ty; $len:expr] = $name:literal;)*) => {
        $(
            $(#[$doc])*
            #[derive(Debug, Clone, Copy)]
            pub struct $marker;
            impl SliceTopic for $marker {
                const NAME: &'static str = $name;
                type Meta = $meta;
                type Elem = $elem;
                const INITIAL_LEN: usize = $len;
            }
        )*
    };
}

fixed_topics! {
    /// The run's clock, once per executor step.
    Clock: crate::ClockTick = "system/clock";
    /// GPS fixes.
    Fix: crate::GpsFix = "nav/fix";
    /// Heading.
    Heading: crate::Heading = "nav/heading";
    /// Fused navigation state.
    NavState: crate::NavState = "nav/state";
    /// Lidar features (Algorithm 1's output).
    LidarFeatures: crate::FeatureList = "perception/features";
    /// Colour votes from the camera.
    Colours: crate::ColourVotes = "perception/colours";
    /// Placard detections.
    Placards: crate::PlacardDetections = "perception/placards";
    /// The light-buoy sequence.
    LightSequence: crate::LightSequence = "perception/light_sequence";
    /// Acoustic bearings.
    Bearing: crate::Bearing = "acoustic/bearing";
    /// The pinger estimate.
    Pinger: crate::PingerEstimate = "acoustic/pinger";
    /// Tracked features.
    Tracks: crate::FeatureList = "tracking/features";
    /// Obstacles (buffered hulls).
    Obstacles: crate::ObstacleList = "tracking/obstacles";
    /// Recognised gates.
    Gates: crate::GateList = "tracking/gates";
    /// The mission's order to the helm.
    HelmCommand: crate::HelmCommand = "helm/command";
    /// The helm's decision.
    HelmDecision: crate::HelmDecision = "helm/decision";
    /// Thrust requested by the autonomy (helm and observation mode).
    ThrustAuto: crate::ThrustCommand = "control/thrust_auto";
    /// Thrust requested by a human (OCU or shore console).
    ThrustManual: crate::ThrustCommand = "control/thrust_manual";
    /// The thrust the motor driver applies: the e-stop chain's choice among the above.
    Thrust: crate::ThrustCommand = "control/thrust";
    /// Task status.
    TaskStatus: crate::TaskStatus = "mission/status";
    /// Task reports.
    TaskReport: crate::TaskReport = "mission/report";
    /// The course announcement.
    Briefing: crate::Briefing = "mission/briefing";
    /// The light buoy to watch.
    LightTarget: crate::LightTarget = "mission/light_target";
    /// The dock as the lidar fits it.
    Dock: crate::DockEstimate = "perception/dock";
    /// Heartbeats.
    Heartbeat: crate::Heartbeat = "system/heartbeat";
    /// E-stop state.
    EStop: crate::EStop = "system/estop";
    /// Executor statistics per node.
    Health: crate::NodeHealth = "system/health";
    /// Simulator ground truth: the boat's true state.
    TruthNav: crate::NavState = "sim/truth_nav";
    /// Simulator ground truth: every course object.
    TruthObjects: crate::TruthObjects = "sim/objects";
    /// Simulator ground truth: hull contacts.
    Contacts: crate::SimContact = "sim/contacts";
    /// Simulator ground truth: what each lidar scan hit.
    LidarHits: crate::LidarHits = "sim/lidar_hits";
}

slice_topics! {
    /// Lidar rotations: up to ~130k points each.
    LidarScan: crate::LidarScanMeta, [crate::LidarPoint; 32_768] = "sensors/lidar";
    /// Camera images (bytes).
    CameraFrame: crate::CameraFrameMeta, [u8; 1280 * 720 * 3] = "sensors/camera";
    /// Hydrophone blocks (interleaved int16).
    Hydrophones: crate::HydrophoneBlockMeta, [i16; 4 * 25_000] = "sensors/hydrophones";
    /// The helm's combined objective grid (f32 utilities).
    HelmGrid: crate::HelmGridMeta, [f32; 360 * 21] = "helm/grid";
}

/// Calls `$m!(fixed Marker)` or `$m!(slice Marker)` for every topic of the stack, so code that
/// handles "every topic" (the recorder, replay, the CLI) cannot forget one.
#[macro_export]
macro_rules! for_each_topic {
    ($m:ident) => {
        $m!(fixed Clock);
        $m!(fixed Fix);
        $m!(fixed Heading);
        $m!(fixed NavState);
        $m!(fixed LidarFeatures);
        $m!(fixed Colours);
        $m!(fixed Placards);
        $m!(fixed LightSequence);
        $m!(fixed Bearing);
        $m!(fixed Pinger);
        $m!(fixed Tracks);
        $m!(fixed Obstacles);
        $m!(fixed Gates);
        $m!(fixed HelmCommand);
        $m!(fixed HelmDecision);
        $m!(fixed ThrustAuto);
        $m!(fixed ThrustManual);
        $m!(fixed Thrust);
        $m!(fixed TaskStatus);
        $m!(fixed TaskReport);
        $m!(fixed Briefing);
        $m!(fixed LightTarget);
        $m!(fixed Dock);
        $m!(fixed Heartbeat);
        $m!(fixed EStop);
        $m!(fixed Health);
        $m!(fixed TruthNav);
        $m!(fixed TruthObjects);
        $m!(fixed Contacts);
        $m!(fixed LidarHits);
        $m!(slice LidarScan);
        $m!(slice CameraFrame);
        $m!(slice Hydrophones);
        $m!(slice HelmGrid);
    };
}

/// Every topic name, in [`for_each_topic!`] order.
pub fn all_names() -> Vec<&'static str> {
    let mut v = Vec::new();
    macro_rules! push {
        (fixed $t:ident) => {
            v.push(<$t as Topic>::NAME)
        };
        (slice $t:ident) => {
            v.push(<$t as SliceTopic>::NAME)
        };
    }
    for_each_topic!(push);
    v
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
