//! The helm: the mission's command, the obstacle manager's obstacles and the boat's pose in;
//! a decision and a thrust command out, every tick.
//!
//! - **Autonomy** (the paper's 5.1): the goal's behavior and one [`AvoidObstacle`] per
//!   obstacle id each build their function; the solver takes the argmax of the weighted sum.
//!   A collision within the allowable time is a constraint, not only a preference: such cells
//!   are vetoed, so no weighting can trade a collision for progress. If every moving cell is
//!   vetoed the helm stops and names the obstacle.
//! - **Obstacles** are reconciled the moment a list arrives ([`Helm::on_obstacles`]): new ids
//!   spawn their behavior, known ones take the new polygon, resolved or vanished ones retire.
//!   The first tick after the list already avoids them (the 2014 strike came from a late
//!   spawn).
//! - **Observation** (5.2): the optimisation is bypassed; the boat turns in place, opposed
//!   thrust of equal force, until within the tolerance of the hold heading.
//! - **Never silent**: stale navigation, a silent obstacle manager, no command or no safe
//!   course each stop the boat with the reason in the decision.
//!
//! A steady-state tick allocates nothing: every grid and buffer is sized when it is made, and
//! a retired behavior's grid is kept for the next one.

use crate::behavior::Situation;
use crate::behavior::avoid::{AvoidObstacle, AvoidParams};
use crate::behavior::dock::{DockManoeuvre, DockParams, DockPhase};
use crate::behavior::gate::{GateParams, GatePass};
use crate::behavior::heading::{ConstantHeading, HeadingParams};
use crate::behavior::station::{StationKeep, StationParams};
use crate::behavior::turn::{TurnParams, TurnTable};
use crate::behavior::waypoint::{Waypoint, WaypointParams};
use crate::control::{ControlParams, Controller};
use crate::domain::{Domain, Grid};
use crate::solver::Choice;
use robotx_msgs::{
    BehaviorState, FixedStr, GateList, HelmCommand, HelmDecision, HelmGoal, HelmMode, ObstacleList, Region, Stamp,
    ThrustCommand, ThrustSource,
};

/// Everything the helm is configured with.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HelmConfig {
    /// The decision space.
    pub domain: Domain,
    /// The turn model of the avoidance behaviors.
    pub turn: TurnParams,
    /// Waypoint behavior.
    pub waypoint: WaypointParams,
    /// Gate passing.
    pub gate: GateParams,
    /// Station keeping.
    pub station: StationParams,
    /// Constant heading.
    pub heading: HeadingParams,
    /// Docking: into a bay, the hold at the berth, backing out.
    pub dock: DockParams,
    /// Obstacle avoidance.
    pub avoid: AvoidParams,
    /// The inner loop.
    pub control: ControlParams,
    /// Observation mode's default tolerance, rad.
    pub hold_tolerance: f64,
    /// Navigation older than this stops the boat, s.
    pub nav_timeout_s: f64,
    /// No command for this long and the helm goes idle, s.
    pub command_timeout_s: f64,
    /// No obstacle list for this long while avoiding, and the boat stops, s.
    pub obstacles_timeout_s: f64,
    /// The route around obstacles for the waypoint behaviors.
    pub route: crate::behavior::route::RouteParams,
    /// Weight of the persistence function, which favours the course chosen last (100 there,
    /// falling to 0 at 90 deg off): two near-equal ways round an obstacle do not alternate
    /// tick by tick. 0 turns it off.
    pub persistence_weight: f64,
}

impl Default for HelmConfig {
    fn default() -> Self {
        Self {
            domain: Domain::default(),
            turn: TurnParams::default(),
            waypoint: WaypointParams::default(),
            gate: GateParams::default(),
            station: StationParams::default(),
            heading: HeadingParams::default(),
            dock: DockParams::default(),
            avoid: AvoidParams::default(),
            control: ControlParams::default(),
            hold_tolerance: 5f64.to_radians(),
            nav_timeout_s: 0.5,
            command_timeout_s: 3.0,
            obstacles_timeout_s: 1.0,
            route: crate::behavior::route::RouteParams::default(),
            persistence_weight: 20.0,
        }
    }
}

/// The tight tier's retry (no safe course at the usual half-width) is for a boat no faster
/// than the tight speed and this, m/s.
const TIGHT_SPEED_SLACK: f64 = 0.2;

/// A station is reached within this distance, m.
const STATION_REACHED_M: f64 = 1.5;

/// The boat's state as the helm uses it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BoatState {
    /// When it was measured.
    pub stamp: Stamp,
    /// East, north, m.
    pub position: [f64; 2],
    /// ENU yaw, rad.
    pub yaw: f64,
    /// Velocity east, north, m/s.
    pub velocity: [f64; 2],
    /// Yaw rate, rad/s.
    pub yaw_rate: f64,
}

impl BoatState {
    /// Speed along the heading, m/s.
    pub fn speed(&self) -> f64 {
        let (s, c) = self.yaw.sin_cos();
        self.velocity[0] * c + self.velocity[1] * s
    }

    /// Speed across the heading, to the left, m/s: the skid.
    pub fn sway(&self) -> f64 {
        let (s, c) = self.yaw.sin_cos();
        self.velocity[1] * c - self.velocity[0] * s
    }
}

/// The goal being pursued.
#[derive(Clone, Debug)]
enum Goal {
    Idle,
    Waypoints(Waypoint),
    Gate(GatePass),
    Station(StationKeep),
    Heading(ConstantHeading),
    Observe {
        point: Option<[f64; 2]>,
        heading: f64,
        tolerance: f64,
    },
    /// A pass through a tracker's gate not in the last gate list yet: made when it appears.
    GateWanted {
        id: u32,
        speed: f64,
        any_side: bool,
    },
    /// To the bay's mouth by the waypoints (`approach`, while not `inside`), then the
    /// manoeuvre.
    Dock {
        approach: Box<Waypoint>,
        manoeuvre: DockManoeuvre,
        inside: bool,
    },
    Undock(DockManoeuvre),
}

