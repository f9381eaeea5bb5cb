//! The object catalogue: every kind of object a course may place (buoys, totems, the light buoy,
//! the dock and its placards, the pinger), with the VRX sizes, masses and colours
//! (`data/catalogue.toml`, embedded as [`CATALOGUE_TOML`]).
//!
//! Each kind has two shapes because two consumers need different ones: the sensor models see
//! [`Solid`]s (3D, with height: a lidar beam passes over a low block, a camera sees a tall tower);
//! physics collides [`Flat`] footprints (2D, rapier2d's world is a top view). Colours are the
//! message crate's [`Colour`] classes, so what the simulator paints is what perception reports;
//! each paint also has the RGB the camera model renders.

use robotx_msgs::Colour;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::spans::{KeyLines, ParseFailure};

/// The catalogue, embedded so the simulator works without any file on disk.
pub const CATALOGUE_TOML: &str = include_str!("../../../data/catalogue.toml");

/// Why a catalogue file was refused.
#[derive(Debug, thiserror::Error)]
pub enum CatalogueError {
    /// The file could not be read.
    #[error("cannot read catalogue file {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Not valid TOML, a missing or unknown field, an unknown colour or a value of the wrong type.
    #[error("catalogue file does not parse: {0}")]
    Parse(ParseFailure),
    /// A field's value is outside its allowed range.
    #[error("catalogue field `{field}`{} is {value}, allowed: {allowed}", at_line(*.line))]
    Invalid {
        /// Dotted path of the field, e.g. `kinds.marker_buoy.mass_kg`.
        field: String,
        /// Its line in the file, when it came from one.
        line: Option<usize>,
        /// The value found.
        value: String,
        /// The allowed range, in words.
        allowed: &'static str,
    },
}

pub(crate) fn at_line(line: Option<usize>) -> String {
    line.map(|l| format!(" (line {l})")).unwrap_or_default()
}

/// What an object is for; decides which task may use it and which extra data it needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Class {
    /// A floating, moored buoy (gates, acoustic markers, obstacles).
    Buoy,
    /// A moored totem (a tall buoy).
    Totem,
    /// The light buoy; has [`ObjectKind::light`].
    LightBuoy,
    /// The dock; has [`ObjectKind::dock`].
    Dock,
    /// A dock placard; has [`ObjectKind::placard`].
    Placard,
    /// The underwater pinger.
    Pinger,
}

/// A 3D part, in the object frame (z up from the waterline).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Solid {
    /// A sphere centred at `at_m`.
    Sphere {
        /// Radius, m.
        radius_m: f64,
        /// Centre, m.
        #[serde(default)]
        at_m: [f64; 3],
    },
    /// A vertical cylinder standing on `at_m`.
    Cylinder {
        /// Radius, m.
        radius_m: f64,
        /// Height, m.
        height_m: f64,
        /// Centre of the bottom face, m.
        #[serde(default)]
        at_m: [f64; 3],
    },
    /// An axis-aligned box standing on `at_m`.
    Box {
        /// Size along x, y, z, m.
        size_m: [f64; 3],
        /// Centre of the bottom face, m.
        #[serde(default)]
        at_m: [f64; 3],
    },
}

/// A 2D collision part, in the object frame (top view).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Flat {
    /// A circle.
    Circle {
        /// Radius, m.
        radius_m: f64,
        /// Centre, m.
        #[serde(default)]
        at_m: [f64; 2],
    },
    /// An axis-aligned rectangle.
    Rect {
        /// Size along x, y, m.
        size_m: [f64; 2],
        /// Centre, m.
        #[serde(default)]
        at_m: [f64; 2],
    },
}

impl Flat {
    /// Centre in the object frame, m.
    pub fn centre(&self) -> [f64; 2] {
        match *self {
            Flat::Circle { at_m, .. } | Flat::Rect { at_m, .. } => at_m,
        }
    }

    /// Radius of the smallest circle about [`Self::centre`] that holds the part, m.
    pub fn bounding_radius(&self) -> f64 {
        match *self {
            Flat::Circle { radius_m, .. } => radius_m,
            Flat::Rect { size_m, .. } => 0.5 * size_m[0].hypot(size_m[1]),
        }
    }
}

