//! The object catalogue: every kind of object a course may place (buoys, totems, the light buoy,
//! the dock and its placards, the pinger), with the VRX sizes, masses and colours
//! (`data/catalogue.toml`, embedded as [`CATALOGUE_TOML`]).
//!
//! Each kind has two shapes because two consumers need different ones: the sensor models see
//! [`Solid`]s (3D, with height: a lidar beam passes over a low block, a camera sees a tall tower);
//! physics collides [`Flat`] footprints (2D, rapier2d's world is a top view). Colours are the
//! message crate's [`Colour`] classes, so what the simulator paints is what perception reports;
//! each paint also has the RGB the camera model renders.

use robotx_config::{Checks, Config, Range};
use robotx_msgs::Colour;
use serde::Deserialize;
use std::collections::BTreeMap;

/// The catalogue, embedded so the simulator works without any file on disk.
pub const CATALOGUE_TOML: &str = include_str!("../../../data/catalogue.toml");

/// Why a catalogue file was refused.
pub type CatalogueError = robotx_config::ConfigError;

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

/// A 3D part, in the object frame (z up from the waterline). Sizes in [`Range::POSITIVE`],
/// offsets finite.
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

/// A 2D collision part, in the object frame (top view). Sizes in [`Range::POSITIVE`], offsets
/// finite.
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
    /// What the camera model renders, RGB, each in [`Range::SHARE`].
    pub rgb: [f64; 3],
}

/// How a floating object is held in place: a linear spring to its anchor point that only pulls
/// once the object has drifted past the swing radius (a slack chain, then a taut one).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mooring {
    /// Stiffness of the mooring spring that pulls the buoy toward its anchor, `F = -k (p - anchor)`,
    /// N/m ([`Range::POSITIVE`]).
    pub stiffness_n_per_m: f64,
    /// Length of the rope: the buoy can never drift farther than this from its anchor, m
    /// ([`Range::NON_NEGATIVE`]).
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
    /// Mass, kg ([`Range::POSITIVE`]); `None`: static. Required of a floating class.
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
        Self::from_toml_named("data/catalogue.toml", CATALOGUE_TOML)
    }

    /// The kind called `name`.
    pub fn get(&self, name: &str) -> Option<&ObjectKind> {
        self.kinds.get(name)
    }
}

impl Config for Catalogue {
    const NAME: &'static str = "catalogue";

    /// Checks every kind: sizes finite and > 0, offsets finite, RGB in 0..1, and the extra data
    /// each class needs present (and only there).
    fn check(&self, c: &mut Checks) {
        for (name, k) in &self.kinds {
            c.under(&format!("kinds.{name}"), |c| self.check_kind(c, k));
        }
    }
}

