//! Course files: where every object of the five RobotX tasks is, what each task asks, and its
//! time limit (`data/courses/robotx2014.toml`, embedded as [`ROBOTX2014_TOML`]), plus seeded
//! random courses ([`Course::random`]).
//!
//! A file is parsed with unknown keys refused, then [`Course::validate`]d against the catalogue
//! and the boat: kinds and colours exist, nothing overlaps or lies outside the boundary, every gate
//! lets the boat through, the pinger's frequency is one a judge would use, the light sequence never
//! shows a colour twice in a row, the obstacle field has a way through. Errors name the field
//! (`tasks.navigation.gates[1].green`) and, for a file, its line: a course is written by hand, and
//! "line 42" is what its author needs. Nothing here panics on bad input.
//!
//! Frames as everywhere: local ENU metres from [`Course::origin`], yaw from East,
//! counter-clockwise, radians.

use robotx_msgs::{Colour, GeoOrigin, Pose2, Shape};
use serde::Deserialize;
use std::path::Path;

use crate::catalogue::{Catalogue, Flat, names};

mod random;
mod validate;

/// The RobotX 2014 course, embedded: the default course.
pub const ROBOTX2014_TOML: &str = include_str!("../../../data/courses/robotx2014.toml");

/// WAM-V beam (hull bounding box), m: the default for [`Course::validate`].
pub const WAMV_BEAM_M: f64 = 2.49;

/// Pinger frequencies a course may use, Hz (RobotX: 25-40 kHz in 0.5 kHz steps).
pub const PINGER_HZ: std::ops::RangeInclusive<u32> = 25_000..=40_000;
/// Pinger frequency step, Hz.
pub const PINGER_STEP_HZ: u32 = 500;

/// Why a course was refused: the shared config error, its reason the course's own words.
pub type CourseError = robotx_config::ConfigError;

/// What a course's text without a path is called in errors.
const NAME: &str = "course";

/// A pose in the course frame as a course file writes it (the unit in each name; the yaw in
/// radians or degrees): the file's form of a [`Pose2`], which it converts to.
#[derive(Clone, Copy, Debug, Default, PartialEq, Deserialize)]
#[serde(try_from = "RawPose")]
pub struct Pose {
    /// East, m.
    pub x_m: f64,
    /// North, m.
    pub y_m: f64,
    /// Yaw from East, counter-clockwise, rad.
    pub yaw_rad: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPose {
    x_m: f64,
    y_m: f64,
    yaw_rad: Option<f64>,
    yaw_deg: Option<f64>,
}

impl TryFrom<RawPose> for Pose {
    type Error = String;
    fn try_from(r: RawPose) -> Result<Self, String> {
        Ok(Pose { x_m: r.x_m, y_m: r.y_m, yaw_rad: yaw(r.yaw_rad, r.yaw_deg)? })
    }
}

impl From<Pose> for Pose2 {
    fn from(p: Pose) -> Self {
        Pose2 { x: p.x_m, y: p.y_m, yaw: p.yaw_rad }
    }
}

/// Either `yaw_rad` or `yaw_deg` (or neither: 0).
fn yaw(rad: Option<f64>, deg: Option<f64>) -> Result<f64, String> {
    match (rad, deg) {
        (Some(_), Some(_)) => Err("give `yaw_rad` or `yaw_deg`, not both".into()),
        (Some(r), None) => Ok(r),
        (None, Some(d)) => Ok(d.to_radians()),
        (None, None) => Ok(0.0),
    }
}

/// One object on the course: a catalogue kind at a position.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(try_from = "RawPlaced")]
pub struct Placed {
    /// Catalogue kind, e.g. `marker_buoy`.
    pub kind: String,
    /// Its paint; `None`: the kind's first paint.
    pub colour: Option<Colour>,
    /// ENU position of the object's origin, m (for a buoy, its anchor).
    pub position_m: [f64; 2],
    /// Yaw, rad.
    pub yaw_rad: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPlaced {
    kind: String,
    #[serde(default, deserialize_with = "opt_colour")]
    colour: Option<Colour>,
    position_m: [f64; 2],
    yaw_rad: Option<f64>,
    yaw_deg: Option<f64>,
}

fn opt_colour<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<Colour>, D::Error> {
    names::colour(d).map(Some)
}

impl TryFrom<RawPlaced> for Placed {
    type Error = String;
    fn try_from(r: RawPlaced) -> Result<Self, String> {
        Ok(Placed { kind: r.kind, colour: r.colour, position_m: r.position_m, yaw_rad: yaw(r.yaw_rad, r.yaw_deg)? })
    }
}

impl Placed {
    /// An object with no yaw.
    pub fn new(kind: &str, colour: Colour, position_m: [f64; 2]) -> Self {
        Self { kind: kind.to_owned(), colour: Some(colour), position_m, yaw_rad: 0.0 }
    }