/// One colour a kind comes in.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Paint {
    /// The colour class perception should report.
    #[serde(deserialize_with = "names::colour")]
    pub colour: Colour,
    /// What the camera model renders, RGB 0..1.
    pub rgb: [f64; 3],
}

/// How a floating object is held in place: a linear spring to its anchor point that only pulls
/// once the object has drifted past the swing radius (a slack chain, then a taut one).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mooring {
    /// Stiffness of the mooring spring that pulls the buoy toward its anchor, `F = -k (p - anchor)`, N/m.
    pub stiffness_n_per_m: f64,
    /// Length of the rope: the buoy can never drift farther than this from its anchor, m.
    pub swing_radius_m: f64,
}

/// The light buoy's LED panels.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightGeometry {
    /// Number of panels, evenly spaced around the tower.
    pub panels: u32,
    /// Panel width and height, m.
    pub panel_size_m: [f64; 2],
    /// Height of the panel centres above the waterline, m.
    pub panel_z_m: f64,
    /// The LED colours it can show.
    pub leds: Vec<Paint>,
}

/// One dock bay, in the dock frame.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bay {
    /// Centre of the bay's water, m.
    pub centre_m: [f64; 2],
    /// Clear width between the fingers, m.
    pub clear_width_m: f64,
    /// Depth from the mouth to the back wall, m.
    pub depth_m: f64,
    /// Centre of its placard (facing -x, out of the bay), m.
    pub placard_at_m: [f64; 3],
}

/// The dock's bays.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DockGeometry {
    /// The kind of the placards hung in the bays.
    pub placard_kind: String,
    /// The bays, indexed 0.. from -y to +y.
    pub bays: Vec<Bay>,
}

/// A placard's symbol sizes.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlacardGeometry {
    /// Colour class of the symbol.
    #[serde(deserialize_with = "names::colour")]
    pub symbol_colour: Colour,
    /// Symbol RGB 0..1.
    pub symbol_rgb: [f64; 3],
    /// Circle radius, m.
    pub circle_radius_m: f64,
    /// Each of the cross's two bars: length, width, m.
    pub cross_bar_m: [f64; 2],
    /// Side of the equilateral triangle, m.
    pub triangle_side_m: f64,
}

/// One kind of object.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectKind {
    /// What it is for.
    pub class: Class,
    /// 3D shape for the sensor models.
    pub solids: Vec<Solid>,
    /// 2D collision shape for physics; empty: nothing collides with it.
    pub footprint: Vec<Flat>,
    /// Mass, kg; `None`: static.
    #[serde(default)]
    pub mass_kg: Option<f64>,
    /// The colours it comes in.
    pub paints: Vec<Paint>,
    /// How it is moored (floating classes only).
    #[serde(default)]
    pub mooring: Option<Mooring>,
    /// LED panels (light buoy only).
    #[serde(default)]
    pub light: Option<LightGeometry>,
    /// Bays (dock only).
    #[serde(default)]
    pub dock: Option<DockGeometry>,
    /// Symbol sizes (placard only).
    #[serde(default)]
    pub placard: Option<PlacardGeometry>,
}

impl ObjectKind {
    /// Radius of the smallest circle about the object origin that holds its footprint, m; 0 if it
    /// has none.
    pub fn footprint_radius(&self) -> f64 {
        self.footprint.iter().map(|f| f.centre()[0].hypot(f.centre()[1]) + f.bounding_radius()).fold(0.0, f64::max)
    }

    /// The paint of `colour`, if the kind comes in it.
    pub fn paint(&self, colour: Colour) -> Option<&Paint> {
        self.paints.iter().find(|p| p.colour == colour)
    }
}

/// All kinds, by name.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Catalogue {
    /// Kinds by name, e.g. `marker_buoy`.
    pub kinds: BTreeMap<String, ObjectKind>,
}

impl Catalogue {
    /// The embedded catalogue ([`CATALOGUE_TOML`]).
    pub fn robotx() -> Result<Self, CatalogueError> {
        Self::from_toml_str(CATALOGUE_TOML)
    }

