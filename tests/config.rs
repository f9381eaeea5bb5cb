//! Every config file the stack reads, through the one loader: the files under `data/` load, and
//! an edited copy with a bad value or a misspelt key is refused naming that file, the line and
//! the field.

use robotx_config::{Config, ConfigError, Kind};
use robotx_sim::{Catalogue, Course, WAMV_BEAM_M};
use std::path::{Path, PathBuf};

fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data").join(rel)
}

/// Loads the file at `path` as config `name`.
fn load(name: &str, path: &Path) -> Result<(), ConfigError> {
    match name {
        "lidar" => robotx_lidar::LidarConfig::from_file(path).map(drop),
        "dock" => robotx_lidar::DockConfig::from_file(path).map(drop),
        "acoustic" => robotx_acoustic::AcousticConfig::from_file(path).map(drop),
        "helm" => robotx_helm::HelmConfig::from_file(path).map(drop),
        "sensors" => robotx_sim::sensors::config::SensorConfig::from_file(path).map(drop),
        "calib" => robotx_calib::Calibration::from_file(path).map(drop),
        "vehicle" => robotx_sim::VehicleParams::from_file(path).map(drop),
        "catalogue" => Catalogue::from_file(path).map(drop),
        "course" => Catalogue::robotx().and_then(|c| Course::from_file(path, &c, WAMV_BEAM_M)).map(drop),
        "mission" => robotx_mission::MissionPlan::from_file(path).map(drop),
        _ => panic!("no config {name}"),
    }
}

const FILES: [(&str, &str); 10] = [
    ("lidar", "lidar/algorithm1.toml"),
    ("dock", "lidar/dock.toml"),
    ("acoustic", "acoustic/acoustic.toml"),
    ("helm", "helm/helm.toml"),
    ("sensors", "sensors/robotx.toml"),
    ("calib", "calib/wamv.toml"),
    ("vehicle", "vehicles/wamv.toml"),
    ("catalogue", "catalogue.toml"),
    ("course", "courses/robotx2014.toml"),
    ("mission", "missions/default.toml"),
];

#[test]
fn every_data_file_loads() {
    for (name, rel) in FILES {
        load(name, &data(rel)).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
    let e = load("lidar", &data("lidar/none.toml")).unwrap_err();
    assert_eq!(e.kind, Kind::Read, "{e}");
}

#[test]
fn a_bad_value_or_a_misspelt_key_is_refused_with_its_file_line_and_field() {
    let dir = tempfile::tempdir().unwrap();
    // (config, the text replaced, its replacement, the field refused, the kind of refusal)
    let cases = [
        ("lidar", "voxel_m = 0.2", "voxel_m = 7.0", "voxel_m", Kind::Invalid),
        ("lidar", "voxel_m = 0.2", "voxel_size = 0.2", "voxel_size", Kind::Parse),
        ("dock", "thin_m = 0.1", "thin_m = 0.0", "fit.thin_m", Kind::Invalid),
        ("dock", "thin_m = 0.1", "thin = 0.1", "fit.thin", Kind::Parse),
        ("acoustic", "sound_speed_m_s = 1534.0", "sound_speed_m_s = 343.0", "sound_speed_m_s", Kind::Invalid),
        ("acoustic", "holdoff_s = 0.5", "hold_off_s = 0.5", "detector.hold_off_s", Kind::Parse),
        ("helm", "speed_max = 4.0", "speed_max = -4.0", "domain.speed_max", Kind::Invalid),
        ("helm", "speed_max = 4.0", "speedmax = 4.0", "domain.speedmax", Kind::Parse),
        ("sensors", "rate_hz = 10.0", "rate_hz = 0.0", "lidar.rate_hz", Kind::Invalid),
        ("sensors", "rate_hz = 10.0", "rate = 10.0", "lidar.rate", Kind::Parse),
        ("calib", "fx = 762.72", "fx = -762.72", "cameras.front.fx", Kind::Invalid),
        ("calib", "fx = 762.72", "fx = 762.72\nfxx = 1.0", "cameras.front.fxx", Kind::Parse),
        ("vehicle", "mass_kg = 180.0", "mass_kg = -180.0", "mass_kg", Kind::Invalid),
        ("vehicle", "mass_kg = 180.0", "mass_lb = 400.0", "mass_lb", Kind::Parse),
        ("catalogue", "mass_kg = 20.0", "mass_kg = -20.0", "kinds.marker_buoy.mass_kg", Kind::Invalid),
        ("catalogue", "mass_kg = 20.0", "mas_kg = 20.0", "kinds.marker_buoy.mas_kg", Kind::Parse),
        ("course", "frequency_hz = 37000", "frequency_hz = 37250", "tasks.acoustic.pinger.frequency_hz", Kind::Invalid),
        ("course", "frequency_hz = 37000", "frequency = 37000", "tasks.acoustic.pinger.frequency", Kind::Parse),
        ("mission", "circle_radius_m = 18.0", "circle_radius_m = 2.0", "acoustic.circle_radius_m", Kind::Invalid),
        ("mission", "circle_radius_m = 18.0", "circle_radius = 18.0", "acoustic.circle_radius", Kind::Parse),
    ];
    for (i, (name, from, to, field, kind)) in cases.into_iter().enumerate() {
        let rel = FILES.iter().find(|f| f.0 == name).unwrap().1;
        let good = std::fs::read_to_string(data(rel)).unwrap();
        let at = good.find(from).unwrap_or_else(|| panic!("{name}: no `{from}` in {rel}"));
        let text = good.replacen(from, to, 1);
        // The refused key is on the edited line, or the one after (a key added below it).
        let line = robotx_config::line_of(&text, at) + usize::from(to.contains('\n'));
        let path = dir.path().join(format!("{i}-{name}.toml"));
        std::fs::write(&path, &text).unwrap();
        let e = load(name, &path).unwrap_err();
        assert_eq!(e.file, path.display().to_string(), "{e}");
        assert_eq!((e.kind, e.line, e.field.as_deref()), (kind, Some(line), Some(field)), "{name}: {e}");
        let shown = e.to_string();
        assert!(shown.starts_with(&format!("{}: line {line}, field `{field}`: ", path.display())), "{shown}");
    }
}
