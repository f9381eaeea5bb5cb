//! Between the judges' protobuf messages and the stack's: the course announcement both ways,
//! our task reports out, and the heartbeat from the vehicle's state.
//!
//! Everything that arrives from the broker is untrusted: every conversion checks what it takes
//! (finite numbers, latitudes and longitudes in range, known enum values, bounded lists, bodies
//! present) and refuses with a [`ConvertError`] naming the field, never a panic. Geodetic and
//! ENU meet only through [`GeoOrigin::to_enu`] and [`GeoOrigin::to_geodetic`], the stack's one
//! conversion, so the judges' map and the stack's plane agree.

use crate::proto;
use robotx_msgs::{
    Briefing, Colour, FixedStr, FixedVec, GeoOrigin, MAX_REGION, Point2, Region, Shape, Stamp, TaskBrief, TaskId,
};

/// Why a message was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConvertError {
    /// The bytes are not the message.
    #[error("not a valid {message} protobuf: {reason}")]
    Decode {
        /// The message expected.
        message: &'static str,
        /// prost's reason.
        reason: String,
    },
    /// A number that must be finite is not.
    #[error("{field}: {value} is not a finite number")]
    NotFinite {
        /// The field.
        field: String,
        /// Its value.
        value: f64,
    },
    /// A latitude or longitude outside the globe.
    #[error("{field}: {value} is outside {lo}..={hi} degrees")]
    OutOfRange {
        /// The field.
        field: String,
        /// Its value.
        value: f64,
        /// Lowest allowed.
        lo: f64,
        /// Highest allowed.
        hi: f64,
    },
    /// A list longer than the stack's fixed-size message holds.
    #[error("{field}: {count} entries, at most {max} fit")]
    TooMany {
        /// The field.
        field: String,
        /// Entries given.
        count: usize,
        /// Capacity.
        max: usize,
    },
    /// A polygon with fewer than three corners where one is required.
    #[error("{field}: {count} corners, a polygon needs at least 3")]
    TooFewCorners {
        /// The field.
        field: String,
        /// Corners given.
        count: usize,
    },
    /// An enum value this side does not know.
    #[error("{field}: unknown {kind} value {value}")]
    UnknownEnum {
        /// The field.
        field: String,
        /// The enum.
        kind: &'static str,
        /// The value on the wire.
        value: i32,
    },
    /// A required part (a oneof body) is absent.
    #[error("{field} is missing")]
    Missing {
        /// The field.
        field: &'static str,
    },
    /// Anything else wrong with a field.
    #[error("{field}: {reason}")]
    Invalid {
        /// The field.
        field: String,
        /// Why.
        reason: String,
    },
}

/// Decodes a protobuf message, refusing bad bytes with the message's name.
pub fn decode<M: prost::Message + Default>(message: &'static str, bytes: &[u8]) -> Result<M, ConvertError> {
    M::decode(bytes).map_err(|e| ConvertError::Decode { message, reason: e.to_string() })
}

fn finite(field: &str, v: f64) -> Result<f64, ConvertError> {
    if v.is_finite() { Ok(v) } else { Err(ConvertError::NotFinite { field: field.into(), value: v }) }
}

fn in_range(field: &str, v: f64, lo: f64, hi: f64) -> Result<f64, ConvertError> {
    let v = finite(field, v)?;
    if (lo..=hi).contains(&v) { Ok(v) } else { Err(ConvertError::OutOfRange { field: field.into(), value: v, lo, hi }) }
}

fn latlng(field: &str, p: &proto::LatLng) -> Result<(f64, f64), ConvertError> {
    Ok((
        in_range(&format!("{field}.latitude"), p.latitude, -90.0, 90.0)?,
        in_range(&format!("{field}.longitude"), p.longitude, -180.0, 180.0)?,
    ))
}

/// A stamp as a protobuf timestamp (floor seconds, non-negative nanos, as Google's).
pub fn timestamp(s: Stamp) -> proto::Timestamp {
    let ns = s.nanos();
    proto::Timestamp { seconds: ns.div_euclid(1_000_000_000), nanos: ns.rem_euclid(1_000_000_000) as i32 }
}