    /// Parses and validates a catalogue file's text.
    pub fn from_toml_str(text: &str) -> Result<Self, CatalogueError> {
        let c: Self = toml::from_str(text).map_err(|e| CatalogueError::Parse(ParseFailure::new(text, &e)))?;
        c.validate().map_err(|e| match e {
            CatalogueError::Invalid { field, value, allowed, .. } => {
                let line = KeyLines::new(text).line(&field);
                CatalogueError::Invalid { field, line, value, allowed }
            }
            e => e,
        })?;
        Ok(c)
    }

    /// Reads, parses and validates a catalogue file.
    pub fn from_file(path: &Path) -> Result<Self, CatalogueError> {
        let text =
            std::fs::read_to_string(path).map_err(|source| CatalogueError::Io { path: path.to_path_buf(), source })?;
        Self::from_toml_str(&text)
    }

    /// The kind called `name`.
    pub fn get(&self, name: &str) -> Option<&ObjectKind> {
        self.kinds.get(name)
    }

    /// Checks every kind.
    pub fn validate(&self) -> Result<(), CatalogueError> {
        for (name, k) in &self.kinds {
            let f = |s: &str| format!("kinds.{name}.{s}");
            if k.solids.is_empty() {
                return Err(invalid(f("solids"), "an empty list", "at least one solid"));
            }
            for (i, s) in k.solids.iter().enumerate() {
                let (dims, at): (&[f64], &[f64]) = match s {
                    Solid::Sphere { radius_m, at_m } => (std::slice::from_ref(radius_m), at_m),
                    Solid::Cylinder { radius_m, height_m, at_m } => (&[*radius_m, *height_m][..], at_m),
                    Solid::Box { size_m, at_m } => (size_m, at_m),
                };
                check_dims(&f(&format!("solids[{i}]")), dims, at)?;
            }
            for (i, p) in k.footprint.iter().enumerate() {
                let field = f(&format!("footprint[{i}]"));
                match p {
                    Flat::Circle { radius_m, at_m } => check_dims(&field, &[*radius_m], at_m)?,
                    Flat::Rect { size_m, at_m } => check_dims(&field, size_m, at_m)?,
                }
            }
            if let Some(m) = k.mass_kg {
                positive(&f("mass_kg"), m)?;
            }
            if k.paints.is_empty() {
                return Err(invalid(f("paints"), "an empty list", "at least one paint"));
            }
            for (i, p) in k.paints.iter().enumerate() {
                check_rgb(&f(&format!("paints[{i}].rgb")), p.rgb)?;
            }
            let floating = matches!(k.class, Class::Buoy | Class::Totem | Class::LightBuoy);
            if floating {
                if k.mass_kg.is_none() {
                    return Err(invalid(f("mass_kg"), "missing", "a mass for a floating object"));
                }
                if k.footprint.is_empty() {
                    return Err(invalid(f("footprint"), "an empty list", "a footprint for a floating object"));
                }
                let Some(m) = k.mooring else {
                    return Err(invalid(f("mooring"), "missing", "a mooring for a floating object"));
                };
                positive(&f("mooring.stiffness_n_per_m"), m.stiffness_n_per_m)?;
                non_negative(&f("mooring.swing_radius_m"), m.swing_radius_m)?;
            }
            match (k.class, &k.light) {
                (Class::LightBuoy, None) => return Err(invalid(f("light"), "missing", "LED panels for a light buoy")),
                (Class::LightBuoy, Some(l)) => {
                    if l.panels == 0 {
                        return Err(invalid(f("light.panels"), 0, ">= 1"));
                    }
                    check_dims(&f("light.panel_size_m"), &l.panel_size_m, &[l.panel_z_m])?;
                    if l.leds.is_empty() {
                        return Err(invalid(f("light.leds"), "an empty list", "at least one LED colour"));
                    }
                    for (i, p) in l.leds.iter().enumerate() {
                        check_rgb(&f(&format!("light.leds[{i}].rgb")), p.rgb)?;
                    }
                }
                (_, Some(_)) => return Err(invalid(f("light"), "present", "only on a light_buoy")),
                _ => {}
            }
            match (k.class, &k.dock) {
                (Class::Dock, None) => return Err(invalid(f("dock"), "missing", "bays for a dock")),
                (Class::Dock, Some(d)) => {
                    if d.bays.is_empty() {
                        return Err(invalid(f("dock.bays"), "an empty list", "at least one bay"));
                    }
                    if self.kinds.get(&d.placard_kind).map(|p| p.class) != Some(Class::Placard) {
                        return Err(invalid(f("dock.placard_kind"), &d.placard_kind, "a kind of class placard"));
                    }
                    for (i, b) in d.bays.iter().enumerate() {
                        let bf = f(&format!("dock.bays[{i}]"));
                        check_dims(&bf, &[b.clear_width_m, b.depth_m], &b.centre_m)?;
                        check_dims(&bf, &[1.0], &b.placard_at_m)?;
                    }
                }
                (_, Some(_)) => return Err(invalid(f("dock"), "present", "only on a dock")),
                _ => {}
            }
            match (k.class, &k.placard) {
                (Class::Placard, None) => return Err(invalid(f("placard"), "missing", "symbol sizes for a placard")),
                (Class::Placard, Some(p)) => {
                    check_rgb(&f("placard.symbol_rgb"), p.symbol_rgb)?;
                    let d = [p.circle_radius_m, p.cross_bar_m[0], p.cross_bar_m[1], p.triangle_side_m];
                    check_dims(&f("placard"), &d, &[])?;
                }
                (_, Some(_)) => return Err(invalid(f("placard"), "present", "only on a placard")),
                _ => {}
            }
        }
        Ok(())
    }
}

