//! The vehicle's state as the judges' heartbeat reports it, gathered from the stack's topics.

use crate::convert::{ConvertError, task_to_proto};
use crate::proto;
use robotx_msgs::{NavState, TaskId, TaskState, TaskStatus, ThrustSource, VehicleState, compass_deg_from_yaw};

/// What a heartbeat says, kept up to date by the shore link from `nav/state`, `system/estop`,
/// `control/thrust` and `mission/status`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleStatus {
    /// The newest navigation state (position, speed, heading); `None` before the first.
    pub nav: Option<NavState>,
    /// The e-stop is engaged (`system/estop`).
    pub estop_engaged: bool,
    /// Who the e-stop chain let drive, from the last `control/thrust`; `None` before the first.
    pub thrust_source: Option<ThrustSource>,
    /// The task being attempted (`TaskId::None` between tasks).
    pub task: TaskId,
    /// The vehicle's kind.
    pub vehicle_type: proto::VehicleType,
}

impl VehicleStatus {
    /// A vehicle of `vehicle_type` that has reported nothing yet (killed, no task).
    pub fn new(vehicle_type: proto::VehicleType) -> Self {
        Self { nav: None, estop_engaged: false, thrust_source: None, task: TaskId::None, vehicle_type }
    }

    /// Killed when the e-stop is engaged or the e-stop chain drives (zero thrust), or before the
    /// chain has said anything (the safe reading); otherwise who the chain lets drive.
    pub fn state(&self) -> VehicleState {
        match (self.estop_engaged, self.thrust_source) {
            (true, _) | (_, None) | (_, Some(ThrustSource::EStop)) => VehicleState::Killed,
            (false, Some(ThrustSource::Manual)) => VehicleState::Manual,
            (false, Some(ThrustSource::Auto)) => VehicleState::Auto,
        }
    }

    /// Follows the mission's status: a task turning `Active` is the current one (an attempt
    /// starts); the current one ending (done, failed, skipped) leaves none. The mission's own
    /// status (`TaskId::None`) says nothing about attempts and is ignored.
    pub fn on_task_status(&mut self, s: &TaskStatus) {
        if s.task == TaskId::None {
            return;
        }
        match s.state {
            TaskState::Active => self.task = s.task,
            TaskState::Done | TaskState::Failed | TaskState::Skipped if self.task == s.task => self.task = TaskId::None,
            _ => {}
        }
    }

    /// The heartbeat: position through the nav state's own origin (the stack's one geodetic
    /// conversion), compass heading, speed over ground. Roll, pitch, altitude and depth are 0: a
    /// surface vehicle's nav state carries none. Refuses a non-finite nav state.
    pub fn heartbeat(&self) -> Result<proto::Heartbeat, ConvertError> {
        let state = match self.state() {
            VehicleState::Killed => proto::VehicleState::Killed,
            VehicleState::Manual => proto::VehicleState::Manual,
            VehicleState::Auto => proto::VehicleState::Auto,
        };
        let mut hb = proto::Heartbeat {
            state: state as i32,
            current_task: task_to_proto(self.task) as i32,
            vehicle_type: self.vehicle_type as i32,
            ..Default::default()
        };
        if let Some(n) = &self.nav {
            for (field, v) in [
                ("nav.pose.x", n.pose.x),
                ("nav.pose.y", n.pose.y),
                ("nav.pose.yaw", n.pose.yaw),
                ("nav.vx", n.vx),
                ("nav.vy", n.vy),
            ] {
                if !v.is_finite() {
                    return Err(ConvertError::NotFinite { field: field.into(), value: v });
                }
            }
            let (lat, lon) = n.origin.to_geodetic(n.pose.x, n.pose.y);
            if !(lat.is_finite() && lon.is_finite()) {
                return Err(ConvertError::NotFinite { field: "nav.origin".into(), value: lat + lon });
            }
            hb.latitude = lat;
            hb.longitude = lon;
            hb.speed_mps = n.speed();
            hb.heading_deg = compass_deg_from_yaw(n.pose.yaw);
        }
        Ok(hb)
    }
}
