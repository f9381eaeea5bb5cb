//! How each topic is written to an MCAP log: JSON Schema (`jsonschema`) and JSON (`json`), as
//! Foxglove reads them.
//!
//! Where Foxglove has a well-known schema for the data it is used, so the log opens as a map, a
//! point cloud or an image without any plugin: `foxglove.LocationFix` (GPS fixes),
//! `foxglove.SceneUpdate` (obstacle polygons), `foxglove.PointCloud` (lidar) and
//! `foxglove.RawImage` (camera). Those messages also carry the exact robotx message under a
//! `robotx` property, which is what replay reads back. Every other topic uses our own schema,
//! `robotx.<Type>`, generated from the message type (see `crates/msgs`). Slice payloads travel as
//! base64 of their little-endian element bytes.
//!
//! Floats are written in shortest round-trip form and parsed exactly, so a logged message
//! decodes to the same bits.

use crate::BusError;
use base64::Engine;
use base64::engine::general_purpose::STANDARD as B64;
use robotx_msgs::{
    CameraFrameMeta, GpsFix, LidarPoint, LidarScanMeta, Message, ObstacleList, PixelFormat, SliceTopic, Stamp, Topic,
    topic,
};
use serde::Deserialize;
use serde_json::{Value, json};

/// A fixed-size topic's log format.
pub trait FixedFormat: Topic {
    /// Schema name.
    fn schema_name() -> String {
        format!("robotx.{}", <Self::Msg as schemars::JsonSchema>::schema_name())
    }
    /// JSON Schema text.
    fn schema() -> String {
        native_schema::<Self::Msg>()
    }
    /// Appends the JSON encoding of `m`.
    fn encode(m: &Self::Msg, out: &mut Vec<u8>) -> Result<(), BusError> {
        serde_json::to_writer(out, m).map_err(|e| codec_err(Self::NAME, e))
    }
    /// Parses a JSON encoding.
    fn decode(b: &[u8]) -> Result<Self::Msg, BusError> {
        serde_json::from_slice(b).map_err(|e| codec_err(Self::NAME, e))
    }
}

/// A slice topic's log format.
pub trait SliceFormat: SliceTopic {
    /// Schema name.
    fn schema_name() -> String;
    /// JSON Schema text.
    fn schema() -> String;
    /// Appends the JSON encoding of a sample.
    fn encode(meta: &Self::Meta, data: &[Self::Elem], out: &mut Vec<u8>) -> Result<(), BusError>;
    /// Parses a JSON encoding.
    fn decode(b: &[u8]) -> Result<(Self::Meta, Vec<Self::Elem>), BusError>;
}

fn codec_err(topic: &str, e: impl core::fmt::Display) -> BusError {
    BusError::Codec { topic: topic.to_string(), what: e.to_string() }
}

fn native_schema<M: Message>() -> String {
    let mut s = schemars::schema_for!(M);
    s.insert("title".into(), Value::String(format!("robotx.{}", M::schema_name())));
    s.to_value().to_string()
}