    /// The colour it shows: its own, else its kind's first paint (`Unknown` for an unknown kind).
    pub fn colour_in(&self, catalogue: &Catalogue) -> Colour {
        self.colour
            .or_else(|| catalogue.get(&self.kind).and_then(|k| k.paints.first()).map(|p| p.colour))
            .unwrap_or(Colour::Unknown)
    }
}

/// Task 1's gate: red to starboard, green to port when passing it.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NavGate {
    /// The red buoy (on the right when entering).
    pub red: Placed,
    /// The green buoy (on the left when entering).
    pub green: Placed,
}

impl NavGate {
    /// Centre of the gate, m.
    pub fn centre_m(&self) -> [f64; 2] {
        midpoint(self.red.position_m, self.green.position_m)
    }

    /// The passing direction (ENU heading, rad): the one with red on the right, i.e. the red-to-
    /// green vector turned 90 degrees clockwise.
    pub fn heading_rad(&self) -> f64 {
        let [dx, dy] = sub(self.green.position_m, self.red.position_m);
        (-dx).atan2(dy)
    }
}

/// Task 1: navigation through gates, in order.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NavigationTask {
    /// Time limit, s.
    pub time_limit_s: f64,
    /// The gates in the order they must be passed.
    pub gates: Vec<NavGate>,
}

/// The underwater pinger.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pinger {
    /// ENU position, m.
    pub position_m: [f64; 2],
    /// Depth below the surface, m.
    pub depth_m: f64,
    /// Ping frequency, Hz: in [`PINGER_HZ`], a multiple of [`PINGER_STEP_HZ`].
    pub frequency_hz: u32,
}

/// Task 2: locate the pinger, report the colour of the buoy closest to it.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AcousticTask {
    /// Time limit, s.
    pub time_limit_s: f64,
    /// The pinger.
    pub pinger: Pinger,
    /// The buoys around it.
    pub buoys: Vec<Placed>,
}

impl AcousticTask {
    /// Index of the buoy closest to the pinger (horizontally), if any.
    pub fn closest_buoy(&self) -> Option<usize> {
        let d = |b: &Placed| dist(b.position_m, self.pinger.position_m);
        (0..self.buoys.len()).min_by(|&a, &b| d(&self.buoys[a]).total_cmp(&d(&self.buoys[b])))
    }
}

/// Which symbol a bay shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BayPlacard {
    /// Bay index in the dock kind's `bays` (0 on the right when entering).
    pub bay: usize,
    /// Its symbol.
    #[serde(deserialize_with = "names::shape")]
    pub symbol: Shape,
}

/// Task 3: read the placards, dock in the bay showing `target`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DockingTask {
    /// Time limit, s.
    pub time_limit_s: f64,
    /// The dock (a kind of class `dock`).
    pub dock: Placed,
    /// The placards, one per bay.
    pub placards: Vec<BayPlacard>,
    /// The symbol named at the start.
    #[serde(deserialize_with = "names::shape")]
    pub target: Shape,
}

impl DockingTask {
    /// The bay showing the target symbol.
    pub fn target_bay(&self) -> Option<usize> {
        self.placards.iter().find(|p| p.symbol == self.target).map(|p| p.bay)
    }
}

/// How the light buoy paces its sequence.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LightTiming {
    /// RobotX 2014: each colour 0.5 s, then 2 s dark (period 3.5 s for three colours).
    Robotx2014,
    /// VRX: each colour 1 s, then two 1 s slots dark (period 5 s).
    Vrx,
}

impl LightTiming {
    /// How long each colour shows, s.
    pub fn colour_s(self) -> f64 {
        match self {
            LightTiming::Robotx2014 => 0.5,
            LightTiming::Vrx => 1.0,
        }
    }

    /// The dark gap after the sequence, s.
    pub fn dark_s(self) -> f64 {
        2.0
    }
}

/// Task 4: report the light buoy's colour sequence.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightTask {
    /// Time limit, s.
    pub time_limit_s: f64,
    /// The light buoy (a kind of class `light_buoy`).
    pub buoy: Placed,
    /// The colours shown, in order (three).
    #[serde(deserialize_with = "names::colours")]
    pub sequence: Vec<Colour>,
    /// Pace.
    pub timing: LightTiming,
}

