//! The JSON schemas the log writes for Foxglove's well-known messages have Foxglove's
//! properties: every property of `foxglove.LocationFix`, `foxglove.SceneUpdate`,
//! `foxglove.PointCloud` and `foxglove.RawImage` (`tests/fixtures/foxglove`, read from
//! Foxglove's published schemas) is in ours with the same JSON type, recursively, and ours adds
//! only `robotx`.

use robotx_bus::log::{FixedFormat, SliceFormat};
use robotx_msgs::topic;
use serde_json::Value;
use std::collections::BTreeMap;

/// `path -> type` of every property of `schema` (`a.b` nested, `a[]` an array's items; an
/// enum of integer constants is `integer`, a property with no type `?`).
fn flatten(schema: &Value) -> BTreeMap<String, String> {
    fn walk(prefix: &str, node: &Value, out: &mut BTreeMap<String, String>) {
        if let Some(props) = node.get("properties").and_then(Value::as_object) {
            for (name, p) in props {
                let path = format!("{prefix}{name}");
                out.insert(path.clone(), type_of(p));
                walk(&format!("{path}."), p, out);
                if let Some(items) = p.get("items") {
                    out.insert(format!("{path}[]"), type_of(items));
                    walk(&format!("{path}[]."), items, out);
                }
            }
        }
    }
    let mut out = BTreeMap::new();
    walk("", schema, &mut out);
    out
}

fn type_of(p: &Value) -> String {
    if let Some(t) = p.get("type").and_then(Value::as_str) {
        return t.to_string();
    }
    let consts = p.get("oneOf").and_then(Value::as_array);
    if consts.is_some_and(|c| !c.is_empty() && c.iter().all(|v| v.get("const").is_some_and(Value::is_u64))) {
        return "integer".into();
    }
    "?".into()
}

/// The fixture `name.txt` as `path -> type`.
fn fixture(name: &str) -> BTreeMap<String, String> {
    let path = format!("{}/tests/fixtures/foxglove/{name}.txt", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| match l.split_once(' ') {
            Some((p, t)) => (p.to_string(), t.to_string()),
            None => panic!("{path}: bad line {l:?}"),
        })
        .collect()
}

/// What differs between Foxglove's properties and ours, one line each.
fn differences(theirs: &BTreeMap<String, String>, ours: &BTreeMap<String, String>) -> Vec<String> {
    let mut out = Vec::new();
    for (path, t) in theirs {
        match ours.get(path) {
            None => out.push(format!("missing {path} ({t})")),
            Some(o) if o != t => out.push(format!("{path}: ours {o}, Foxglove's {t}")),
            Some(_) => {}
        }
    }
    for path in ours.keys().filter(|p| !theirs.contains_key(*p) && p.as_str() != "robotx") {
        out.push(format!("extra {path}"));
    }
    out
}

#[test]
fn the_foxglove_topics_schemas_have_foxglove_s_properties_and_types() {
    let cases = [
        ("LocationFix", <topic::Fix as FixedFormat>::schema_name(), <topic::Fix as FixedFormat>::schema()),
        ("SceneUpdate", <topic::Obstacles as FixedFormat>::schema_name(), <topic::Obstacles as FixedFormat>::schema()),
        ("PointCloud", <topic::LidarScan as SliceFormat>::schema_name(), <topic::LidarScan as SliceFormat>::schema()),
        ("RawImage", <topic::CameraFrame as SliceFormat>::schema_name(), <topic::CameraFrame as SliceFormat>::schema()),
    ];
    for (name, schema_name, text) in cases {
        assert_eq!(schema_name, format!("foxglove.{name}"));
        let schema: Value = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{name}: not JSON: {e}"));
        assert_eq!(schema.get("title").and_then(Value::as_str), Some(schema_name.as_str()));
        assert_eq!(schema.get("type").and_then(Value::as_str), Some("object"), "{name}");
        let (theirs, ours) = (fixture(name), flatten(&schema));
        assert!(theirs.len() >= 9, "{name}: the fixture has {} properties", theirs.len());
        let diff = differences(&theirs, &ours);
        assert!(diff.is_empty(), "{name}:\n{}", diff.join("\n"));
        assert_eq!(ours.get("robotx").map(String::as_str), Some("object"), "{name}");
    }
}

#[test]
fn a_missing_property_or_a_wrong_type_is_found() {
    let fix: Value = serde_json::from_str(&<topic::Fix as FixedFormat>::schema()).unwrap_or_default();
    let theirs = fixture("LocationFix");
    let mut broken = fix.clone();
    if let Some(p) = broken.pointer_mut("/properties").and_then(Value::as_object_mut) {
        p.remove("latitude");
        p.insert("altitude".into(), serde_json::json!({"type": "string"}));
        p.insert("extra".into(), serde_json::json!({"type": "number"}));
    }
    let diff = differences(&theirs, &flatten(&broken));
    assert_eq!(diff, ["altitude: ours string, Foxglove's number", "missing latitude (number)", "extra extra"]);
}