/// One avoidance behavior and its grid.
#[derive(Clone, Debug)]
struct Slot {
    behavior: AvoidObstacle,
    grid: Grid,
    weight: f32,
    seen: u64,
    /// A buoy of the gate being passed: it vetoes collisions but adds no preference (the
    /// pass goes between its buoys, and their near-pass penalties would turn it away).
    veto_only: bool,
}

/// The helm.
#[derive(Clone, Debug)]
pub struct Helm {
    cfg: HelmConfig,
    goal: Goal,
    goal_name: &'static str,
    seq: Option<u32>,
    command_at: Option<Stamp>,
    avoiding: bool,
    /// Obstacles centred in here are not avoided (the dock being entered).
    exempt: Region,
    /// Sorted by obstacle id.
    slots: Vec<Slot>,
    spare: Vec<Grid>,
    generation: u64,
    obstacles_at: Option<Stamp>,
    gates: Box<GateList>,
    turn: TurnTable,
    goal_grid: Grid,
    goal_weight: f32,
    router: crate::behavior::route::Router,
    persist_grid: Grid,
    persist_course: Vec<f32>,
    last_course: Option<f64>,
    combined: Grid,
    safe: Grid,
    controller: Controller,
    last_tick: Option<Stamp>,
    decision: HelmDecision,
    choice: Option<Choice>,
    /// The last tick that needed the tight tier (a tight route, or nothing safe without it).
    tight_at: Option<Stamp>,
}

/// The helm's output of one tick.
#[derive(Clone, Copy, Debug)]
pub struct TickOutput<'a> {
    /// The decision.
    pub decision: &'a HelmDecision,
    /// The thrust command.
    pub thrust: ThrustCommand,
    /// The combined objective function and the chosen cell, in autonomy mode.
    pub grid: Option<(&'a Grid, Choice)>,
}

