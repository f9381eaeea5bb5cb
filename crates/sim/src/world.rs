//! The simulated world: the WAM-V ([`BoatWorld`]) and every object of a course in one rapier2d
//! world ([`SimWorld`]), with hull contacts and ground truth.
//!
//! - Buoys, totems and the light buoy are dynamic bodies of their catalogue mass, colliding with
//!   their 2D footprint, moored by a spring to an anchor at their placed position and pushed by
//!   the current and the wind ([`water`] has the forces and the rope that keeps each one within
//!   its swing radius).
//! - The dock (its fingers and back wall, the catalogue footprint) is a fixed body; each placard
//!   is a fixed body without a collider (it hangs on the dock), at its bay's `placard_at_m`.
//! - The pinger has no body; it is listed for its ground truth.
//!
//! Object indices: first every entry of `Course::placed()` in its order (so index `i` is
//! `course.placed()[i]`), then the placards (`tasks.docking.placards[j]`), then the pinger.
//!
//! A step: the boat's forces ([`BoatWorld`]'s items 1 to 4, which also advance the wind), each
//! moored object's force from the state at the start of the step, one rapier step, the rope, then
//! the hull's contacts: every object with an active contact against a pontoon collider is
//! touched at the step's end time, and a touch more than `debounce_s` after the object's previous
//! touch (or its first) is a new [`Contact`]. Everything is computed in a fixed order from the
//! state and the seeded wind, so a run is a pure function of its inputs, bit for bit.

mod contacts;
pub mod water;

use std::collections::HashMap;

use rapier2d::prelude::{ColliderBuilder, ColliderHandle, MassProperties, RigidBodyBuilder, RigidBodyHandle, Vector};
use robotx_msgs::{Colour, Pose2};

use crate::boat::{BoatError, BoatWorld, DEFAULT_DT_S};
use crate::catalogue::{Catalogue, CatalogueError, Class, Flat, Mooring, ObjectKind};
use crate::course::{Course, Placed};
use crate::environment::Environment;
use crate::vehicle::VehicleParams;
pub use contacts::Contact;
use contacts::Debouncer;
pub use water::{Drag, WaterParams};

/// VRX's collision buffer: touches of one object within this are one contact, s.
pub const DEFAULT_DEBOUNCE_S: f64 = 3.0;

/// Angular damping of floating objects (rapier's, 1/s), so a spun buoy stops turning.
const FLOAT_ANGULAR_DAMPING: f32 = 2.0;

/// Why a world could not be built.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    /// The boat could not be built.
    #[error(transparent)]
    Boat(#[from] BoatError),
    /// The catalogue could not be loaded.
    #[error(transparent)]
    Catalogue(#[from] CatalogueError),
    /// An object names a kind the catalogue does not have.
    #[error("object `{field}`: unknown kind `{kind}`")]
    UnknownKind {
        /// The object's field path, e.g. `tasks.navigation.gates[0].red`.
        field: String,
        /// The kind it names.
        kind: String,
    },
    /// An object cannot be simulated.
    #[error("object `{field}`: {message}")]
    Invalid {
        /// The object's field path.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A [`WorldParams`] field is out of range.
    #[error("world parameter `{field}` is {value}, allowed: {allowed}")]
    Param {
        /// The field.
        field: &'static str,
        /// The value found.
        value: f64,
        /// The allowed range.
        allowed: &'static str,
    },
}

/// Settings of the world beyond the boat's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorldParams {
    /// Touches of one object within this of its last touch are one contact, s.
    pub debounce_s: f64,
    /// Drag of floating objects.
    pub water: WaterParams,
}

impl Default for WorldParams {
    fn default() -> Self {
        Self { debounce_s: DEFAULT_DEBOUNCE_S, water: WaterParams::default() }
    }
}

impl WorldParams {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), WorldError> {
        let check = |field, value: f64| {
            if value.is_finite() && value >= 0.0 {
                Ok(())
            } else {
                Err(WorldError::Param { field, value, allowed: "finite and >= 0" })
            }
        };
        check("debounce_s", self.debounce_s)?;
        check("water.water_cd", self.water.water_cd)?;
        check("water.air_cd", self.water.air_cd)?;
        check("water.damping_ratio", self.water.damping_ratio)
    }
}