/// A protobuf timestamp as a stamp; refuses nanos outside 0..1e9 and times past `i64` ns.
pub fn stamp(field: &str, t: &proto::Timestamp) -> Result<Stamp, ConvertError> {
    if !(0..1_000_000_000).contains(&t.nanos) {
        return Err(ConvertError::Invalid {
            field: format!("{field}.nanos"),
            reason: format!("{} is outside 0..1e9", t.nanos),
        });
    }
    t.seconds
        .checked_mul(1_000_000_000)
        .and_then(|s| s.checked_add(i64::from(t.nanos)))
        .map(Stamp::from_nanos)
        .ok_or_else(|| ConvertError::Invalid {
            field: format!("{field}.seconds"),
            reason: format!("{} s does not fit a nanosecond stamp", t.seconds),
        })
}

macro_rules! enum_map {
    ($to:ident, $from:ident, $ours:ident, $theirs:ident, $kind:literal, [$($o:ident <=> $t:ident),* $(,)?]) => {
        /// Ours to the wire's.
        pub fn $to(v: $ours) -> proto::$theirs {
            match v { $($ours::$o => proto::$theirs::$t,)* }
        }
        /// The wire's (an `i32`) to ours; an unknown value is refused.
        pub fn $from(field: &str, v: i32) -> Result<$ours, ConvertError> {
            match proto::$theirs::try_from(v) {
                $(Ok(proto::$theirs::$t) => Ok($ours::$o),)*
                Err(_) => Err(ConvertError::UnknownEnum { field: field.into(), kind: $kind, value: v }),
            }
        }
    };
}

enum_map!(colour_to_proto, colour_from_proto, Colour, Colour, "Colour", [
    Unknown <=> Unknown, Red <=> Red, Green <=> Green, Orange <=> Orange, Yellow <=> Yellow,
    Blue <=> Blue, White <=> White, Black <=> Black,
]);
enum_map!(shape_to_proto, shape_from_proto, Shape, Shape, "Shape", [
    Unknown <=> Unknown, Circle <=> Circle, Triangle <=> Triangle, Cross <=> Cross,
]);
enum_map!(task_to_proto, task_from_proto, TaskId, Task, "Task", [
    None <=> None, Navigation <=> Navigation, Acoustic <=> Acoustic, Docking <=> Docking,
    LightBuoy <=> LightBuoy, Obstacles <=> Obstacles,
]);

fn point_to_latlng(field: &str, o: &GeoOrigin, p: &Point2) -> Result<proto::LatLng, ConvertError> {
    let (x, y) = (finite(&format!("{field}.x"), p.x)?, finite(&format!("{field}.y"), p.y)?);
    let (latitude, longitude) = o.to_geodetic(x, y);
    Ok(proto::LatLng { latitude, longitude })
}

fn latlng_to_point(field: &str, o: &GeoOrigin, p: &proto::LatLng) -> Result<Point2, ConvertError> {
    let (lat, lon) = latlng(field, p)?;
    let (x, y) = o.to_enu(lat, lon);
    Ok(Point2 { x, y })
}

fn area_to_proto(field: &str, o: &GeoOrigin, r: &Region) -> Result<proto::Area, ConvertError> {
    let corners = r
        .corners
        .iter()
        .enumerate()
        .map(|(i, p)| point_to_latlng(&format!("{field}.corners[{i}]"), o, p))
        .collect::<Result<_, _>>()?;
    Ok(proto::Area { corners })
}

fn area_from_proto(field: &str, o: &GeoOrigin, a: Option<&proto::Area>) -> Result<Region, ConvertError> {
    let Some(a) = a else { return Ok(Region::default()) };
    if a.corners.len() > MAX_REGION {
        return Err(ConvertError::TooMany {
            field: format!("{field}.corners"),
            count: a.corners.len(),
            max: MAX_REGION,
        });
    }
    let mut r = Region::default();
    for (i, c) in a.corners.iter().enumerate() {
        let p = latlng_to_point(&format!("{field}.corners[{i}]"), o, c)?;
        // Cannot fail: the count was checked above.
        let _ = r.corners.push(p);
    }
    Ok(r)
}