/// Foxglove's `time` object.
fn fox_time(s: Stamp) -> Value {
    let ns = s.0.max(0);
    json!({ "sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000 })
}

const TIME_SCHEMA: &str = r#"{"type":"object","title":"time","properties":{"sec":{"type":"integer","minimum":0},"nsec":{"type":"integer","minimum":0,"maximum":999999999}}}"#;
const VEC3_SCHEMA: &str =
    r#"{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}}"#;
const QUAT_SCHEMA: &str = r#"{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},"w":{"type":"number"}}}"#;
const COLOR_SCHEMA: &str = r#"{"type":"object","properties":{"r":{"type":"number"},"g":{"type":"number"},"b":{"type":"number"},"a":{"type":"number"}}}"#;

fn fox_schema(name: &str, description: &str, properties: &str, native: &str) -> String {
    let pose = format!(r#"{{"type":"object","properties":{{"position":{VEC3_SCHEMA},"orientation":{QUAT_SCHEMA}}}}}"#);
    let props = properties
        .replace("$TIME", TIME_SCHEMA)
        .replace("$VEC3", VEC3_SCHEMA)
        .replace("$POSE", &pose)
        .replace("$COLOR", COLOR_SCHEMA);
    format!(
        r#"{{"title":"{name}","description":"{description}","type":"object","properties":{{{props},"robotx":{{"type":"object","description":"The exact robotx message ({native}), read back by replay"}}}}}}"#
    )
}

/// The native message carried in a Foxglove-shaped record.
#[derive(Deserialize)]
struct Carried<M> {
    robotx: M,
}

/// Carried metadata plus base64 data.
#[derive(Deserialize)]
struct CarriedData<M> {
    robotx: M,
    data: String,
}

/// Every topic of the table gets our own format unless it has a Foxglove one (an arm here and
/// an `impl` below): a topic added to the table is logged without a line written here.
macro_rules! native_format {
    (fixed Fix) => {};
    (fixed Obstacles) => {};
    (slice LidarScan) => {};
    (slice CameraFrame) => {};
    (fixed $t:ident) => {
        impl FixedFormat for topic::$t {}
    };
    (slice $t:ident) => {
        native_slice!($t);
    };
}

impl FixedFormat for topic::Fix {
    fn schema_name() -> String {
        "foxglove.LocationFix".into()
    }
    fn schema() -> String {
        fox_schema(
            "foxglove.LocationFix",
            "A navigation satellite fix",
            r#""timestamp":$TIME,"frame_id":{"type":"string"},"latitude":{"type":"number"},"longitude":{"type":"number"},"altitude":{"type":"number"},"position_covariance":{"type":"array","items":{"type":"number"},"minItems":9,"maxItems":9},"position_covariance_type":{"title":"foxglove.PositionCovarianceType","oneOf":[{"title":"UNKNOWN","const":0},{"title":"APPROXIMATED","const":1},{"title":"DIAGONAL_KNOWN","const":2},{"title":"KNOWN","const":3}]},"heading":{"type":"number"},"velocity":$VEC3,"color":$COLOR,"metadata":{"type":"array","items":{"type":"object","properties":{"key":{"type":"string"},"value":{"type":"string"}}}}"#,
            "robotx.GpsFix",
        )
    }
    fn encode(m: &GpsFix, out: &mut Vec<u8>) -> Result<(), BusError> {
        let var = (m.sigma_h_m as f64).powi(2);
        let (cov, kind) =
            if m.sigma_h_m > 0.0 { ([var, 0., 0., 0., var, 0., 0., 0., 4.0 * var], 1) } else { ([0.0; 9], 0) };
        let v = json!({
            "timestamp": fox_time(m.stamp),
            "frame_id": "gps",
            "latitude": m.lat_deg,
            "longitude": m.lon_deg,
            "altitude": m.alt_m,
            "position_covariance": cov,
            "position_covariance_type": kind,
            "robotx": m,
        });
        serde_json::to_writer(out, &v).map_err(|e| codec_err(Self::NAME, e))
    }
    fn decode(b: &[u8]) -> Result<GpsFix, BusError> {
        serde_json::from_slice::<Carried<GpsFix>>(b).map(|c| c.robotx).map_err(|e| codec_err(Self::NAME, e))
    }
}

impl FixedFormat for topic::Obstacles {
    fn schema_name() -> String {
        "foxglove.SceneUpdate".into()
    }
    fn schema() -> String {
        let line = r#"{"type":"object","properties":{"type":{"title":"foxglove.LineType","oneOf":[{"title":"LINE_STRIP","const":0},{"title":"LINE_LOOP","const":1},{"title":"LINE_LIST","const":2}]},"pose":$POSE,"thickness":{"type":"number"},"scale_invariant":{"type":"boolean"},"points":{"type":"array","items":$VEC3},"color":$COLOR,"colors":{"type":"array","items":$COLOR},"indices":{"type":"array","items":{"type":"integer","minimum":0}}}}"#;
        // The other primitives, which the log never writes, typed so the schema is Foxglove's.
        let arrow = r#"{"type":"object","properties":{"pose":$POSE,"shaft_length":{"type":"number"},"shaft_diameter":{"type":"number"},"head_length":{"type":"number"},"head_diameter":{"type":"number"},"color":$COLOR}}"#;
        let solid = r#"{"type":"object","properties":{"pose":$POSE,"size":$VEC3,"color":$COLOR}}"#;
        let cylinder = r#"{"type":"object","properties":{"pose":$POSE,"size":$VEC3,"bottom_scale":{"type":"number"},"top_scale":{"type":"number"},"color":$COLOR}}"#;
        let triangles = r#"{"type":"object","properties":{"pose":$POSE,"points":{"type":"array","items":$VEC3},"color":$COLOR,"colors":{"type":"array","items":$COLOR},"indices":{"type":"array","items":{"type":"integer","minimum":0}}}}"#;
        let text = r#"{"type":"object","properties":{"pose":$POSE,"billboard":{"type":"boolean"},"font_size":{"type":"number"},"scale_invariant":{"type":"boolean"},"color":$COLOR,"text":{"type":"string"}}}"#;
        let model = r#"{"type":"object","properties":{"pose":$POSE,"scale":$VEC3,"color":$COLOR,"override_color":{"type":"boolean"},"url":{"type":"string"},"media_type":{"type":"string"},"data":{"type":"string","contentEncoding":"base64"}}}"#;
        let entity = format!(
            r#"{{"type":"object","properties":{{"timestamp":$TIME,"frame_id":{{"type":"string"}},"id":{{"type":"string"}},"lifetime":{{"type":"object","properties":{{"sec":{{"type":"integer"}},"nsec":{{"type":"integer"}}}}}},"frame_locked":{{"type":"boolean"}},"metadata":{{"type":"array","items":{{"type":"object","properties":{{"key":{{"type":"string"}},"value":{{"type":"string"}}}}}}}},"arrows":{{"type":"array","items":{arrow}}},"cubes":{{"type":"array","items":{solid}}},"spheres":{{"type":"array","items":{solid}}},"cylinders":{{"type":"array","items":{cylinder}}},"lines":{{"type":"array","items":{line}}},"triangles":{{"type":"array","items":{triangles}}},"texts":{{"type":"array","items":{text}}},"models":{{"type":"array","items":{model}}}}}}}"#
        );
        let props = format!(
            r#""deletions":{{"type":"array","items":{{"type":"object","properties":{{"timestamp":$TIME,"type":{{"title":"foxglove.SceneEntityDeletionType","oneOf":[{{"title":"MATCHING_ID","const":0}},{{"title":"ALL","const":1}}]}},"id":{{"type":"string"}}}}}}}},"entities":{{"type":"array","items":{entity}}}"#
        );
        fox_schema(
            "foxglove.SceneUpdate",
            "An update to the entities displayed in a 3D scene",
            &props,
            "robotx.ObstacleList",
        )
    }
    fn encode(m: &ObstacleList, out: &mut Vec<u8>) -> Result<(), BusError> {
        let t = fox_time(m.stamp);
        let entities: Vec<Value> = m
            .obstacles
            .iter()
            .map(|o| {
                let pts: Vec<Value> = o.polygon.iter().map(|p| json!({"x": p.x, "y": p.y, "z": 0.0})).collect();
                json!({
                    "timestamp": t, "frame_id": "enu", "id": format!("obstacle/{}", o.id),
                    "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": false,
                    "metadata": [{"key": "feature_id", "value": o.feature_id.to_string()}],
                    "arrows": [], "cubes": [], "spheres": [], "cylinders": [], "triangles": [], "texts": [], "models": [],
                    "lines": [{
                        "type": 1,
                        "pose": {"position": {"x": 0.0, "y": 0.0, "z": 0.0}, "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
                        "thickness": 0.1, "scale_invariant": false, "points": pts,
                        "color": {"r": 1.0, "g": 0.3, "b": 0.1, "a": 1.0}, "colors": [], "indices": []
                    }]
                })
            })
            .collect();
        let deletions: Vec<Value> =
            m.resolved.iter().map(|id| json!({"timestamp": t, "type": 0, "id": format!("obstacle/{id}")})).collect();
        let v = json!({ "deletions": deletions, "entities": entities, "robotx": m });
        serde_json::to_writer(out, &v).map_err(|e| codec_err(Self::NAME, e))
    }
    fn decode(b: &[u8]) -> Result<ObstacleList, BusError> {
        serde_json::from_slice::<Carried<ObstacleList>>(b).map(|c| c.robotx).map_err(|e| codec_err(Self::NAME, e))
    }
}

/// Appends `,"data":"<base64>"}` to `out`, encoding in place (no intermediate string).
fn append_b64_data_and_close(out: &mut Vec<u8>, bytes: &[u8]) {
    out.extend_from_slice(br#","data":""#);
    let start = out.len();
    let n = base64::encoded_len(bytes.len(), true).unwrap_or(0);
    out.resize(start + n, 0);
    let written = B64.encode_slice(bytes, &mut out[start..]).unwrap_or(0);
    out.truncate(start + written);
    out.extend_from_slice(b"\"}");
}

/// Decodes base64 into a vector of plain-old-data elements.
fn b64_elems<E: bytemuck::Pod>(topic: &str, s: &str) -> Result<Vec<E>, BusError> {
    let bytes = B64.decode(s).map_err(|e| codec_err(topic, e))?;
    let size = core::mem::size_of::<E>();
    if size == 0 || bytes.len() % size != 0 {
        return Err(codec_err(
            topic,
            format!("{} data bytes are not a whole number of {size}-byte elements", bytes.len()),
        ));
    }
    let mut v = vec![E::zeroed(); bytes.len() / size];
    bytemuck::cast_slice_mut::<E, u8>(&mut v).copy_from_slice(&bytes);
    Ok(v)
}

/// Writes the opening of a JSON object from `head` (which must serialise to an object) without
/// its closing brace, so raw fields can follow.
fn open_object(topic: &str, head: &Value, out: &mut Vec<u8>) -> Result<(), BusError> {
    let start = out.len();
    serde_json::to_writer(&mut *out, head).map_err(|e| codec_err(topic, e))?;
    if out.len() < start + 2 || out.last() != Some(&b'}') {
        return Err(codec_err(topic, "header did not encode as an object"));
    }
    out.pop();
    Ok(())
}

impl SliceFormat for topic::LidarScan {
    fn schema_name() -> String {
        "foxglove.PointCloud".into()
    }
    fn schema() -> String {
        fox_schema(
            "foxglove.PointCloud",
            "A collection of N-dimensional points, which may contain additional fields with information like normals, intensity, etc.",
            r#""timestamp":$TIME,"frame_id":{"type":"string"},"pose":$POSE,"point_stride":{"type":"integer","minimum":0},"fields":{"type":"array","items":{"type":"object","properties":{"name":{"type":"string"},"offset":{"type":"integer","minimum":0},"type":{"title":"foxglove.NumericType","oneOf":[{"title":"UNKNOWN","const":0},{"title":"UINT8","const":1},{"title":"INT8","const":2},{"title":"UINT16","const":3},{"title":"INT16","const":4},{"title":"UINT32","const":5},{"title":"INT32","const":6},{"title":"FLOAT32","const":7},{"title":"FLOAT64","const":8}]}}}},"data":{"type":"string","contentEncoding":"base64"}"#,
            "robotx.LidarScanMeta",
        )
    }
    fn encode(meta: &LidarScanMeta, data: &[LidarPoint], out: &mut Vec<u8>) -> Result<(), BusError> {
        let frame = if meta.frame_id.is_empty() { "lidar" } else { meta.frame_id.as_str() };
        let head = json!({
            "timestamp": fox_time(meta.stamp),
            "frame_id": frame,
            "pose": {"position": {"x": meta.mount.x, "y": meta.mount.y, "z": meta.mount.z}, "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
            "point_stride": core::mem::size_of::<LidarPoint>(),
            "fields": [
                {"name": "x", "offset": 0, "type": 7}, {"name": "y", "offset": 4, "type": 7},
                {"name": "z", "offset": 8, "type": 7}, {"name": "intensity", "offset": 12, "type": 7},
                {"name": "time", "offset": 16, "type": 7}, {"name": "ring", "offset": 20, "type": 3},
                {"name": "return_index", "offset": 22, "type": 1}
            ],
            "robotx": meta,
        });
        open_object(Self::NAME, &head, out)?;
        append_b64_data_and_close(out, bytemuck::cast_slice(data));
        Ok(())
    }
    fn decode(b: &[u8]) -> Result<(LidarScanMeta, Vec<LidarPoint>), BusError> {
        let c: CarriedData<LidarScanMeta> = serde_json::from_slice(b).map_err(|e| codec_err(Self::NAME, e))?;
        Ok((c.robotx, b64_elems(Self::NAME, &c.data)?))
    }
}

impl SliceFormat for topic::CameraFrame {
    fn schema_name() -> String {
        "foxglove.RawImage".into()
    }
    fn schema() -> String {
        fox_schema(
            "foxglove.RawImage",
            "A raw image",
            r#""timestamp":$TIME,"frame_id":{"type":"string"},"width":{"type":"integer","minimum":0},"height":{"type":"integer","minimum":0},"encoding":{"type":"string"},"step":{"type":"integer","minimum":0},"data":{"type":"string","contentEncoding":"base64"}"#,
            "robotx.CameraFrameMeta",
        )
    }
    fn encode(meta: &CameraFrameMeta, data: &[u8], out: &mut Vec<u8>) -> Result<(), BusError> {
        let encoding = match meta.format {
            PixelFormat::Rgb8 => "rgb8",
            PixelFormat::Mono8 => "mono8",
        };
        let frame = if meta.camera.is_empty() { "camera" } else { meta.camera.as_str() };
        let head = json!({
            "timestamp": fox_time(meta.stamp), "frame_id": frame, "width": meta.width, "height": meta.height,
            "encoding": encoding, "step": meta.stride, "robotx": meta,
        });
        open_object(Self::NAME, &head, out)?;
        append_b64_data_and_close(out, data);
        Ok(())
    }
    fn decode(b: &[u8]) -> Result<(CameraFrameMeta, Vec<u8>), BusError> {
        let c: CarriedData<CameraFrameMeta> = serde_json::from_slice(b).map_err(|e| codec_err(Self::NAME, e))?;
        Ok((c.robotx, b64_elems(Self::NAME, &c.data)?))
    }
}

/// Our own format for slice topics without a Foxglove counterpart: `{"meta": {..}, "data": b64}`.
macro_rules! native_slice {
    ($t:ident) => {
        impl SliceFormat for topic::$t {
            fn schema_name() -> String {
                format!("robotx.{}", <<Self as SliceTopic>::Meta as schemars::JsonSchema>::schema_name().trim_end_matches("Meta"))
            }
            fn schema() -> String {
                let meta = native_schema::<<Self as SliceTopic>::Meta>();
                format!(
                    r#"{{"title":"{}","type":"object","description":"Metadata plus the little-endian element bytes, base64","properties":{{"robotx":{meta},"data":{{"type":"string","contentEncoding":"base64"}}}}}}"#,
                    Self::schema_name()
                )
            }
            fn encode(meta: &<Self as SliceTopic>::Meta, data: &[<Self as SliceTopic>::Elem], out: &mut Vec<u8>) -> Result<(), BusError> {
                out.extend_from_slice(br#"{"robotx":"#);
                serde_json::to_writer(&mut *out, meta).map_err(|e| codec_err(Self::NAME, e))?;
                append_b64_data_and_close(out, bytemuck::cast_slice(data));
                Ok(())
            }
            #[allow(clippy::type_complexity)]
            fn decode(b: &[u8]) -> Result<(<Self as SliceTopic>::Meta, Vec<<Self as SliceTopic>::Elem>), BusError> {
                let c: CarriedData<<Self as SliceTopic>::Meta> = serde_json::from_slice(b).map_err(|e| codec_err(Self::NAME, e))?;
                Ok((c.robotx, b64_elems(Self::NAME, &c.data)?))
            }
        }
    };
}

robotx_msgs::for_each_topic!(native_format);