/// One object of the world and what it is on the course.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldObject {
    /// Field path in the course, e.g. `tasks.obstacles.buoys[3]`.
    pub path: String,
    /// Catalogue kind.
    pub kind: String,
    /// Its class.
    pub class: Class,
    /// The colour it shows.
    pub colour: Colour,
    /// Placed position: the anchor of a moored object, m.
    pub anchor_m: [f64; 2],
    /// Placed yaw, rad.
    pub yaw_rad: f64,
    /// Its rapier body; `None` for the pinger.
    pub body: Option<RigidBodyHandle>,
    /// Its colliders (its footprint parts).
    pub colliders: Vec<ColliderHandle>,
    /// Its mooring and drag, for a floating object.
    pub drag: Option<Drag>,
}

/// Ground truth of one object.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ObjectTruth {
    /// ENU position of its origin, m.
    pub position_m: [f64; 2],
    /// Yaw, rad.
    pub yaw_rad: f64,
    /// Velocity over ground, ENU, m/s.
    pub velocity_m_s: [f64; 2],
}

/// The boat and every course object in one rapier world (see the module doc).
pub struct SimWorld {
    boat: BoatWorld,
    params: WorldParams,
    objects: Vec<WorldObject>,
    /// Indices of the floating objects, in object order.
    moored: Vec<usize>,
    by_collider: HashMap<ColliderHandle, usize>,
    by_body: HashMap<RigidBodyHandle, usize>,
    debouncer: Debouncer,
    contacts: Vec<Contact>,
}

impl SimWorld {
    /// The embedded WAM-V at the course's start in `env`, at the default step, among the objects
    /// of `course` from the embedded catalogue, with the default [`WorldParams`].
    pub fn robotx(course: &Course, env: Environment) -> Result<Self, WorldError> {
        let pose = Pose2::from(course.start);
        let boat = BoatWorld::new(VehicleParams::wamv().map_err(BoatError::from)?, env, DEFAULT_DT_S, pose)?;
        Self::new(boat, &Catalogue::robotx()?, course, WorldParams::default())
    }

    /// `boat` among every object of `course`: `course.placed()`, the dock's placards, the pinger.
    pub fn new(
        boat: BoatWorld,
        catalogue: &Catalogue,
        course: &Course,
        params: WorldParams,
    ) -> Result<Self, WorldError> {
        let mut objects: Vec<(String, Placed)> =
            course.placed().into_iter().map(|(path, p)| (path, p.clone())).collect();
        let docking = &course.tasks.docking;
        let dock = &docking.dock;
        let geometry = catalogue.get(&dock.kind).and_then(|k| k.dock.as_ref());
        for (j, bp) in docking.placards.iter().enumerate() {
            let field = format!("tasks.docking.placards[{j}]");
            let Some(g) = geometry else {
                return Err(WorldError::Invalid { field, message: format!("dock kind `{}` has no bays", dock.kind) });
            };
            let Some(bay) = g.bays.get(bp.bay) else {
                return Err(WorldError::Invalid { field, message: format!("no bay {} in the dock", bp.bay) });
            };
            let (s, c) = dock.yaw_rad.sin_cos();
            let [x, y, _] = bay.placard_at_m;
            let at = [dock.position_m[0] + c * x - s * y, dock.position_m[1] + s * x + c * y];
            let colour =
                catalogue.get(&g.placard_kind).and_then(|k| k.paints.first()).map_or(Colour::Unknown, |p| p.colour);
            let placard =
                Placed { kind: g.placard_kind.clone(), colour: Some(colour), position_m: at, yaw_rad: dock.yaw_rad };
            objects.push((field, placard));
        }
        let pinger = &course.tasks.acoustic.pinger;
        if catalogue.get("pinger").is_some() {
            let p = Placed { kind: "pinger".into(), colour: None, position_m: pinger.position_m, yaw_rad: 0.0 };
            objects.push(("tasks.acoustic.pinger".into(), p));
        }
        Self::from_objects(boat, catalogue, &objects, params)
    }