/// The course message announcing `b`. The boundary goes out closed (its first corner repeated),
/// every ENU point through `b.origin`. Refuses non-finite numbers.
pub fn course_from_briefing(b: &Briefing) -> Result<proto::RxCourse, ConvertError> {
    let o = &b.origin;
    let origin = proto::GeoOrigin {
        latitude: in_range("origin.latitude", o.lat_deg, -90.0, 90.0)?,
        longitude: in_range("origin.longitude", o.lon_deg, -180.0, 180.0)?,
        altitude_m: finite("origin.altitude_m", o.alt_m)?,
    };
    let mut boundary = b
        .boundary
        .iter()
        .enumerate()
        .map(|(i, p)| point_to_latlng(&format!("boundary[{i}]"), o, p))
        .collect::<Result<Vec<_>, _>>()?;
    if let Some(&first) = boundary.first() {
        boundary.push(first);
    }
    let tasks = b
        .tasks
        .iter()
        .enumerate()
        .map(|(i, t)| {
            Ok(proto::TaskArea {
                task: task_to_proto(t.task) as i32,
                area: Some(area_to_proto(&format!("tasks[{i}].area"), o, &t.area)?),
                time_limit_s: finite(&format!("tasks[{i}].time_limit_s"), t.time_limit_s)?,
            })
        })
        .collect::<Result<_, ConvertError>>()?;
    Ok(proto::RxCourse {
        course_id: b.course.as_str().to_string(),
        pinger_frequency_hz: finite("pinger_frequency_hz", b.pinger_hz)?,
        boundary,
        sent_at: Some(timestamp(b.stamp)),
        run_time_s: finite("run_time_s", b.run_time_s)?,
        tasks,
        gate_left: colour_to_proto(b.gate_left) as i32,
        gate_right: colour_to_proto(b.gate_right) as i32,
        dock_symbol: shape_to_proto(b.dock_symbol) as i32,
        dock_dwell_s: finite("dock_dwell_s", b.dock_dwell_s)?,
        entry_colour: colour_to_proto(b.entry_colour) as i32,
        exit_colour: colour_to_proto(b.exit_colour) as i32,
        entry_area: Some(area_to_proto("entry_area", o, &b.entry_area)?),
        exit_area: Some(area_to_proto("exit_area", o, &b.exit_area)?),
        origin: Some(origin),
    })
}

/// The briefing a course message announces.
///
/// The ENU origin is the extension field `origin`; a course without it (the official schema has
/// none) is drawn about its first boundary corner at height 0. The boundary may come closed (last
/// corner = first, as published) or open; it needs 3 to 16 distinct corners. Refuses what does
/// not fit the fixed-size `Briefing`, NaN and out-of-range coordinates, unknown enum values.
pub fn briefing_from_course(c: &proto::RxCourse) -> Result<Briefing, ConvertError> {
    let mut corners = c.boundary.as_slice();
    if let [first, .., last] = corners
        && first == last
    {
        corners = &corners[..corners.len() - 1];
    }
    const MAX_BOUNDARY: usize = 16;
    if corners.len() > MAX_BOUNDARY {
        return Err(ConvertError::TooMany { field: "boundary".into(), count: corners.len(), max: MAX_BOUNDARY });
    }
    if corners.len() < 3 {
        return Err(ConvertError::TooFewCorners { field: "boundary".into(), count: corners.len() });
    }
    let origin = match &c.origin {
        Some(o) => GeoOrigin {
            lat_deg: in_range("origin.latitude", o.latitude, -90.0, 90.0)?,
            lon_deg: in_range("origin.longitude", o.longitude, -180.0, 180.0)?,
            alt_m: finite("origin.altitude_m", o.altitude_m)?,
        },
        None => {
            let (lat_deg, lon_deg) = latlng("boundary[0]", &corners[0])?;
            GeoOrigin { lat_deg, lon_deg, alt_m: 0.0 }
        }
    };
    let course = FixedStr::try_from_str(&c.course_id).map_err(|_| ConvertError::Invalid {
        field: "course_id".into(),
        reason: format!("{} bytes, at most 32 fit", c.course_id.len()),
    })?;
    let mut boundary = FixedVec::new();
    for (i, p) in corners.iter().enumerate() {
        let _ = boundary.push(latlng_to_point(&format!("boundary[{i}]"), &origin, p)?);
    }
    let mut tasks = FixedVec::<TaskBrief, 5>::new();
    if c.tasks.len() > 5 {
        return Err(ConvertError::TooMany { field: "tasks".into(), count: c.tasks.len(), max: 5 });
    }
    for (i, t) in c.tasks.iter().enumerate() {
        let _ = tasks.push(TaskBrief {
            task: task_from_proto(&format!("tasks[{i}].task"), t.task)?,
            area: area_from_proto(&format!("tasks[{i}].area"), &origin, t.area.as_ref())?,
            time_limit_s: finite(&format!("tasks[{i}].time_limit_s"), t.time_limit_s)?,
        });
    }
    Ok(Briefing {
        stamp: match &c.sent_at {
            Some(t) => stamp("sent_at", t)?,
            None => Stamp::ZERO,
        },
        course,
        origin,
        boundary,
        run_time_s: finite("run_time_s", c.run_time_s)?,
        tasks,
        gate_left: colour_from_proto("gate_left", c.gate_left)?,
        gate_right: colour_from_proto("gate_right", c.gate_right)?,
        pinger_hz: finite("pinger_frequency_hz", c.pinger_frequency_hz)?,
        dock_symbol: shape_from_proto("dock_symbol", c.dock_symbol)?,
        dock_dwell_s: finite("dock_dwell_s", c.dock_dwell_s)?,
        entry_colour: colour_from_proto("entry_colour", c.entry_colour)?,
        exit_colour: colour_from_proto("exit_colour", c.exit_colour)?,
        entry_area: area_from_proto("entry_area", &origin, c.entry_area.as_ref())?,
        exit_area: area_from_proto("exit_area", &origin, c.exit_area.as_ref())?,
    })
}

