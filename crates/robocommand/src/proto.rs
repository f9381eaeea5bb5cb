//! The RoboCommand messages, mirroring `proto/robocommand.proto` field by field.
//!
//! Hand-written prost derives rather than `prost-build` output, so building this crate needs no
//! `protoc`; `tests/python_decoder.rs` compiles the `.proto` with Debian's `protoc` and decodes
//! these bytes with Python's protobuf (and the reverse), which keeps the two in step. Enum
//! fields are `i32` on the wire, as prost has them: an unknown value survives decoding and is
//! refused by the conversions ([`crate::convert`]), never silently mapped.
//!
//! Fields numbered 100 and up are this project's extensions (see the `.proto`).

/// Same shape as `google.protobuf.Timestamp`.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct Timestamp {
    /// Seconds since the epoch.
    #[prost(int64, tag = "1")]
    pub seconds: i64,
    /// 0 ..= 999,999,999.
    #[prost(int32, tag = "2")]
    pub nanos: i32,
}

/// A WGS-84 point, degrees.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct LatLng {
    /// Degrees north.
    #[prost(double, tag = "1")]
    pub latitude: f64,
    /// Degrees east.
    #[prost(double, tag = "2")]
    pub longitude: f64,
}

/// Buoy, gate and light colours.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum Colour {
    /// `COLOUR_UNKNOWN`.
    Unknown = 0,
    /// `COLOUR_RED`.
    Red = 1,
    /// `COLOUR_GREEN`.
    Green = 2,
    /// `COLOUR_ORANGE`.
    Orange = 3,
    /// `COLOUR_YELLOW`.
    Yellow = 4,
    /// `COLOUR_BLUE`.
    Blue = 5,
    /// `COLOUR_WHITE`.
    White = 6,
    /// `COLOUR_BLACK`.
    Black = 7,
}

/// Dock placard symbols.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum Shape {
    /// `SHAPE_UNKNOWN`.
    Unknown = 0,
    /// `SHAPE_CIRCLE`.
    Circle = 1,
    /// `SHAPE_TRIANGLE`.
    Triangle = 2,
    /// `SHAPE_CROSS`.
    Cross = 3,
}

/// The 2014 tasks; `None` in a heartbeat ends an attempt.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum Task {
    /// `TASK_NONE`.
    None = 0,
    /// `TASK_NAVIGATION`.
    Navigation = 1,
    /// `TASK_ACOUSTIC`.
    Acoustic = 2,
    /// `TASK_DOCKING`.
    Docking = 3,
    /// `TASK_LIGHT_BUOY`.
    LightBuoy = 4,
    /// `TASK_OBSTACLES`.
    Obstacles = 5,
}

/// The vehicle's control state; 0 is the safe one.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum VehicleState {
    /// `STATE_KILLED`.
    Killed = 0,
    /// `STATE_MANUAL`.
    Manual = 1,
    /// `STATE_AUTO`.
    Auto = 2,
}

/// Vehicle kinds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum VehicleType {
    /// `VEHICLE_TYPE_UNSPECIFIED`.
    Unspecified = 0,
    /// `VEHICLE_TYPE_USV`.
    Usv = 1,
    /// `VEHICLE_TYPE_UUV`.
    Uuv = 2,
    /// `VEHICLE_TYPE_UAV`.
    Uav = 3,
}

/// A polygon, corners counter-clockwise, not closed (extension).
#[derive(Clone, PartialEq, prost::Message)]
pub struct Area {
    /// The corners.
    #[prost(message, repeated, tag = "1")]
    pub corners: Vec<LatLng>,
}

/// One task as announced (extension).
#[derive(Clone, PartialEq, prost::Message)]
pub struct TaskArea {
    /// [`Task`].
    #[prost(enumeration = "Task", tag = "1")]
    pub task: i32,
    /// Where it is.
    #[prost(message, optional, tag = "2")]
    pub area: Option<Area>,
    /// Time limit from entering it, s.
    #[prost(double, tag = "3")]
    pub time_limit_s: f64,
}

/// The ENU origin (extension).
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct GeoOrigin {
    /// Degrees north.
    #[prost(double, tag = "1")]
    pub latitude: f64,
    /// Degrees east.
    #[prost(double, tag = "2")]
    pub longitude: f64,
    /// Above the ellipsoid, m.
    #[prost(double, tag = "3")]
    pub altitude_m: f64,
}