    /// `boat` among `objects` (field path, placement), e.g. a one-buoy test course.
    pub fn from_objects(
        mut boat: BoatWorld,
        catalogue: &Catalogue,
        objects: &[(String, Placed)],
        params: WorldParams,
    ) -> Result<Self, WorldError> {
        params.validate()?;
        let mut built = Vec::with_capacity(objects.len());
        let (mut moored, mut by_collider, mut by_body) = (Vec::new(), HashMap::new(), HashMap::new());
        for (i, (path, placed)) in objects.iter().enumerate() {
            let Some(kind) = catalogue.get(&placed.kind) else {
                return Err(WorldError::UnknownKind { field: path.clone(), kind: placed.kind.clone() });
            };
            let o = build(&mut boat, path, placed, kind, catalogue, &params.water)?;
            if o.drag.is_some() {
                moored.push(i);
            }
            if let Some(b) = o.body {
                by_body.insert(b, i);
            }
            by_collider.extend(o.colliders.iter().map(|&c| (c, i)));
            built.push(o);
        }
        Ok(Self {
            boat,
            params,
            objects: built,
            moored,
            by_collider,
            by_body,
            debouncer: Debouncer::new(objects.len()),
            contacts: Vec::new(),
        })
    }

    /// Advances the world by one step of the boat's `dt` (see the module doc).
    pub fn step(&mut self) {
        self.boat.begin_step();
        let current = self.boat.current_m_s();
        let wind = self.boat.wind_velocity();
        let bodies = &mut self.boat.physics_mut().bodies;
        for &i in &self.moored {
            let o = &self.objects[i];
            let (Some(h), Some(d)) = (o.body, o.drag) else { continue };
            let Some(rb) = bodies.get_mut(h) else { continue };
            let f = d.force(f64x2(rb.translation()), f64x2(rb.linvel()), o.anchor_m, current, wind);
            rb.reset_forces(false);
            rb.add_force(Vector::new(f[0] as f32, f[1] as f32), true);
        }
        self.boat.finish_step();
        let bodies = &mut self.boat.physics_mut().bodies;
        for &i in &self.moored {
            let o = &self.objects[i];
            let (Some(h), Some(d)) = (o.body, o.drag) else { continue };
            let Some(rb) = bodies.get_mut(h) else { continue };
            if let Some((p, v)) = water::rope(f64x2(rb.translation()), f64x2(rb.linvel()), o.anchor_m, d.swing_radius_m)
            {
                rb.set_translation(Vector::new(p[0] as f32, p[1] as f32), true);
                rb.set_linvel(Vector::new(v[0] as f32, v[1] as f32), true);
            }
        }
        self.detect_contacts();
    }

    /// Steps for `seconds` (rounded to whole steps).
    pub fn run_for(&mut self, seconds: f64) {
        let n = (seconds / self.boat.dt()).round();
        if n.is_finite() && n > 0.0 {
            for _ in 0..n as u64 {
                self.step();
            }
        }
    }

    fn detect_contacts(&mut self) {
        let physics = self.boat.physics();
        let mut touched: Vec<usize> = Vec::new();
        for &hull in self.boat.hull_colliders() {
            for pair in physics.contact_pairs_with(hull) {
                if !pair.has_any_active_contact() {
                    continue;
                }
                let other = if pair.collider1 == hull { pair.collider2 } else { pair.collider1 };
                touched.extend(self.by_collider.get(&other));
            }
        }
        touched.sort_unstable();
        touched.dedup();
        let t = self.boat.time_s();
        for i in touched {
            if self.debouncer.touch(i, t, self.params.debounce_s) {
                let position = self.truth(i).map_or([0.0; 2], |s| s.position_m);
                let kind = self.objects.get(i).map_or_else(String::new, |o| o.kind.clone());
                self.contacts.push(Contact { time_s: t, object: i, kind, position });
            }
        }
    }

    /// The contacts since the last call, in time order (objects by index within a step).
    pub fn drain_contacts(&mut self) -> Vec<Contact> {
        std::mem::take(&mut self.contacts)
    }

    /// Contacts counted so far per object, by object index.
    pub fn contact_counts(&self) -> &[u32] {
        self.debouncer.counts()
    }

    /// When the hull last touched object `i` (the end of that step), s; `None`: never.
    pub fn last_touch_s(&self, i: usize) -> Option<f64> {
        self.debouncer.last_s(i)
    }

    /// Contacts counted so far with all objects.
    pub fn total_contacts(&self) -> u32 {
        self.debouncer.counts().iter().sum()
    }

    /// The boat.
    pub fn boat(&self) -> &BoatWorld {
        &self.boat
    }

    /// The boat, to command it or teleport it.
    pub fn boat_mut(&mut self) -> &mut BoatWorld {
        &mut self.boat
    }

    /// The settings.
    pub fn params(&self) -> &WorldParams {
        &self.params
    }

