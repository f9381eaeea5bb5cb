//! The tracking node: `perception/features` and `perception/colours` in; `tracking/features`,
//! `tracking/obstacles` and `tracking/gates` out, every lidar cycle.

use crate::gate::{GateFinder, GateParams};
use crate::obstacle::{ObstacleManager, ObstacleParams};
use crate::track::{Tracker, TrackerParams};
use robotx_bus::{BusError, Context, Input, Node, NodeError, Output, Setup, Trigger};
use robotx_msgs::{GateList, ObstacleList, TrackList, topic};

#[derive(Clone, Copy)]
struct Ports {
    features: Input<topic::LidarFeatures>,
    colours: Input<topic::Colours>,
    tracks: Output<topic::Tracks>,
    obstacles: Output<topic::Obstacles>,
    gates: Output<topic::Gates>,
}

/// Tracks, obstacles and gates on the bus.
pub struct TrackingNode {
    tracker: Tracker,
    obstacles: ObstacleManager,
    gates: GateFinder,
    ports: Option<Ports>,
    out_tracks: Box<TrackList>,
    out_obstacles: Box<ObstacleList>,
    out_gates: Box<GateList>,
}

impl TrackingNode {
    /// A node with these parameters.
    pub fn new(tracker: TrackerParams, obstacles: ObstacleParams, gates: GateParams) -> Self {
        Self {
            tracker: Tracker::new(tracker),
            obstacles: ObstacleManager::new(obstacles),
            gates: GateFinder::new(gates),
            ports: None,
            out_tracks: Box::default(),
            out_obstacles: Box::default(),
            out_gates: Box::default(),
        }
    }
}

impl Node for TrackingNode {
    fn name(&self) -> &str {
        "tracking"
    }

    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        self.ports = Some(Ports {
            features: s.subscribe::<topic::LidarFeatures>(Trigger::Wake)?,
            colours: s.subscribe::<topic::Colours>(Trigger::Poll)?,
            tracks: s.publish::<topic::Tracks>()?,
            obstacles: s.publish::<topic::Obstacles>()?,
            gates: s.publish::<topic::Gates>()?,
        });
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let Some(p) = self.ports else { return Err("tracking node not set up".into()) };
        let tracker = &mut self.tracker;
        ctx.read(&p.colours, |v| tracker.on_colours(v));
        let Some(list) = ctx.latest(&p.features) else { return Ok(()) };
        self.tracker.update(&list);
        let stamp = list.stamp;
        self.tracker.to_msg(stamp, &mut self.out_tracks);
        self.obstacles.update(self.tracker.tracks(), self.tracker.ended(), stamp, &mut self.out_obstacles);
        self.gates.update(self.tracker.tracks(), stamp, &mut self.out_gates);
        ctx.publish(&p.tracks, &self.out_tracks);
        ctx.publish(&p.obstacles, &self.out_obstacles);
        ctx.publish(&p.gates, &self.out_gates);
        Ok(())
    }
}