impl Helm {
    /// A helm with `cfg`; `None` if its domain is unusable.
    pub fn new(cfg: HelmConfig) -> Option<Self> {
        let d = cfg.domain.checked()?;
        Some(Self {
            cfg,
            goal: Goal::Idle,
            goal_name: "idle",
            seq: None,
            command_at: None,
            avoiding: true,
            exempt: Region::default(),
            slots: Vec::with_capacity(robotx_msgs::MAX_OBSTACLES),
            spare: Vec::with_capacity(robotx_msgs::MAX_OBSTACLES),
            generation: 0,
            obstacles_at: None,
            gates: Box::default(),
            turn: TurnTable::new(&d),
            goal_grid: Grid::new(&d),
            goal_weight: 0.0,
            router: crate::behavior::route::Router::new(cfg.route),
            persist_grid: Grid::new(&d),
            persist_course: vec![0.0; d.courses],
            last_course: None,
            combined: Grid::new(&d),
            safe: Grid::new(&d),
            controller: Controller::new(cfg.control),
            last_tick: None,
            tight_at: None,
            decision: HelmDecision::default(),
            choice: None,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &HelmConfig {
        &self.cfg
    }

    /// The avoidance behaviors alive, by obstacle id.
    pub fn avoiding(&self) -> impl Iterator<Item = &AvoidObstacle> {
        self.slots.iter().map(|s| &s.behavior)
    }

    /// The current waypoint behavior, if the goal has one.
    pub fn waypoint(&self) -> Option<&Waypoint> {
        match &self.goal {
            Goal::Waypoints(w) => Some(w),
            Goal::Gate(g) => Some(g.waypoint()),
            _ => None,
        }
    }

    /// A command from the mission, received at `now`, with the boat at `boat` (where a new
    /// waypoint list starts from). The same `seq` again refreshes the order in place: a new
    /// speed, a moved station, observation point, berth or gate; progress is kept.
    pub fn on_command(&mut self, cmd: &HelmCommand, now: Stamp, boat: Option<&BoatState>) {
        self.command_at = Some(now);
        self.avoiding = cmd.avoid;
        self.exempt = cmd.exempt;
        let finite = |p: robotx_msgs::Point2| (p.x.is_finite() && p.y.is_finite()).then_some([p.x, p.y]);
        if self.seq == Some(cmd.seq) {
            self.refresh(cmd);
            return;
        }
        self.seq = Some(cmd.seq);
        self.controller.reset();
        self.last_course = None;
        let d = self.cfg.domain;
        let from = boat.map_or([f64::NAN; 2], |b| b.position);
        let speed = |default: f64| if cmd.speed > 0.0 && cmd.speed.is_finite() { cmd.speed } else { default };
        let waypoints = |w: &mut Waypoint| {
            let start =
                if from[0].is_finite() { from } else { cmd.waypoints.iter().next().map_or([0.0; 2], |p| [p.x, p.y]) };
            w.start(cmd.waypoints.as_slice(), start);
        };
        (self.goal, self.goal_name) = match cmd.goal {
            HelmGoal::Idle => (Goal::Idle, "idle"),
            HelmGoal::Waypoints => {
                let mut w =
                    Waypoint::new(WaypointParams { speed: speed(self.cfg.waypoint.speed), ..self.cfg.waypoint }, &d);
                waypoints(&mut w);
                (Goal::Waypoints(w), "waypoint")
            }
            HelmGoal::GatePass => {
                let wanted = Goal::GateWanted {
                    id: cmd.gate_id,
                    speed: speed(self.cfg.waypoint.speed),
                    any_side: cmd.gate_any_side,
                };
                if cmd.gate_id != 0 {
                    // Made from the tracker's gate, now or when it appears in a gate list:
                    // whichever of the command and the gates is read first.
                    (wanted, "gate")
                } else {
                    match (finite(cmd.gate_left), finite(cmd.gate_right)) {
                        (Some(l), Some(r)) => {
                            self.gate_pass(0, l, r, from, cmd.gate_any_side, speed(self.cfg.waypoint.speed))
                        }
                        _ => (Goal::Idle, "idle"),
                    }
                }
            }
            HelmGoal::StationKeep => match finite(cmd.point) {
                Some(p) => (Goal::Station(StationKeep::new(self.cfg.station, p, &d)), "station"),
                None => (Goal::Idle, "idle"),
            },
            HelmGoal::ConstantHeading => {
                let p = HeadingParams { speed: speed(self.cfg.heading.speed), ..self.cfg.heading };
                (Goal::Heading(ConstantHeading::new(p, cmd.heading, &d)), "heading")
            }
            HelmGoal::Observe => {
                let tolerance = if cmd.hold_tolerance > 0.0 { cmd.hold_tolerance } else { self.cfg.hold_tolerance };
                (Goal::Observe { point: finite(cmd.point), heading: cmd.heading, tolerance }, "observe")
            }
            HelmGoal::Dock => match finite(cmd.point).filter(|_| cmd.heading.is_finite()) {
                Some(berth) => {
                    let mut w = Waypoint::new(
                        WaypointParams { speed: speed(self.cfg.waypoint.speed), ..self.cfg.waypoint },
                        &d,
                    );
                    waypoints(&mut w);
                    let manoeuvre = DockManoeuvre::enter(self.cfg.dock, berth, cmd.heading);
                    (Goal::Dock { approach: Box::new(w), manoeuvre, inside: cmd.waypoints.is_empty() }, "dock")
                }
                None => (Goal::Idle, "idle"),
            },
            HelmGoal::Undock => match finite(cmd.point).filter(|_| cmd.heading.is_finite()) {
                Some(p) => {
                    // Backing out of the bay just held: the drift measured there carries on.
                    let drift = match &self.goal {
                        Goal::Dock { manoeuvre, .. } | Goal::Undock(manoeuvre) => manoeuvre.drift(),
                        _ => 0.0,
                    };
                    (Goal::Undock(DockManoeuvre::astern(self.cfg.dock, p, cmd.heading).with_drift(drift)), "undock")
                }
                None => (Goal::Idle, "idle"),
            },
        };
    }

    /// The same order again: move its targets, keep its progress.
    fn refresh(&mut self, cmd: &HelmCommand) {
        let finite = |p: robotx_msgs::Point2| (p.x.is_finite() && p.y.is_finite()).then_some([p.x, p.y]);
        let speed = (cmd.speed > 0.0 && cmd.speed.is_finite()).then_some(cmd.speed);
        match &mut self.goal {
            Goal::Waypoints(w) => {
                if let Some(v) = speed {
                    w.params.speed = v;
                }
                // The same points, refined (a viewpoint on a dock fitted anew): moved in place.
                let mut pts = [[0.0; 2]; crate::behavior::waypoint::MAX_WAYPOINTS];
                let mut n = 0;
                for p in cmd.waypoints.iter().filter_map(|p| finite(*p)).take(pts.len()) {
                    pts[n] = p;
                    n += 1;
                }
                if n == w.len() {
                    w.move_points(&pts[..n]);
                }
            }
            Goal::Station(k) => {
                if let Some(p) = finite(cmd.point) {
                    k.point = p;
                }
            }
            Goal::Observe { point, heading, .. } => {
                *point = finite(cmd.point);
                *heading = cmd.heading;
            }
            Goal::Gate(g) if g.gate_id == 0 => {
                if let (Some(l), Some(r)) = (finite(cmd.gate_left), finite(cmd.gate_right)) {
                    g.move_gate(l, r);
                }
            }
            Goal::Dock { manoeuvre, .. } | Goal::Undock(manoeuvre) => {
                if let Some(p) = finite(cmd.point).filter(|_| cmd.heading.is_finite()) {
                    manoeuvre.point = p;
                    manoeuvre.axis = cmd.heading;
                }
            }
            _ => {}
        }
    }

    /// A gate pass, or idle when the buoys make no gate.
    fn gate_pass(
        &self,
        id: u32,
        l: [f64; 2],
        r: [f64; 2],
        from: [f64; 2],
        any_side: bool,
        speed: f64,
    ) -> (Goal, &'static str) {
        let wp = WaypointParams { speed, ..self.cfg.waypoint };
        match GatePass::new(self.cfg.gate, wp, id, l, r, from, any_side, &self.cfg.domain) {
            Some(g) => (Goal::Gate(g), "gate"),
            None => (Goal::Idle, "idle"),
        }
    }

    /// The obstacle manager's list at `now`: behaviors spawn, update and retire at once.
    pub fn on_obstacles(&mut self, list: &ObstacleList, now: Stamp) {
        self.obstacles_at = Some(now);
        self.generation += 1;
        let g = self.generation;
        for o in list.obstacles.iter() {
            if list.resolved.iter().any(|&r| r == o.id) || self.exempted(o) {
                continue;
            }
            match self.slots.binary_search_by_key(&o.id, |s| s.behavior.id) {
                Ok(k) => {
                    self.slots[k].behavior.update(o, now);
                    self.slots[k].seen = g;
                }
                Err(k) => {
                    let grid = self.spare.pop().unwrap_or_else(|| Grid::new(&self.cfg.domain));
                    let slot =
                        Slot { behavior: AvoidObstacle::new(o, now), grid, weight: 0.0, seen: g, veto_only: false };
                    self.slots.insert(k, slot);
                }
            }
        }
        // Retire what the list no longer holds (resolved ids included); keep the grids.
        let mut k = 0;
        while k < self.slots.len() {
            if self.slots[k].seen == g {
                k += 1;
            } else {
                let s = self.slots.remove(k);
                self.spare.push(s.grid);
            }
        }
    }

    /// True when `o`'s polygon is centred in the exempt region.
    fn exempted(&self, o: &robotx_msgs::Obstacle) -> bool {
        if self.exempt.is_empty() || o.polygon.is_empty() {
            return false;
        }
        let n = o.polygon.len() as f64;
        let c = [o.polygon.iter().map(|p| p.x).sum::<f64>() / n, o.polygon.iter().map(|p| p.y).sum::<f64>() / n];
        self.exempt.contains(c)
    }

    /// The tracker's gates (a gate pass follows its gate's buoys).
    pub fn on_gates(&mut self, list: &GateList) {
        *self.gates = *list;
    }

    /// One tick at `now` with the boat's newest state: read the inputs; fly a goal that needs no
    /// objective function (an observation heading, a bay); otherwise build the goal's and the
    /// avoidance's functions, solve for the best safe cell, steer to it and publish the decision.
    pub fn tick(&mut self, now: Stamp, boat: Option<&BoatState>) -> TickOutput<'_> {
        let dt = self.begin_tick(now);
        let b = match self.read_inputs(now, boat) {
            Ok(b) => b,
            Err((mode, why)) => return self.stop(mode, why),
        };
        if let Some(thrust) = self.hold_observation(now, &b, dt) {
            return self.output(thrust, None);
        }
        if let Err((mode, why)) = self.settle_goal(&b) {
            return self.stop(mode, why);
        }
        if let Some(thrust) = self.fly_manoeuvre(now, &b, dt) {
            return self.output(thrust, None);
        }
        if let Err((mode, why)) = self.ready_to_plan(now) {
            return self.stop(mode, why);
        }
        self.update_targets(&b);
        self.route(now, &b);
        if !self.build_goal(&b) {
            self.stop(HelmMode::Idle, "goal complete: the last point is reached");
            self.decision.goal_reached = true;
            return self.output(ThrustCommand::zero(now, ThrustSource::Auto), None);
        }
        if !self.solve(now, &b) {
            let why = self.no_safe_course();
            return self.stop(HelmMode::AllStop, &why);
        }
        let (c, thrust) = self.steer(now, &b, dt);
        self.publish(c);
        self.output(thrust, Some(c))
    }

    /// The tick's step since the last, s (at most 0.5), and a decision cleared for this tick.
    fn begin_tick(&mut self, now: Stamp) -> f64 {
        let dt = self.last_tick.map_or(0.0, |t| now.secs_since(t).clamp(0.0, 0.5));
        self.last_tick = Some(now);
        self.choice = None;
        let d = &mut self.decision;
        d.stamp = now;
        d.seq = self.seq.unwrap_or(0);
        d.goal_reached = false;
        d.behaviors.clear();
        d.utility = 0.0;
        d.speed = 0.0;
        dt
    }

    /// The boat's state, when it and the command are fresh enough to act on; else why not.
    fn read_inputs(&mut self, now: Stamp, boat: Option<&BoatState>) -> Result<BoatState, Stop> {
        let Some(b) = boat.filter(|b| !stale(now, Some(b.stamp), self.cfg.nav_timeout_s)).copied() else {
            return Err((HelmMode::AllStop, "navigation stale: no pose within the timeout"));
        };
        self.decision.heading = b.yaw;
        if stale(now, self.command_at, self.cfg.command_timeout_s) {
            return Err((HelmMode::Idle, "no command within the timeout"));
        }
        Ok(b)
    }

    /// Observation mode: the turn in place onto the held heading, or `None` for another goal.
    fn hold_observation(&mut self, now: Stamp, b: &BoatState, dt: f64) -> Option<ThrustCommand> {
        let Goal::Observe { point, heading, tolerance } = self.goal else { return None };
        let hold = point.map_or(heading, |p| (p[1] - b.position[1]).atan2(p[0] - b.position[0]));
        let ((left, right), held) = self.controller.turn_in_place(hold, tolerance, b.yaw, b.yaw_rate, dt);
        let d = &mut self.decision;
        d.mode = HelmMode::Observation;
        d.heading = hold;
        d.goal_reached = held;
        d.reason = FixedStr::truncated(if held { "holding the observation heading" } else { "turning in place" });
        Some(ThrustCommand { stamp: now, left, right, source: ThrustSource::Auto, scan_stamp: Stamp::ZERO })
    }

    /// A gate pass waiting for its gate made from the tracker's, once it is listed; a dock
    /// approach advanced, and over once its last point is passed (the manoeuvre flies the bay).
    fn settle_goal(&mut self, b: &BoatState) -> Result<(), Stop> {
        if let Goal::GateWanted { id, speed, any_side } = self.goal {
            let Some(g) = self.gates.gates.iter().find(|g| g.id == id).copied() else {
                return Err((HelmMode::Idle, "waiting for the commanded gate in the tracker's gate list"));
            };
            (self.goal, self.goal_name) =
                self.gate_pass(id, [g.left.x, g.left.y], [g.right.x, g.right.y], b.position, any_side, speed);
        }
        if let Goal::Dock { approach, inside, .. } = &mut self.goal
            && !*inside
        {
            approach.advance(b.position);
            *inside = approach.done();
        }
        Ok(())
    }

    /// Docking inside the bay, or backing out of it: the manoeuvre's own thrust, or `None` for
    /// another goal.
    fn fly_manoeuvre(&mut self, now: Stamp, b: &BoatState, dt: f64) -> Option<ThrustCommand> {
        let m = match &mut self.goal {
            Goal::Dock { manoeuvre, inside: true, .. } | Goal::Undock(manoeuvre) => manoeuvre,
            _ => return None,
        };
        let st = m.step(&mut self.controller, b.position, b.yaw, b.yaw_rate, b.velocity, dt);
        self.last_course = None;
        let d = &mut self.decision;
        d.mode = HelmMode::Docking;
        d.heading = robotx_msgs::wrap_pi(st.heading);
        d.speed = st.speed;
        d.goal_reached = st.reached;
        d.reason = FixedStr::truncated(match (st.phase, st.reached) {
            (DockPhase::Enter, _) => "entering the bay along its axis",
            (DockPhase::Hold, true) => "holding the berth",
            (DockPhase::Hold, false) => "settling on the berth",
            (DockPhase::Astern, false) => "backing out of the bay",
            (DockPhase::Astern, true) => "backed out",
            (DockPhase::GoAround, _) => "off the axis at the mouth: backing to line up again",
        });
        let (left, right) = st.thrust;
        Some(ThrustCommand { stamp: now, left, right, source: ThrustSource::Auto, scan_stamp: Stamp::ZERO })
    }

    /// Whether there is a goal to plan for, with the obstacle list fresh when avoiding.
    fn ready_to_plan(&self, now: Stamp) -> Result<(), Stop> {
        if matches!(self.goal, Goal::Idle) {
            return Err((HelmMode::Idle, "idle: no goal"));
        }
        if self.avoiding && stale(now, self.obstacles_at, self.cfg.obstacles_timeout_s) {
            return Err((HelmMode::AllStop, "obstacle manager silent: no obstacle list within the timeout"));
        }
        Ok(())
    }

    /// The turn table for the boat's state, and a tracked gate's pass moved onto its buoys.
    fn update_targets(&mut self, b: &BoatState) {
        let dom = self.cfg.domain;
        self.turn.update(&dom, b.yaw, b.speed(), b.sway(), &self.cfg.turn);
        if let Goal::Gate(g) = &mut self.goal
            && g.gate_id != 0
            && let Some(t) = self.gates.gates.iter().find(|t| t.id == g.gate_id)
        {
            g.move_gate([t.left.x, t.left.y], [t.right.x, t.right.y]);
        }
    }

    /// The gate's own buoys while passing one: what the pass goes between, not round.
    fn gate_buoys(&self) -> Option<[[f64; 2]; 2]> {
        match &self.goal {
            Goal::Gate(g) => Some(g.buoys()),
            _ => None,
        }
    }

    /// Progress along the goal's list, once a tick; then a route around the obstacles when the
    /// straight line to the point is blocked. The route leaves the gate's own buoys out (their
    /// avoidance behaviors still veto a collision).
    fn route(&mut self, now: Stamp, b: &BoatState) {
        let gate_buoys = self.gate_buoys();
        let wp = match &mut self.goal {
            Goal::Waypoints(w) => Some(w),
            Goal::Gate(g) => Some(g.waypoint_mut()),
            Goal::Dock { approach, .. } => Some(approach.as_mut()),
            _ => None,
        };
        let Some(w) = wp else { return };
        w.advance(b.position);
        let detour = match (self.avoiding, w.leg()) {
            (true, Some((_, to))) => {
                let own = |o: &AvoidObstacle| gate_buoys.is_some_and(|g| near_buoy(&g, o));
                let near = self
                    .slots
                    .iter()
                    .map(|s| &s.behavior)
                    .filter(|o| o.signed_distance(b.position) < self.cfg.route.horizon_m && !own(o));
                let q = self.router.steer(b.position, to, near, self.cfg.route.clearance_m);
                if self.router.tight() {
                    self.tight_at = Some(now);
                }
                q
            }
            _ => None,
        };
        w.set_detour(detour);
        tracing::trace!(index = w.index(), leg = ?w.leg(), ?detour, "waypoint leg");
    }

    /// The goal's function, normalised, and its weight; false when the goal is complete.
    fn build_goal(&mut self, b: &BoatState) -> bool {
        let dom = self.cfg.domain;
        let s = situation(b, &dom, &self.turn);
        let w = match &mut self.goal {
            Goal::Waypoints(w) => w.build(&s, &mut self.goal_grid),
            Goal::Gate(g) => g.build(&s, &mut self.goal_grid),
            Goal::Station(k) => k.build(&s, &mut self.goal_grid),
            Goal::Heading(h) => h.build(&s, &mut self.goal_grid),
            Goal::Dock { approach, .. } => approach.build(&s, &mut self.goal_grid),
            Goal::Idle | Goal::Observe { .. } | Goal::GateWanted { .. } | Goal::Undock(_) => None,
        };
        let Some(w) = w else { return false };
        if let Goal::Station(k) = &self.goal {
            self.decision.goal_reached =
                (k.point[0] - b.position[0]).hypot(k.point[1] - b.position[1]) <= STATION_REACHED_M;
        }
        self.goal_grid.normalise();
        self.goal_weight = w;
        true
    }

    /// The persistence function toward the last course into its grid; its weight (0: none).
    fn build_persistence(&mut self) -> f32 {
        match self.last_course {
            Some(last) if self.cfg.persistence_weight > 0.0 => {
                let dom = self.cfg.domain;
                crate::behavior::course_profile(&dom, last, std::f64::consts::FRAC_PI_2, &mut self.persist_course);
                for (i, &u) in self.persist_course.iter().enumerate() {
                    self.persist_grid.row_mut(i).fill(u);
                }
                self.cfg.persistence_weight as f32
            }
            _ => 0.0,
        }
    }

    /// Solves the tick: the avoidance, and when no moving course is safe, again at the tight
    /// half-width (a gap the usual margins close may be the way on; while tight, slower too).
    /// The combined function is left in `combined`; false when no moving course is safe.
    fn solve(&mut self, now: Stamp, b: &BoatState) -> bool {
        let persist = self.build_persistence();
        let tight_on =
            self.cfg.avoid.tight_half_beam_m > 0.0 && self.cfg.avoid.tight_half_beam_m < self.cfg.avoid.half_beam_m;
        let mut safe_moving = false;
        for pass in 0..2 {
            // The retry only for a boat slow enough for the narrow margin: at speed, the skid
            // and the turn's sweep need the usual one (a buoy sprung 15 m ahead at 2 m/s).
            let slow = b.speed() <= self.cfg.avoid.tight_speed + TIGHT_SPEED_SLACK;
            let tight = tight_on
                && ((pass == 1 && slow)
                    || self.tight_at.is_some_and(|t| now.secs_since(t) <= self.cfg.avoid.tight_hold_s));
            if pass == 1 && !tight {
                break;
            }
            let mut avoid = self.cfg.avoid;
            if tight {
                avoid.half_beam_m = avoid.tight_half_beam_m;
            }
            let any_avoid = self.build_avoidance(&avoid, b);
            self.combine(persist, avoid.others_share as f32);
            safe_moving = !any_avoid || self.veto(if tight { avoid.tight_speed } else { f64::INFINITY });
            if safe_moving {
                // Only the retry needed it (the route's need is noted where it is searched):
                // tight ends `tight_hold_s` after the last need.
                if pass == 1 {
                    self.tight_at = Some(now);
                }
                break;
            }
        }
        safe_moving
    }

    /// Every avoidance behavior's function with `avoid` (the gate's own buoys: veto only, at
    /// the usual half-width), and in `safe` the least of them per cell; true when any counts.
    fn build_avoidance(&mut self, avoid: &AvoidParams, b: &BoatState) -> bool {
        let gate_buoys = self.gate_buoys();
        let dom = self.cfg.domain;
        let s = situation(b, &dom, &self.turn);
        let mut any_avoid = false;
        self.safe.fill(100.0);
        for slot in &mut self.slots {
            slot.veto_only = gate_buoys.is_some_and(|g| near_buoy(&g, &slot.behavior));
            // The gate's own buoys keep the usual half-width: the pass goes between them,
            // by its middle, never past one at the tight margin.
            let params = if slot.veto_only { &self.cfg.avoid } else { avoid };
            slot.weight =
                if self.avoiding { slot.behavior.build(params, &s, &mut slot.grid).unwrap_or(0.0) } else { 0.0 };
            if slot.weight > 0.0 {
                // Only the rows the behavior shaped, and everywhere speed 0: its other cells
                // are 100, which neither clamps nor lowers the least.
                let rows = slot.behavior.rows();
                slot.grid.normalise_rows(rows);
                any_avoid = true;
                let sp = dom.speeds;
                let (safe, u) = (self.safe.values_mut(), slot.grid.values());
                for i in 0..dom.courses {
                    safe[i * sp] = safe[i * sp].min(u[i * sp]);
                }
                for i in rows.iter().take_while(|&i| i < dom.courses) {
                    for (m, &u) in safe[i * sp..(i + 1) * sp].iter_mut().zip(&u[i * sp..(i + 1) * sp]) {
                        *m = m.min(u);
                    }
                }
            }
        }
        any_avoid
    }

    /// The weighted sum of the goal, the persistence (weight `persist`) and the avoidance into
    /// `combined`, less the penalties below `share` 1 (at 1, the plain sum: the same choice in
    /// one pass).
    fn combine(&mut self, persist: f32, share: f32) {
        let parts = std::iter::once((self.goal_weight, &self.goal_grid))
            .chain((persist > 0.0).then_some((persist, &self.persist_grid)));
        let avoids = self.slots.iter().filter(|s| s.weight > 0.0 && !s.veto_only);
        if share < 1.0 {
            let avoids = avoids.map(|s| (s.weight, &s.grid, s.behavior.rows()));
            crate::solver::sum_less_sparse_penalties(parts, avoids, share, &mut self.combined);
        } else {
            crate::solver::sum(parts.chain(avoids.map(|s| (s.weight, &s.grid))), &mut self.combined);
        }
    }

    /// The veto: a cell some behavior scores 0 (a collision within the allowable time, or a
    /// sweep of the turn), or faster than `fastest`, is not a choice while any other moving
    /// cell is safe. True when one is.
    fn veto(&mut self, fastest: f64) -> bool {
        let dom = self.cfg.domain;
        // Below every cell's value: -1 for a sum (every cell 0 or more), lower when less the
        // penalties has made some cell negative.
        let vetoed = self.combined.values().iter().copied().fold(0.0f32, f32::min) - 1.0;
        let mut safe_moving = false;
        for i in 0..dom.courses {
            let (row, ok) = (self.combined.row_mut(i), self.safe.row(i));
            for j in 1..dom.speeds {
                if ok[j] > 0.0 && dom.speed(j) <= fastest + 1e-9 {
                    safe_moving = true;
                } else {
                    row[j] = vetoed;
                }
            }
        }
        safe_moving
    }

    /// Why no moving course is safe, naming the nearest obstacle (only when stopping, so a
    /// string may be made here).
    fn no_safe_course(&self) -> String {
        let near = self
            .slots
            .iter()
            .filter(|s| s.weight > 0.0)
            .min_by(|a, b| a.behavior.range_m.total_cmp(&b.behavior.range_m));
        match near {
            Some(s) => format!(
                "no safe course: every moving course meets an obstacle within {:.0} s; nearest {} at {:.1} m",
                self.cfg.avoid.allowable_ttc_s,
                s.behavior.name.as_str(),
                s.behavior.range_m
            ),
            None => "no safe course".to_string(),
        }
    }

    /// The best cell of `combined`, and the thrust that tracks its course and speed.
    fn steer(&mut self, now: Stamp, b: &BoatState, dt: f64) -> (Choice, ThrustCommand) {
        let dom = self.cfg.domain;
        let c = crate::solver::argmax(&dom, &self.combined, b.yaw);
        let (course, speed) = (dom.course(c.course), dom.speed(c.speed));
        let (left, right) = self.controller.track(course, speed, b.yaw, b.yaw_rate, b.speed(), dt);
        self.choice = Some(c);
        self.last_course = Some(course);
        let d = &mut self.decision;
        d.mode = HelmMode::Autonomy;
        d.heading = robotx_msgs::wrap_pi(course);
        d.speed = speed;
        d.utility = c.utility;
        d.reason = FixedStr::default();
        (c, ThrustCommand { stamp: now, left, right, source: ThrustSource::Auto, scan_stamp: Stamp::ZERO })
    }

    /// The decision's behaviors at the chosen cell `c`: the goal, then the avoidance
    /// behaviors, heaviest first, as many as the message holds.
    fn publish(&mut self, c: Choice) {
        let d = &mut self.decision;
        let _ = d.behaviors.push(BehaviorState {
            name: FixedStr::truncated(self.goal_name),
            weight: self.goal_weight,
            utility: self.goal_grid.at(c.course, c.speed),
        });
        let mut last = f32::INFINITY;
        while !d.behaviors.is_full() {
            let next = self
                .slots
                .iter()
                .filter(|s| s.weight > 0.0 && s.weight < last)
                .max_by(|a, b| a.weight.total_cmp(&b.weight));
            let Some(s) = next else { break };
            last = s.weight;
            for t in self.slots.iter().filter(|t| t.weight == s.weight) {
                let _ = d.behaviors.push(BehaviorState {
                    name: t.behavior.name,
                    weight: t.weight,
                    utility: t.grid.at(c.course, c.speed),
                });
            }
        }
    }

    /// The tick's output: the decision, `thrust`, and the combined function with its chosen
    /// cell when one was chosen.
    fn output(&self, thrust: ThrustCommand, chosen: Option<Choice>) -> TickOutput<'_> {
        TickOutput { decision: &self.decision, thrust, grid: chosen.map(|c| (&self.combined, c)) }
    }

    /// Zero thrust, in `mode`, because of `reason`.
    fn stop(&mut self, mode: HelmMode, reason: &str) -> TickOutput<'_> {
        self.controller.reset();
        self.last_course = None;
        let d = &mut self.decision;
        d.mode = mode;
        d.speed = 0.0;
        d.reason = FixedStr::truncated(reason);
        let thrust = ThrustCommand::zero(d.stamp, ThrustSource::Auto);
        TickOutput { decision: &self.decision, thrust, grid: None }
    }
}