    /// Simulated time since the start, s.
    pub fn time_s(&self) -> f64 {
        self.boat.time_s()
    }

    /// Every object, by index (see the module doc).
    pub fn objects(&self) -> &[WorldObject] {
        &self.objects
    }

    /// The object a collider belongs to.
    pub fn object_of_collider(&self, c: ColliderHandle) -> Option<usize> {
        self.by_collider.get(&c).copied()
    }

    /// The object a body belongs to.
    pub fn object_of_body(&self, b: RigidBodyHandle) -> Option<usize> {
        self.by_body.get(&b).copied()
    }

    /// Ground truth of object `i` now.
    pub fn truth(&self, i: usize) -> Option<ObjectTruth> {
        let o = self.objects.get(i)?;
        let fixed = ObjectTruth { position_m: o.anchor_m, yaw_rad: o.yaw_rad, velocity_m_s: [0.0; 2] };
        let Some(h) = o.body else { return Some(fixed) };
        let rb = self.boat.physics().bodies.get(h)?;
        Some(ObjectTruth {
            position_m: f64x2(rb.translation()),
            yaw_rad: rb.rotation().angle() as f64,
            velocity_m_s: f64x2(rb.linvel()),
        })
    }

    /// Ground truth of every object now, by index.
    pub fn truths(&self) -> Vec<ObjectTruth> {
        (0..self.objects.len()).map(|i| self.truth(i).unwrap_or_default()).collect()
    }
}

/// Adds the body and colliders of one object to the boat's rapier world.
fn build(
    boat: &mut BoatWorld,
    path: &str,
    placed: &Placed,
    kind: &ObjectKind,
    catalogue: &Catalogue,
    water: &WaterParams,
) -> Result<WorldObject, WorldError> {
    let invalid = |message: String| WorldError::Invalid { field: path.to_owned(), message };
    let [x, y] = placed.position_m;
    if !(x.is_finite() && y.is_finite() && placed.yaw_rad.is_finite()) {
        return Err(invalid(format!("pose ({x}, {y}, {}) is not finite", placed.yaw_rad)));
    }
    let mut o = WorldObject {
        path: path.to_owned(),
        kind: placed.kind.clone(),
        class: kind.class,
        colour: placed.colour_in(catalogue),
        anchor_m: placed.position_m,
        yaw_rad: placed.yaw_rad,
        body: None,
        colliders: Vec::new(),
        drag: None,
    };
    let at = Vector::new(x as f32, y as f32);
    let builder = match kind.class {
        Class::Pinger => return Ok(o),
        Class::Dock | Class::Placard => RigidBodyBuilder::fixed(),
        Class::Buoy | Class::Totem | Class::LightBuoy => {
            let (Some(m), Some(Mooring { stiffness_n_per_m: k, swing_radius_m: r })) = (kind.mass_kg, kind.mooring)
            else {
                return Err(invalid(format!("kind `{}` floats but has no mass or mooring", placed.kind)));
            };
            if !(m.is_finite() && m > 0.0 && k.is_finite() && k >= 0.0 && r.is_finite() && r >= 0.0) {
                return Err(invalid(format!("kind `{}`: mass {m}, stiffness {k}, swing {r}", placed.kind)));
            }
            o.drag = Some(Drag::of(kind, m, k, r, water));
            let izz = water::footprint_inertia(&kind.footprint, m);
            RigidBodyBuilder::dynamic()
                .additional_mass_properties(MassProperties::new(Vector::ZERO, m as f32, izz as f32))
                .angular_damping(FLOAT_ANGULAR_DAMPING)
                .can_sleep(false)
        }
    };
    let physics = boat.physics_mut();
    let body = physics.insert_body(builder.translation(at).rotation(placed.yaw_rad as f32));
    for f in &kind.footprint {
        let c = f.centre();
        let shape = match *f {
            Flat::Circle { radius_m, .. } => ColliderBuilder::ball(radius_m as f32),
            Flat::Rect { size_m, .. } => ColliderBuilder::cuboid(size_m[0] as f32 / 2.0, size_m[1] as f32 / 2.0),
        };
        let shape = shape.translation(Vector::new(c[0] as f32, c[1] as f32)).density(0.0);
        o.colliders.push(physics.colliders.insert_with_parent(shape, body, &mut physics.bodies));
    }
    o.body = Some(body);
    Ok(o)
}

fn f64x2(v: Vector) -> [f64; 2] {
    [v.x as f64, v.y as f64]
}