impl Catalogue {
    fn check_kind(&self, c: &mut Checks, k: &ObjectKind) {
        let need = |c: &mut Checks, ok: bool, field: &str, what: &str| {
            if !ok {
                c.refuse(field, what.to_owned());
            }
        };
        need(c, !k.solids.is_empty(), "solids", "an empty list; at least one solid");
        for (i, s) in k.solids.iter().enumerate() {
            let (dims, at): (&[f64], &[f64]) = match s {
                Solid::Sphere { radius_m, at_m } => (std::slice::from_ref(radius_m), at_m),
                Solid::Cylinder { radius_m, height_m, at_m } => (&[*radius_m, *height_m][..], at_m),
                Solid::Box { size_m, at_m } => (size_m, at_m),
            };
            check_dims(c, &format!("solids[{i}]"), dims, at);
        }
        for (i, p) in k.footprint.iter().enumerate() {
            let field = format!("footprint[{i}]");
            match p {
                Flat::Circle { radius_m, at_m } => check_dims(c, &field, &[*radius_m], at_m),
                Flat::Rect { size_m, at_m } => check_dims(c, &field, size_m, at_m),
            }
        }
        if let Some(m) = k.mass_kg {
            c.range("mass_kg", m, Range::POSITIVE);
        }
        need(c, !k.paints.is_empty(), "paints", "an empty list; at least one paint");
        for (i, p) in k.paints.iter().enumerate() {
            check_rgb(c, &format!("paints[{i}].rgb"), p.rgb);
        }
        if matches!(k.class, Class::Buoy | Class::Totem | Class::LightBuoy) {
            need(c, k.mass_kg.is_some(), "mass_kg", "missing; a floating object needs a mass");
            need(c, !k.footprint.is_empty(), "footprint", "an empty list; a floating object needs a footprint");
            need(c, k.mooring.is_some(), "mooring", "missing; a floating object needs a mooring");
            if let Some(m) = k.mooring {
                c.range("mooring.stiffness_n_per_m", m.stiffness_n_per_m, Range::POSITIVE);
                c.range("mooring.swing_radius_m", m.swing_radius_m, Range::NON_NEGATIVE);
            }
        }
        let is = |class: Class| k.class == class;
        need(c, is(Class::LightBuoy) == k.light.is_some(), "light", "LED panels on a light_buoy, and only there");
        if let Some(l) = &k.light {
            need(c, l.panels >= 1, "light.panels", "0; at least 1");
            check_dims(c, "light.panel_size_m", &l.panel_size_m, &[l.panel_z_m]);
            need(c, !l.leds.is_empty(), "light.leds", "an empty list; at least one LED colour");
            for (i, p) in l.leds.iter().enumerate() {
                check_rgb(c, &format!("light.leds[{i}].rgb"), p.rgb);
            }
        }
        need(c, is(Class::Dock) == k.dock.is_some(), "dock", "bays on a dock, and only there");
        if let Some(d) = &k.dock {
            need(c, !d.bays.is_empty(), "dock.bays", "an empty list; at least one bay");
            let placard = self.kinds.get(&d.placard_kind).map(|p| p.class) == Some(Class::Placard);
            need(c, placard, "dock.placard_kind", &format!("`{}` is not a kind of class placard", d.placard_kind));
            for (i, b) in d.bays.iter().enumerate() {
                let bf = format!("dock.bays[{i}]");
                check_dims(c, &bf, &[b.clear_width_m, b.depth_m], &b.centre_m);
                check_dims(c, &bf, &[1.0], &b.placard_at_m);
            }
        }
        need(c, is(Class::Placard) == k.placard.is_some(), "placard", "symbol sizes on a placard, and only there");
        if let Some(p) = &k.placard {
            check_rgb(c, "placard.symbol_rgb", p.symbol_rgb);
            let d = [p.circle_radius_m, p.cross_bar_m[0], p.cross_bar_m[1], p.triangle_side_m];
            check_dims(c, "placard", &d, &[]);
        }
    }
}

/// Sizes finite and > 0, offsets finite.
fn check_dims(c: &mut Checks, field: &str, dims: &[f64], at: &[f64]) {
    if let Some(d) = dims.iter().find(|d| !Range::POSITIVE.contains(**d)) {
        c.refuse(field, format!("{d}; sizes finite and > 0"));
    }
    if let Some(a) = at.iter().find(|a| !a.is_finite()) {
        c.refuse(field, format!("{a}; offsets finite"));
    }
}

fn check_rgb(c: &mut Checks, field: &str, rgb: [f64; 3]) {
    if !rgb.iter().all(|&v| Range::SHARE.contains(v)) {
        c.refuse(field, format!("{rgb:?}; each channel in 0..1"));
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
        assert_eq!(Catalogue::from_file(std::path::Path::new(on_disk)).unwrap(), c);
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
        let e = Catalogue::from_toml_str(&CATALOGUE_TOML.replacen("mass_kg = 20.0", "mass_kg = -20.0", 1)).unwrap_err();
        assert_eq!((e.line, e.field.as_deref()), (Some(23), Some("kinds.marker_buoy.mass_kg")), "{e}");
        assert_eq!(e.to_string(), "catalogue: line 23, field `kinds.marker_buoy.mass_kg`: -20 is not > 0");
    }
}