/// Why a tick stops the boat: the mode it stops in, and the reason the decision gives.
type Stop = (HelmMode, &'static str);

/// True when `at` is missing or more than `limit` s before `now`.
fn stale(now: Stamp, at: Option<Stamp>, limit: f64) -> bool {
    at.is_none_or(|t| now.secs_since(t) > limit)
}

/// What the behaviors read of the boat this tick.
fn situation<'a>(b: &BoatState, domain: &'a Domain, turn: &'a TurnTable) -> Situation<'a> {
    Situation { position: b.position, yaw: b.yaw, speed: b.speed(), domain, turn }
}

/// True when the obstacle `o` is one of the gate's buoys `g` (its circle holds one, with half a
/// metre to spare).
fn near_buoy(g: &[[f64; 2]; 2], o: &AvoidObstacle) -> bool {
    let (c, r) = o.bounds();
    g.iter().any(|q| (q[0] - c[0]).hypot(q[1] - c[1]) < r + 0.5)
}

#[cfg(test)]
mod tests {
    use super::*;
    use robotx_msgs::{Obstacle, Point2};

    fn ring(id: u32, c: [f64; 2], r: f64) -> Obstacle {
        let mut o = Obstacle { id, ..Default::default() };
        for k in 0..16 {
            let t = (k as f64 + 0.5) * std::f64::consts::TAU / 16.0;
            o.polygon.push(Point2 { x: c[0] + r * t.cos(), y: c[1] + r * t.sin() }).unwrap();
        }
        o
    }

    fn boat(t: Stamp) -> BoatState {
        BoatState { stamp: t, position: [0.0, 0.0], yaw: 0.0, velocity: [1.4, 0.0], yaw_rate: 0.0 }
    }

    fn to_east() -> HelmCommand {
        let mut c = HelmCommand { seq: 1, goal: HelmGoal::Waypoints, avoid: true, ..Default::default() };
        c.waypoints.push(Point2 { x: 100.0, y: 0.0 }).unwrap();
        c
    }

    #[test]
    fn an_obstacle_is_avoided_in_the_tick_its_list_arrives() {
        let mut h = Helm::new(HelmConfig::default()).unwrap();
        let t0 = Stamp::from_secs_f64(1.0);
        h.on_command(&to_east(), t0, Some(&boat(t0)));
        h.on_obstacles(&ObstacleList::default(), t0);
        let out = h.tick(t0, Some(&boat(t0)));
        assert_eq!(out.decision.mode, HelmMode::Autonomy);
        assert!(out.decision.heading.abs() < 0.02, "straight on: {}", out.decision.heading);
        // A buoy 12 m dead ahead arrives: the very next tick turns off the line.
        let t1 = Stamp::from_secs_f64(1.1);
        let mut list = ObstacleList::default();
        list.obstacles.push(ring(42, [12.0, 0.0], 1.3)).unwrap();
        h.on_obstacles(&list, t1);
        let out = h.tick(t1, Some(&boat(t1)));
        let d = out.decision;
        assert!(d.behaviors.iter().any(|b| b.name.as_str() == "avoid_42" && b.weight > 0.0), "{d:?}");
        assert!(d.heading.abs() > 10f64.to_radians(), "turned away: {}", d.heading.to_degrees());
        let g = out.grid.unwrap();
        // The choice is the combined grid's best cell, and it does not hit the buoy.
        assert_eq!(g.0.at(g.1.course, g.1.speed), d.utility);
        // Resolved: the behavior retires.
        let mut gone = ObstacleList::default();
        gone.resolved.push(42).unwrap();
        h.on_obstacles(&gone, t1);
        assert_eq!(h.avoiding().count(), 0);
    }

    #[test]
    fn the_helm_stops_and_says_why() {
        let mut h = Helm::new(HelmConfig::default()).unwrap();
        let t = Stamp::from_secs_f64(10.0);
        // No command yet: idle.
        let out = h.tick(t, Some(&boat(t)));
        assert_eq!((out.decision.mode, out.thrust.left, out.thrust.right), (HelmMode::Idle, 0.0, 0.0));
        assert!(!out.decision.reason.is_empty());
        h.on_command(&to_east(), t, Some(&boat(t)));
        // No obstacle list yet while avoiding: all stop.
        let out = h.tick(t, Some(&boat(t)));
        assert_eq!(out.decision.mode, HelmMode::AllStop);
        assert!(out.decision.reason.as_str().contains("obstacle manager"), "{}", out.decision.reason.as_str());
        // Boxed in by eight buoys 4 m away: no safe course, the nearest named.
        let mut list = ObstacleList::default();
        for k in 0..8 {
            let a = k as f64 * std::f64::consts::FRAC_PI_4;
            list.obstacles.push(ring(k + 1, [4.0 * a.cos(), 4.0 * a.sin()], 1.6)).unwrap();
        }
        h.on_obstacles(&list, t);
        let out = h.tick(t, Some(&boat(t)));
        assert_eq!((out.decision.mode, out.thrust.left, out.thrust.right), (HelmMode::AllStop, 0.0, 0.0));
        assert!(out.decision.reason.as_str().starts_with("no safe course"), "{}", out.decision.reason.as_str());
        assert!(out.decision.reason.as_str().contains("avoid_"), "{}", out.decision.reason.as_str());
        // Navigation 1 s old: all stop.
        let old = boat(Stamp::from_secs_f64(9.0));
        let out = h.tick(t, Some(&old));
        assert!(out.decision.reason.as_str().starts_with("navigation stale"));
        // The command 4 s old: idle.
        let late = Stamp::from_secs_f64(14.0);
        let out = h.tick(late, Some(&boat(late)));
        assert_eq!(out.decision.mode, HelmMode::Idle);
    }

    #[test]
    fn a_gap_the_usual_margins_close_is_taken_slowly_at_the_tight_half_width() {
        // A wall of buoys across the way east at x = 12, 5.5 m apart, their 1.3 m polygons
        // leaving 2.9 m between neighbours: closed at the route's 2 m and the avoidance's
        // 1.5 m half-width, open at the tight 0.8 m.
        let mut list = ObstacleList::default();
        for k in 0..21 {
            list.obstacles.push(ring(k + 1, [12.0, 5.5 * (k as f64 - 10.0) + 2.75], 1.3)).unwrap();
        }
        let decide = |cfg: HelmConfig| {
            let mut h = Helm::new(cfg).unwrap();
            let t = Stamp::from_secs_f64(1.0);
            h.on_command(&to_east(), t, Some(&boat(t)));
            h.on_obstacles(&list, t);
            *h.tick(t, Some(&boat(t))).decision
        };
        let mut cfg = HelmConfig::default();
        cfg.route.tight_clearance_m = 0.8;
        cfg.avoid.tight_half_beam_m = 0.8;
        let tight = decide(cfg);
        assert_eq!(tight.mode, HelmMode::Autonomy);
        // Through the gap on the line (y = 0), at no more than the tight speed.
        assert!(tight.heading.abs() < 0.2, "at the gap: {}", tight.heading);
        assert!(tight.speed > 0.0 && tight.speed <= cfg.avoid.tight_speed + 1e-9, "{}", tight.speed);
        // Without the tight tier the straight course meets the wall within the allowable time:
        // vetoed, the boat turns away along it.
        cfg.route.tight_clearance_m = 0.0;
        cfg.avoid.tight_half_beam_m = 0.0;
        let usual = decide(cfg);
        assert!(usual.mode != HelmMode::Autonomy || usual.heading.abs() > 0.3, "{:?} {}", usual.mode, usual.heading);
    }

    #[test]
    fn a_gate_order_read_before_the_gate_list_is_made_when_the_gate_comes() {
        let mut h = Helm::new(HelmConfig::default()).unwrap();
        let t = Stamp::from_secs_f64(1.0);
        let cmd = HelmCommand { seq: 7, goal: HelmGoal::GatePass, gate_id: 4, avoid: true, ..Default::default() };
        h.on_command(&cmd, t, Some(&boat(t)));
        h.on_obstacles(&ObstacleList::default(), t);
        let out = h.tick(t, Some(&boat(t)));
        assert_eq!((out.decision.mode, out.decision.seq, out.decision.goal_reached), (HelmMode::Idle, 7, false));
        // The gate 20 m ahead across the boat's way east: green to the north (port).
        let mut gates = GateList::default();
        gates
            .gates
            .push(robotx_msgs::Gate {
                id: 4,
                left: Point2 { x: 20.0, y: 5.0 },
                right: Point2 { x: 20.0, y: -5.0 },
                ..Default::default()
            })
            .unwrap();
        h.on_gates(&gates);
        let out = h.tick(t, Some(&boat(t)));
        assert_eq!(out.decision.mode, HelmMode::Autonomy);
        assert!(out.decision.heading.abs() < 0.3, "{}", out.decision.heading);
    }

    #[test]
    fn obstacles_in_the_exempt_region_are_not_avoided() {
        let mut h = Helm::new(HelmConfig::default()).unwrap();
        let t = Stamp::from_secs_f64(1.0);
        let mut cmd = to_east();
        cmd.exempt = Region::from_corners(&[[8.0, -4.0], [16.0, -4.0], [16.0, 4.0], [8.0, 4.0]]);
        h.on_command(&cmd, t, Some(&boat(t)));
        let mut list = ObstacleList::default();
        list.obstacles.push(ring(1, [12.0, 0.0], 1.3)).unwrap();
        list.obstacles.push(ring(2, [30.0, 0.0], 1.3)).unwrap();
        h.on_obstacles(&list, t);
        assert_eq!(h.avoiding().map(|a| a.id).collect::<Vec<_>>(), vec![2]);
    }

    #[test]
    fn observation_turns_in_place_and_holds() {
        let mut h = Helm::new(HelmConfig::default()).unwrap();
        let t = Stamp::from_secs_f64(1.0);
        let cmd =
            HelmCommand { seq: 3, goal: HelmGoal::Observe, point: Point2 { x: 0.0, y: 20.0 }, ..Default::default() };
        h.on_command(&cmd, t, Some(&boat(t)));
        let b = BoatState { velocity: [0.0, 0.0], ..boat(t) };
        let out = h.tick(t, Some(&b));
        assert_eq!(out.decision.mode, HelmMode::Observation);
        // North is to port: the right thruster forward, the left in reverse, equal force.
        let (l, r) = (out.thrust.left, out.thrust.right);
        assert!(l < 0.0 && r > 0.0, "{l} {r}");
        assert!((l as f64 * 100.0 + r as f64 * 250.0).abs() < 1e-3, "equal force: {l} {r}");
        let held = BoatState { yaw: std::f64::consts::FRAC_PI_2 - 0.03, ..b };
        let out = h.tick(t, Some(&held));
        assert_eq!((out.thrust.left, out.thrust.right), (0.0, 0.0));
        assert!(out.decision.reason.as_str().contains("holding"));
    }
}