/// Our task report as the judges' (its `stamp` and ENU `position` stay home: the judges take
/// the report's `sent_at` and the position in lat/lng). A report of `TaskId::None` has no body
/// and is refused; so are non-finite numbers.
pub fn task_report_to_proto(r: &robotx_msgs::TaskReport) -> Result<proto::TaskReport, ConvertError> {
    use proto::task_report::Body;
    let body = match r.task {
        TaskId::None => return Err(ConvertError::Missing { field: "task (a report of TaskId::None has no body)" }),
        TaskId::Navigation => Body::Navigation(proto::NavigationReport {}),
        TaskId::Acoustic => Body::Acoustic(proto::AcousticReport {
            position: Some(proto::LatLng {
                latitude: in_range("lat_deg", r.lat_deg, -90.0, 90.0)?,
                longitude: in_range("lon_deg", r.lon_deg, -180.0, 180.0)?,
            }),
            colour: colour_to_proto(r.colour) as i32,
        }),
        TaskId::Docking => Body::Docking(proto::DockingReport { shape: shape_to_proto(r.shape) as i32, bay: r.bay }),
        TaskId::LightBuoy => Body::LightBuoy(proto::LightBuoyReport {
            sequence: r.sequence.iter().map(|&c| colour_to_proto(c) as i32).collect(),
        }),
        TaskId::Obstacles => Body::Obstacles(proto::ObstaclesReport {}),
    };
    Ok(proto::TaskReport {
        body: Some(body),
        confidence: finite("confidence", f64::from(r.confidence))? as f32,
        text: r.text.as_str().to_string(),
    })
}

/// The judges' task report as ours (what the judges' side scores against): the position in ENU
/// through `origin`. Refuses a missing body, a light sequence not of three, unknown enums.
pub fn task_report_from_proto(
    p: &proto::TaskReport,
    origin: &GeoOrigin,
) -> Result<robotx_msgs::TaskReport, ConvertError> {
    use proto::task_report::Body;
    let mut r = robotx_msgs::TaskReport {
        confidence: finite("confidence", f64::from(p.confidence))? as f32,
        text: FixedStr::try_from_str(&p.text).map_err(|_| ConvertError::Invalid {
            field: "text".into(),
            reason: format!("{} bytes, at most 64 fit", p.text.len()),
        })?,
        bay: -1,
        ..Default::default()
    };
    match p.body.as_ref().ok_or(ConvertError::Missing { field: "task_report.body" })? {
        Body::Navigation(_) => r.task = TaskId::Navigation,
        Body::Obstacles(_) => r.task = TaskId::Obstacles,
        Body::Acoustic(a) => {
            r.task = TaskId::Acoustic;
            let pos = a.position.as_ref().ok_or(ConvertError::Missing { field: "acoustic.position" })?;
            let (lat, lon) = latlng("acoustic.position", pos)?;
            let (x, y) = origin.to_enu(lat, lon);
            (r.lat_deg, r.lon_deg, r.position) = (lat, lon, Point2 { x, y });
            r.colour = colour_from_proto("acoustic.colour", a.colour)?;
        }
        Body::Docking(d) => {
            r.task = TaskId::Docking;
            r.shape = shape_from_proto("docking.shape", d.shape)?;
            r.bay = d.bay;
        }
        Body::LightBuoy(l) => {
            r.task = TaskId::LightBuoy;
            if l.sequence.len() != 3 {
                return Err(ConvertError::Invalid {
                    field: "light_buoy.sequence".into(),
                    reason: format!("{} colours, the sequence has 3", l.sequence.len()),
                });
            }
            for (i, &c) in l.sequence.iter().enumerate() {
                r.sequence[i] = colour_from_proto(&format!("light_buoy.sequence[{i}]"), c)?;
            }
        }
    }
    Ok(r)
}
