//! The onboard stack as one set of nodes: navigation, perception (lidar, dock fit, colours, placards, the
//! light sequence, acoustics), tracking, the mission, the helm and the e-stop chain. The same
//! set runs under LockStep against the simulator and, on the boat, under Realtime.
//!
//! It is built from the judges' announcement and the team's configuration only: the builder
//! takes a [`Briefing`], never a course, so no node can be made from an object's position.

use anyhow::{Context as _, Result};
use robotx_bus::{Node, NodeFactory};
use robotx_calib::Calibration;
use robotx_config::Config as _;
use robotx_msgs::Briefing;
use std::time::Duration;

/// Which sensors the boat has (their nodes are built only for these).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sensors {
    /// The lidar.
    pub lidar: bool,
    /// The camera.
    pub camera: bool,
    /// The hydrophones.
    pub hydrophones: bool,
}

/// The team's configuration of the stack.
#[derive(Clone, Debug)]
pub struct StackConfig {
    /// Algorithm 1.
    pub lidar: robotx_lidar::LidarConfig,
    /// The dock fitter.
    pub dock: robotx_lidar::DockConfig,
    /// The acoustic nodes; a frequency left unset is the announced one.
    pub acoustic: robotx_acoustic::AcousticConfig,
    /// True when `acoustic` came from a file (then its frequency, even unset, is kept).
    pub acoustic_from_file: bool,
    /// The helm.
    pub helm: robotx_helm::HelmConfig,
    /// The mission plan.
    pub plan: robotx_mission::MissionPlan,
    /// The sensors' calibration.
    pub calib: Calibration,
    /// Which sensors there are.
    pub sensors: Sensors,
    /// Placard frames looked at per second (the paper's 2).
    pub placard_rate_hz: f64,
}

impl StackConfig {
    /// The embedded defaults for every part, with all sensors.
    pub fn embedded() -> Result<Self> {
        Ok(Self {
            lidar: robotx_lidar::LidarConfig::default(),
            dock: robotx_lidar::DockConfig::default(),
            acoustic: robotx_acoustic::AcousticConfig::default(),
            acoustic_from_file: false,
            helm: robotx_helm::HelmConfig::from_toml_str(robotx_helm::HELM_TOML)?,
            plan: robotx_mission::MissionPlan::from_toml_str(robotx_mission::DEFAULT_TOML)?,
            calib: Calibration::wamv()?,
            sensors: Sensors { lidar: true, camera: true, hydrophones: true },
            placard_rate_hz: 2.0,
        })
    }
}

/// Every onboard node for a course announced as `brief`, in the order they should be added.
pub fn nodes(brief: &Briefing, cfg: &StackConfig) -> Result<Vec<Box<dyn Node>>> {
    factories(brief, cfg)?.into_iter().map(|mut f| f().map_err(anyhow::Error::msg)).collect()
}

/// Every onboard node as a factory, in the order they should be added: Realtime's supervisor
/// calls one again for a fresh instance after its node panics
/// ([`robotx_bus::Realtime::add_restartable`]). Each node's first instance is made here, so a
/// configuration that cannot make one fails before the run, not at a restart; a factory's first
/// call hands that instance over, later calls make fresh ones.
pub fn factories(brief: &Briefing, cfg: &StackConfig) -> Result<Vec<NodeFactory>> {
    fn make<N: Node + 'static>(mut f: impl FnMut() -> Result<N> + Send + 'static) -> Result<NodeFactory> {
        let mut first = Some(f()?);
        Ok(Box::new(move || {
            let n = match first.take() {
                Some(n) => n,
                None => f().map_err(|e| format!("{e:#}"))?,
            };
            Ok(Box::new(n) as Box<dyn Node>)
        }))
    }
    let origin = brief.origin;
    let boundary = brief.boundary_m();
    let mut v: Vec<NodeFactory> = Vec::new();
    // Fixes made local with the origin the judges announce.
    v.push(make(move || Ok(robotx_nav::NavNode::new(origin)))?);
    let s = cfg.sensors;
    if s.lidar {
        let mut lidar = cfg.lidar.clone();
        if lidar.boundary_enu_m.is_empty() {
            lidar.boundary_enu_m = boundary.clone();
        }
        v.push(make(move || Ok(robotx_lidar::LidarNode::new(lidar.clone())?))?);
        let dock = cfg.dock.clone();
        v.push(make(move || Ok(robotx_lidar::DockNode::new(dock.clone())?))?);
        v.push(make(|| {
            Ok(robotx_tracking::TrackingNode::new(Default::default(), Default::default(), Default::default()))
        })?);
    }
    if s.camera {
        let camera = cfg.calib.camera("front").context("the front camera's calibration")?.clone();
        if s.lidar {
            let c = camera.clone();
            v.push(make(move || Ok(robotx_vision::ColourNode::new(c.clone())))?);
        }
        let (c, rate) = (camera.clone(), cfg.placard_rate_hz);
        v.push(make(move || {
            Ok(robotx_vision::PlacardNode::new(c.clone(), robotx_vision::PlacardParams::default(), rate))
        })?);
        v.push(make(move || Ok(robotx_vision::LightNode::new(camera.clone(), robotx_vision::PanelDesign::default())))?);
    }
    if s.hydrophones {
        let array = cfg.calib.hydrophone_array("t_array")?.clone();
        let mut acoustic = cfg.acoustic.clone();
        // The judges announce the pinger's frequency, as RobotX's did; without one the
        // detector searches 25-40 kHz (ten times the cost).
        if acoustic.bearing.detector.frequency_hz.is_none() && !cfg.acoustic_from_file && brief.pinger_hz > 0.0 {
            acoustic.bearing.detector.frequency_hz = Some(brief.pinger_hz);
        }
        let bearing = acoustic.bearing.clone();
        v.push(make(move || robotx_acoustic::BearingNode::new(&array, bearing.clone()).map_err(anyhow::Error::msg))?);
        let (fusion, q) = (acoustic.fusion, acoustic.min_quality);
        v.push(make(move || Ok(robotx_acoustic::PingerNode::new(fusion, &boundary, q)?))?);
    }
    let plan = cfg.plan.clone();
    v.push(make(move || Ok(robotx_mission::MissionNode::new(plan.clone(), Duration::from_millis(100))))?);
    let helm = cfg.helm;
    v.push(make(move || Ok(robotx_helm::HelmNode::new(helm, Duration::from_millis(100))?))?);
    v.push(make(|| Ok(robotx_drivers::estop::EStopChain::new(Default::default())))?);
    Ok(v)
}