impl LightTask {
    /// One period: the sequence then the dark gap, s.
    pub fn period_s(&self) -> f64 {
        self.sequence.len() as f64 * self.timing.colour_s() + self.timing.dark_s()
    }

    /// The colour lit at time `t_s` (the sequence starts at 0), `None` while dark.
    pub fn colour_at(&self, t_s: f64) -> Option<Colour> {
        let p = self.period_s();
        if !(t_s.is_finite() && p > 0.0) {
            return None;
        }
        let slot = (t_s.rem_euclid(p) / self.timing.colour_s()).floor() as usize;
        self.sequence.get(slot).copied()
    }
}

/// A gate of two buoys of one colour; `left` is on the port side when passing it.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ColourGate {
    /// Port buoy.
    pub left: Placed,
    /// Starboard buoy.
    pub right: Placed,
}

impl ColourGate {
    /// Centre of the gate, m.
    pub fn centre_m(&self) -> [f64; 2] {
        midpoint(self.left.position_m, self.right.position_m)
    }
}

/// Task 5: in through the gate of `entry_colour`, across the field, out through `exit_colour`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleTask {
    /// Time limit, s.
    pub time_limit_s: f64,
    /// The colour of the gate to enter by.
    #[serde(deserialize_with = "names::colour")]
    pub entry_colour: Colour,
    /// The colour of the gate to leave by.
    #[serde(deserialize_with = "names::colour")]
    pub exit_colour: Colour,
    /// The entry gates, one per colour.
    pub entry_gates: Vec<ColourGate>,
    /// The exit gates, one per colour.
    pub exit_gates: Vec<ColourGate>,
    /// The obstacles (15 to 30).
    pub buoys: Vec<Placed>,
}

/// A region of the judges' map: a convex polygon, counter-clockwise, ENU m.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Area {
    /// Corners, counter-clockwise (3 to 8).
    pub area: Vec<[f64; 2]>,
}

/// Task 5's areas: the field, and the parts of it holding the entry and the exit gates.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FieldAreas {
    /// The whole field, corners counter-clockwise.
    pub area: Vec<[f64; 2]>,
    /// Where the entry gates are.
    pub entry_area: Vec<[f64; 2]>,
    /// Where the exit gates are.
    pub exit_area: Vec<[f64; 2]>,
}

/// What the judges announce before a run (`[announcement]`): the run's time and each task's
/// area on the map, tens of metres across. With the answers-free parts of `[tasks]` (time
/// limits, gate colours, the pinger's frequency, the docking symbol) it is all a team is told:
/// [`Course::briefing`]. Validation checks the map is true: every object of a task inside its
/// area, [`AREA_CLEARANCE_M`] from its edge.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Announcement {
    /// The whole run's time, s.
    pub run_time_s: f64,
    /// Task 1's area.
    pub navigation: Area,
    /// Task 2's area.
    pub acoustic: Area,
    /// Task 3's area.
    pub docking: Area,
    /// Task 4's area.
    pub light_buoy: Area,
    /// Task 5's areas.
    pub obstacles: FieldAreas,
}

/// Least distance from a task's object to its area's edge, m.
pub const AREA_CLEARANCE_M: f64 = 3.0;
/// Least width of an area, m: the judges' map is coarse.
pub const AREA_MIN_WIDTH_M: f64 = 15.0;

/// Allowed obstacle count in task 5.
pub const OBSTACLES: std::ops::RangeInclusive<usize> = 15..=30;

/// The five tasks.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tasks {
    /// Task 1.
    pub navigation: NavigationTask,
    /// Task 2.
    pub acoustic: AcousticTask,
    /// Task 3.
    pub docking: DockingTask,
    /// Task 4.
    pub light_buoy: LightTask,
    /// Task 5.
    pub obstacles: ObstacleTask,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOrigin {
    lat_deg: f64,
    lon_deg: f64,
    #[serde(default)]
    alt_m: f64,
}

impl From<RawOrigin> for GeoOrigin {
    fn from(r: RawOrigin) -> Self {
        GeoOrigin { lat_deg: r.lat_deg, lon_deg: r.lon_deg, alt_m: r.alt_m }
    }
}

fn origin<'de, D: serde::Deserializer<'de>>(d: D) -> Result<GeoOrigin, D::Error> {
    RawOrigin::deserialize(d).map(GeoOrigin::from)
}