/// The course announcement (retained on `robocommand/robotx/course`).
#[derive(Clone, PartialEq, prost::Message)]
pub struct RxCourse {
    /// The course's name.
    #[prost(string, tag = "1")]
    pub course_id: String,
    /// The pinger's frequency, Hz.
    #[prost(double, tag = "2")]
    pub pinger_frequency_hz: f64,
    /// The boundary, counter-clockwise, closed (last = first).
    #[prost(message, repeated, tag = "3")]
    pub boundary: Vec<LatLng>,
    /// When the judges sent it.
    #[prost(message, optional, tag = "4")]
    pub sent_at: Option<Timestamp>,
    /// Extension: the run's time, s.
    #[prost(double, tag = "100")]
    pub run_time_s: f64,
    /// Extension: the tasks.
    #[prost(message, repeated, tag = "101")]
    pub tasks: Vec<TaskArea>,
    /// Extension: task 1, the colour to leave to port.
    #[prost(enumeration = "Colour", tag = "102")]
    pub gate_left: i32,
    /// Extension: task 1, the colour to leave to starboard.
    #[prost(enumeration = "Colour", tag = "103")]
    pub gate_right: i32,
    /// Extension: task 3, the bay's symbol.
    #[prost(enumeration = "Shape", tag = "104")]
    pub dock_symbol: i32,
    /// Extension: task 3, the dwell, s.
    #[prost(double, tag = "105")]
    pub dock_dwell_s: f64,
    /// Extension: task 5, the entry gate's colour.
    #[prost(enumeration = "Colour", tag = "106")]
    pub entry_colour: i32,
    /// Extension: task 5, the exit gate's colour.
    #[prost(enumeration = "Colour", tag = "107")]
    pub exit_colour: i32,
    /// Extension: task 5, the entry region.
    #[prost(message, optional, tag = "108")]
    pub entry_area: Option<Area>,
    /// Extension: task 5, the exit region.
    #[prost(message, optional, tag = "109")]
    pub exit_area: Option<Area>,
    /// Extension: the ENU origin.
    #[prost(message, optional, tag = "110")]
    pub origin: Option<GeoOrigin>,
}

/// A heartbeat, 2 Hz during a run.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct Heartbeat {
    /// [`VehicleState`].
    #[prost(enumeration = "VehicleState", tag = "1")]
    pub state: i32,
    /// Degrees north.
    #[prost(double, tag = "2")]
    pub latitude: f64,
    /// Degrees east.
    #[prost(double, tag = "3")]
    pub longitude: f64,
    /// Speed over ground, m/s.
    #[prost(double, tag = "4")]
    pub speed_mps: f64,
    /// Compass heading, degrees clockwise from North.
    #[prost(double, tag = "5")]
    pub heading_deg: f64,
    /// Roll, degrees.
    #[prost(double, tag = "6")]
    pub roll_deg: f64,
    /// Pitch, degrees.
    #[prost(double, tag = "7")]
    pub pitch_deg: f64,
    /// Altitude (UAV), m.
    #[prost(double, tag = "8")]
    pub altitude_m: f64,
    /// Depth (UUV), m.
    #[prost(double, tag = "9")]
    pub depth_m: f64,
    /// [`Task`].
    #[prost(enumeration = "Task", tag = "10")]
    pub current_task: i32,
    /// [`VehicleType`].
    #[prost(enumeration = "VehicleType", tag = "11")]
    pub vehicle_type: i32,
}

/// Task 1's report body.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct NavigationReport {}

/// Task 2's report body.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct AcousticReport {
    /// The pinger.
    #[prost(message, optional, tag = "1")]
    pub position: Option<LatLng>,
    /// The colour of the buoy closest to it.
    #[prost(enumeration = "Colour", tag = "2")]
    pub colour: i32,
}

/// Task 3's report body.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct DockingReport {
    /// The symbol.
    #[prost(enumeration = "Shape", tag = "1")]
    pub shape: i32,
    /// Bay, 0-based; -1 none.
    #[prost(int32, tag = "2")]
    pub bay: i32,
}

/// Task 4's report body.
#[derive(Clone, PartialEq, prost::Message)]
pub struct LightBuoyReport {
    /// Three colours in order.
    #[prost(enumeration = "Colour", repeated, tag = "1")]
    pub sequence: Vec<i32>,
}

/// Task 5's report body.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct ObstaclesReport {}

/// A task report.
#[derive(Clone, PartialEq, prost::Message)]
pub struct TaskReport {
    /// The task's body.
    #[prost(oneof = "task_report::Body", tags = "1, 2, 3, 4, 5")]
    pub body: Option<task_report::Body>,
    /// 0..1.
    #[prost(float, tag = "10")]
    pub confidence: f32,
    /// Free text.
    #[prost(string, tag = "11")]
    pub text: String,
}

/// [`TaskReport`]'s oneof.
pub mod task_report {
    /// One body per task.
    #[derive(Clone, PartialEq, prost::Oneof)]
    pub enum Body {
        /// Task 1.
        #[prost(message, tag = "1")]
        Navigation(super::NavigationReport),
        /// Task 2.
        #[prost(message, tag = "2")]
        Acoustic(super::AcousticReport),
        /// Task 3.
        #[prost(message, tag = "3")]
        Docking(super::DockingReport),
        /// Task 4.
        #[prost(message, tag = "4")]
        LightBuoy(super::LightBuoyReport),
        /// Task 5.
        #[prost(message, tag = "5")]
        Obstacles(super::ObstaclesReport),
    }
}