fn invalid(field: String, value: impl ToString, allowed: &'static str) -> CatalogueError {
    CatalogueError::Invalid { field, line: None, value: value.to_string(), allowed }
}

fn positive(field: &str, v: f64) -> Result<(), CatalogueError> {
    if v.is_finite() && v > 0.0 { Ok(()) } else { Err(invalid(field.to_owned(), v, "finite and > 0")) }
}

fn non_negative(field: &str, v: f64) -> Result<(), CatalogueError> {
    if v.is_finite() && v >= 0.0 { Ok(()) } else { Err(invalid(field.to_owned(), v, "finite and >= 0")) }
}

/// Sizes finite and > 0, offsets finite.
fn check_dims(field: &str, dims: &[f64], at: &[f64]) -> Result<(), CatalogueError> {
    if let Some(d) = dims.iter().find(|d| !(d.is_finite() && **d > 0.0)) {
        return Err(invalid(field.to_owned(), d, "sizes finite and > 0"));
    }
    if let Some(a) = at.iter().find(|a| !a.is_finite()) {
        return Err(invalid(field.to_owned(), a, "finite offsets"));
    }
    Ok(())
}

fn check_rgb(field: &str, rgb: [f64; 3]) -> Result<(), CatalogueError> {
    if rgb.iter().all(|c| (0.0..=1.0).contains(c)) {
        Ok(())
    } else {
        Err(invalid(field.to_owned(), format!("{rgb:?}"), "each channel in 0..1"))
    }
}

/// Colour and symbol names as the files spell them (lower case), for serde's `deserialize_with`.
/// The message crate's own serde names are for logs (`"Red"`); files read better in lower case,
/// and `unknown` is refused: a course states what is there.
pub(crate) mod names {
    use robotx_msgs::{Colour, Shape};
    use serde::de::{Deserialize, Deserializer, Error};

    const COLOURS: &str = "red, green, orange, yellow, blue, white, black";

    /// `Colour` from its lower-case name.
    pub fn parse_colour(s: &str) -> Option<Colour> {
        Some(match s {
            "red" => Colour::Red,
            "green" => Colour::Green,
            "orange" => Colour::Orange,
            "yellow" => Colour::Yellow,
            "blue" => Colour::Blue,
            "white" => Colour::White,
            "black" => Colour::Black,
            _ => return None,
        })
    }