/// A whole course.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Course {
    /// Name, for logs.
    pub name: String,
    /// Geodetic origin of the ENU frame.
    #[serde(deserialize_with = "origin")]
    pub origin: GeoOrigin,
    /// Where the boat starts.
    pub start: Pose,
    /// Course boundary, counter-clockwise, ENU m.
    pub boundary_m: Vec<[f64; 2]>,
    /// Objects of no task.
    #[serde(default)]
    pub objects: Vec<Placed>,
    /// What the judges tell the teams.
    pub announcement: Announcement,
    /// The five tasks.
    pub tasks: Tasks,
    /// Sensor faults to inject (reliability tests), in simulated time.
    #[serde(default)]
    pub faults: Vec<crate::sensors::faults::Fault>,
}

impl Course {
    /// The embedded RobotX 2014 course ([`ROBOTX2014_TOML`]), checked against the embedded
    /// catalogue and the WAM-V's beam.
    pub fn robotx2014() -> Result<Self, CourseError> {
        Self::from_toml_named("data/courses/robotx2014.toml", ROBOTX2014_TOML, &Catalogue::robotx()?, WAMV_BEAM_M)
    }

    /// Parses a course file's text and validates it; errors name the field and its line.
    pub fn from_toml_str(text: &str, catalogue: &Catalogue, beam_m: f64) -> Result<Self, CourseError> {
        Self::from_toml_named(NAME, text, catalogue, beam_m)
    }

    /// As [`Self::from_toml_str`], the text called `file` in errors.
    fn from_toml_named(file: &str, text: &str, catalogue: &Catalogue, beam_m: f64) -> Result<Self, CourseError> {
        let c: Self = robotx_config::parse(file, text)?;
        c.validate(catalogue, beam_m).map_err(|e| e.in_text(file, text))?;
        Ok(c)
    }

    /// Parses a course file's text without validating it.
    pub fn parse(text: &str) -> Result<Self, CourseError> {
        robotx_config::parse(NAME, text)
    }

    /// Reads, parses and validates a course file.
    pub fn from_file(path: &Path, catalogue: &Catalogue, beam_m: f64) -> Result<Self, CourseError> {
        let text = robotx_config::read(path)?;
        Self::from_toml_named(&path.display().to_string(), &text, catalogue, beam_m)
    }

    /// The announcement as the teams receive it (`mission/briefing`): the boundary, the run's
    /// time, each task's area and time limit, the gate colours, the pinger's frequency, the
    /// docking symbol and the judge's dwell `dock_dwell_s`, the obstacle field's colours and
    /// gate areas. Nothing in it is an object's position or an answer.
    pub fn briefing(&self, dock_dwell_s: f64) -> robotx_msgs::Briefing {
        use robotx_msgs::{Briefing, FixedStr, Point2, Region, TaskBrief, TaskId};
        let a = &self.announcement;
        let t = &self.tasks;
        let mut b = Briefing {
            course: FixedStr::truncated(&self.name),
            origin: self.origin,
            run_time_s: a.run_time_s,
            gate_left: Colour::Green,
            gate_right: Colour::Red,
            pinger_hz: f64::from(t.acoustic.pinger.frequency_hz),
            dock_symbol: t.docking.target,
            dock_dwell_s,
            entry_colour: t.obstacles.entry_colour,
            exit_colour: t.obstacles.exit_colour,
            entry_area: Region::from_corners(&a.obstacles.entry_area),
            exit_area: Region::from_corners(&a.obstacles.exit_area),
            ..Default::default()
        };
        for p in self.boundary_m.iter() {
            let _ = b.boundary.push(Point2 { x: p[0], y: p[1] });
        }
        for (task, area, limit) in [
            (TaskId::Navigation, &a.navigation.area, t.navigation.time_limit_s),
            (TaskId::Acoustic, &a.acoustic.area, t.acoustic.time_limit_s),
            (TaskId::Docking, &a.docking.area, t.docking.time_limit_s),
            (TaskId::LightBuoy, &a.light_buoy.area, t.light_buoy.time_limit_s),
            (TaskId::Obstacles, &a.obstacles.area, t.obstacles.time_limit_s),
        ] {
            let _ = b.tasks.push(TaskBrief { task, area: Region::from_corners(area), time_limit_s: limit });
        }
        b
    }