/// A report, team -> judges.
#[derive(Clone, PartialEq, prost::Message)]
pub struct RxReport {
    /// The team.
    #[prost(string, tag = "1")]
    pub team_id: String,
    /// The vehicle.
    #[prost(string, tag = "2")]
    pub vehicle_id: String,
    /// Strictly increasing per vehicle.
    #[prost(uint64, tag = "3")]
    pub seq: u64,
    /// When it was made.
    #[prost(message, optional, tag = "4")]
    pub sent_at: Option<Timestamp>,
    /// Heartbeat or task report.
    #[prost(oneof = "rx_report::Body", tags = "5, 6")]
    pub body: Option<rx_report::Body>,
    /// Extension: the run it belongs to ("" before any).
    #[prost(string, tag = "100")]
    pub run_id: String,
}

/// [`RxReport`]'s oneof.
pub mod rx_report {
    /// The body.
    #[derive(Clone, PartialEq, prost::Oneof)]
    pub enum Body {
        /// A heartbeat.
        #[prost(message, tag = "5")]
        Heartbeat(super::Heartbeat),
        /// A task report.
        #[prost(message, tag = "6")]
        TaskReport(super::TaskReport),
    }
}

/// A vehicle in a run declaration.
#[derive(Clone, PartialEq, prost::Message)]
pub struct DeclaredVehicle {
    /// Its id (the `<vehicle>` of its report topic).
    #[prost(string, tag = "1")]
    pub vehicle_id: String,
    /// [`VehicleType`].
    #[prost(enumeration = "VehicleType", tag = "2")]
    pub vehicle_type: i32,
}

/// A task and the tier attempted.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct TaskTier {
    /// [`Task`].
    #[prost(enumeration = "Task", tag = "1")]
    pub task: i32,
    /// 1 = basic.
    #[prost(uint32, tag = "2")]
    pub tier: u32,
}

/// A run declaration.
#[derive(Clone, PartialEq, prost::Message)]
pub struct RunDeclaration {
    /// Echoed by the `RunStart`.
    #[prost(uint64, tag = "1")]
    pub declaration_seq: u64,
    /// The vehicles.
    #[prost(message, repeated, tag = "2")]
    pub vehicles: Vec<DeclaredVehicle>,
    /// The tiers.
    #[prost(message, repeated, tag = "3")]
    pub task_tiers: Vec<TaskTier>,
}

/// A request, team -> judges.
#[derive(Clone, PartialEq, prost::Message)]
pub struct RxRequest {
    /// Strictly increasing per team.
    #[prost(uint64, tag = "1")]
    pub seq: u64,
    /// The request.
    #[prost(oneof = "rx_request::Body", tags = "2")]
    pub body: Option<rx_request::Body>,
    /// Extension: when it was made.
    #[prost(message, optional, tag = "100")]
    pub sent_at: Option<Timestamp>,
}

/// [`RxRequest`]'s oneof.
pub mod rx_request {
    /// The body.
    #[derive(Clone, PartialEq, prost::Oneof)]
    pub enum Body {
        /// Declare a run.
        #[prost(message, tag = "2")]
        RunDeclaration(super::RunDeclaration),
    }
}

/// The judges' answer to a declaration.
#[derive(Clone, PartialEq, prost::Message)]
pub struct RunStart {
    /// The declaration answered.
    #[prost(uint64, tag = "1")]
    pub declaration_seq: u64,
    /// The run's id.
    #[prost(string, tag = "2")]
    pub run_id: String,
}

/// What a task command asks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum TaskAction {
    /// `TASK_ACTION_UNSPECIFIED`.
    Unspecified = 0,
    /// `TASK_ACTION_START`.
    Start = 1,
    /// `TASK_ACTION_SKIP`.
    Skip = 2,
    /// `TASK_ACTION_END_RUN`.
    EndRun = 3,
}

/// A task command.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct TaskCommand {
    /// [`Task`].
    #[prost(enumeration = "Task", tag = "1")]
    pub task: i32,
    /// [`TaskAction`].
    #[prost(enumeration = "TaskAction", tag = "2")]
    pub action: i32,
}

/// A command, judges -> team.
#[derive(Clone, PartialEq, prost::Message)]
pub struct RxCommand {
    /// The command.
    #[prost(oneof = "rx_command::Body", tags = "1, 2")]
    pub body: Option<rx_command::Body>,
    /// Extension: the judges' sequence number.
    #[prost(uint64, tag = "100")]
    pub seq: u64,
    /// Extension: when it was sent.
    #[prost(message, optional, tag = "101")]
    pub sent_at: Option<Timestamp>,
    /// Extension: the run a task command belongs to.
    #[prost(string, tag = "102")]
    pub run_id: String,
}

/// [`RxCommand`]'s oneof.
pub mod rx_command {
    /// The body.
    #[derive(Clone, PartialEq, prost::Oneof)]
    pub enum Body {
        /// Start the declared run.
        #[prost(message, tag = "1")]
        RunStart(super::RunStart),
        /// A task command.
        #[prost(message, tag = "2")]
        TaskCommand(super::TaskCommand),
    }
}