    /// The lower-case name of a colour.
    pub fn colour_name(c: Colour) -> &'static str {
        match c {
            Colour::Unknown => "unknown",
            Colour::Red => "red",
            Colour::Green => "green",
            Colour::Orange => "orange",
            Colour::Yellow => "yellow",
            Colour::Blue => "blue",
            Colour::White => "white",
            Colour::Black => "black",
        }
    }

    pub fn colour<'de, D: Deserializer<'de>>(d: D) -> Result<Colour, D::Error> {
        let s = String::deserialize(d)?;
        parse_colour(&s).ok_or_else(|| D::Error::custom(format!("unknown colour `{s}`, expected one of {COLOURS}")))
    }

    pub fn colours<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Colour>, D::Error> {
        let v = Vec::<String>::deserialize(d)?;
        v.iter()
            .map(|s| {
                parse_colour(s)
                    .ok_or_else(|| D::Error::custom(format!("unknown colour `{s}`, expected one of {COLOURS}")))
            })
            .collect()
    }

    pub fn shape<'de, D: Deserializer<'de>>(d: D) -> Result<Shape, D::Error> {
        let s = String::deserialize(d)?;
        match s.as_str() {
            "circle" => Ok(Shape::Circle),
            "triangle" => Ok(Shape::Triangle),
            "cross" => Ok(Shape::Cross),
            _ => Err(D::Error::custom(format!("unknown symbol `{s}`, expected one of circle, triangle, cross"))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_catalogue_loads_with_the_vrx_numbers() {
        let c = Catalogue::robotx().unwrap();
        let mb = c.get("marker_buoy").unwrap();
        assert_eq!(mb.class, Class::Buoy);
        assert_eq!(mb.mass_kg, Some(20.0));
        assert_eq!(mb.solids[0], Solid::Cylinder { radius_m: 0.325, height_m: 1.18, at_m: [0.0; 3] });
        assert_eq!(mb.paint(Colour::Red).unwrap().rgb, [0.792, 0.004, 0.027]);
        assert!(mb.paint(Colour::Blue).is_none());
        for (k, r) in [("polyform_a3", 0.216), ("polyform_a5", 0.343), ("polyform_a7", 0.496)] {
            assert_eq!(c.get(k).unwrap().footprint_radius(), r);
        }
        assert_eq!(c.get("surmark_950410").unwrap().paints[0].colour, Colour::Red);
        let lb = c.get("light_buoy").unwrap().light.as_ref().unwrap();
        assert_eq!((lb.panels, lb.panel_size_m, lb.panel_z_m), (3, [0.19, 0.39], 1.3));
        let dock = c.get("dock").unwrap();
        assert_eq!(dock.mass_kg, None);
        let bays = &dock.dock.as_ref().unwrap().bays;
        assert_eq!(bays.len(), 3);
        assert!(bays.iter().all(|b| b.clear_width_m == 4.0));
        assert!(c.get("pinger").unwrap().footprint.is_empty());
        let on_disk = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/catalogue.toml");
        assert_eq!(Catalogue::from_file(Path::new(on_disk)).unwrap(), c);
    }

    fn refused(from: &str, to: &str) -> String {
        assert!(CATALOGUE_TOML.contains(from), "{from}");
        Catalogue::from_toml_str(&CATALOGUE_TOML.replacen(from, to, 1)).unwrap_err().to_string()
    }

    #[test]
    fn malformed_catalogues_are_refused_naming_the_field_and_line() {
        let m = refused("{ colour = \"red\", rgb = [0.792", "{ colour = \"purple\", rgb = [0.792");
        assert!(m.contains("colour") && m.contains("purple") && m.contains("line 25"), "{m}");
        let m = refused("mass_kg = 20.0", "mass_kg = -20.0");
        assert!(m.contains("kinds.marker_buoy.mass_kg") && m.contains("line 23"), "{m}");
        let m = refused("mass_kg = 20.0", "mass_kg = 20.0\nmass_lb = 44.0");
        assert!(m.contains("mass_lb") && m.contains("line 24"), "{m}");
        let m = refused("mooring = { stiffness_n_per_m = 40.0, swing_radius_m = 1.0 }", "");
        assert!(m.contains("kinds.marker_buoy.mooring"), "{m}");
    }
}