    /// Every object on the course with its field path: free objects, gate buoys, acoustic buoys,
    /// the dock, the light buoy, the obstacle field.
    pub fn placed(&self) -> Vec<(String, &Placed)> {
        let t = &self.tasks;
        let mut v: Vec<(String, &Placed)> = Vec::new();
        v.extend(self.objects.iter().enumerate().map(|(i, o)| (format!("objects[{i}]"), o)));
        for (i, g) in t.navigation.gates.iter().enumerate() {
            v.push((format!("tasks.navigation.gates[{i}].red"), &g.red));
            v.push((format!("tasks.navigation.gates[{i}].green"), &g.green));
        }
        v.extend(t.acoustic.buoys.iter().enumerate().map(|(i, o)| (format!("tasks.acoustic.buoys[{i}]"), o)));
        v.push(("tasks.docking.dock".into(), &t.docking.dock));
        v.push(("tasks.light_buoy.buoy".into(), &t.light_buoy.buoy));
        for (name, gates) in [("entry_gates", &t.obstacles.entry_gates), ("exit_gates", &t.obstacles.exit_gates)] {
            for (i, g) in gates.iter().enumerate() {
                v.push((format!("tasks.obstacles.{name}[{i}].left"), &g.left));
                v.push((format!("tasks.obstacles.{name}[{i}].right"), &g.right));
            }
        }
        v.extend(t.obstacles.buoys.iter().enumerate().map(|(i, o)| (format!("tasks.obstacles.buoys[{i}]"), o)));
        v
    }
}

/// A footprint part in the world frame.
#[derive(Clone, Copy, Debug)]
pub(crate) enum WorldFlat {
    Circle { c: [f64; 2], r: f64 },
    Rect { c: [f64; 2], half: [f64; 2], yaw: f64 },
}

impl WorldFlat {
    pub(crate) fn place(f: &Flat, p: &Placed) -> Self {
        let (s, co) = p.yaw_rad.sin_cos();
        let at = f.centre();
        let c = [p.position_m[0] + co * at[0] - s * at[1], p.position_m[1] + s * at[0] + co * at[1]];
        match *f {
            Flat::Circle { radius_m, .. } => WorldFlat::Circle { c, r: radius_m },
            Flat::Rect { size_m, .. } => {
                WorldFlat::Rect { c, half: [size_m[0] / 2.0, size_m[1] / 2.0], yaw: p.yaw_rad }
            }
        }
    }

    /// Distance from point `q` to the part (0 inside).
    pub(crate) fn distance_to(&self, q: [f64; 2]) -> f64 {
        match *self {
            WorldFlat::Circle { c, r } => (dist(c, q) - r).max(0.0),
            WorldFlat::Rect { c, half, yaw } => {
                let (s, co) = yaw.sin_cos();
                let d = sub(q, c);
                let local = [co * d[0] + s * d[1], -s * d[0] + co * d[1]];
                let ex = (local[0].abs() - half[0]).max(0.0);
                let ey = (local[1].abs() - half[1]).max(0.0);
                ex.hypot(ey)
            }
        }
    }

    pub(crate) fn corners(&self) -> Vec<[f64; 2]> {
        match *self {
            WorldFlat::Circle { c, .. } => vec![c],
            WorldFlat::Rect { c, half, yaw } => {
                let (s, co) = yaw.sin_cos();
                [[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]]
                    .iter()
                    .map(|[a, b]| {
                        let (lx, ly) = (a * half[0], b * half[1]);
                        [c[0] + co * lx - s * ly, c[1] + s * lx + co * ly]
                    })
                    .collect()
            }
        }
    }

    /// Gap between two parts, m (negative or 0 when they touch). Exact unless both are
    /// rectangles, where the smaller is taken as its bounding circle (conservative).
    pub(crate) fn gap(&self, other: &WorldFlat) -> f64 {
        match (*self, *other) {
            (WorldFlat::Circle { c, r }, o) | (o, WorldFlat::Circle { c, r }) => {
                if let WorldFlat::Circle { c: c2, r: r2 } = o { dist(c, c2) - r - r2 } else { o.distance_to(c) - r }
            }
            (a @ WorldFlat::Rect { half: ha, .. }, b @ WorldFlat::Rect { half: hb, .. }) => {
                let (big, small, hs) = if ha[0].hypot(ha[1]) >= hb[0].hypot(hb[1]) { (a, b, hb) } else { (b, a, ha) };
                let WorldFlat::Rect { c, .. } = small else { return 0.0 };
                big.distance_to(c) - hs[0].hypot(hs[1])
            }
        }
    }
}

pub(crate) fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

pub(crate) fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

pub(crate) fn midpoint(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0]
}

#[cfg(test)]
mod tests;
