//! Perfect perception, for testing what comes after perception (the tracker, the obstacle
//! manager, the helm) apart from it: `sim/truth_nav` becomes `nav/state` and `sim/objects`
//! becomes `perception/features`, one feature per course object above the water within
//! `range_m` of the boat, with its catalogue size and the simulator's id.
//!
//! A reveal rule can hold an object back, as a sensor would until it is close enough (the
//! buoy that appears 15 m ahead).

use crate::catalogue::{Catalogue, Class, Flat, Solid};
use robotx_bus::{BusError, Context, Input, Node, NodeError, Output, Setup, Trigger};
use robotx_msgs::{Feature, FeatureList, NavState, TruthObject, TruthObjects, topic};
use std::collections::BTreeMap;
use std::time::Duration;

/// Whether an object is seen from the boat's true state.
pub type Reveal = Box<dyn FnMut(&TruthObject, &NavState) -> bool + Send>;

/// The feed.
pub struct TruthFeed {
    /// Per kind: horizontal size and height, m; kinds absent are not features (the pinger, the
    /// placards on the dock).
    sizes: BTreeMap<String, (f32, f32)>,
    range_m: f64,
    period: Duration,
    reveal: Option<Reveal>,
    ports: Option<Ports>,
    nav: Option<NavState>,
    objects: Box<TruthObjects>,
    out: Box<FeatureList>,
}

#[derive(Clone, Copy)]
struct Ports {
    truth_nav: Input<topic::TruthNav>,
    objects: Input<topic::TruthObjects>,
    nav: Output<topic::NavState>,
    features: Output<topic::LidarFeatures>,
}

impl TruthFeed {
    /// A feed of the objects of `catalogue` within `range_m`, every `period`.
    pub fn new(catalogue: &Catalogue, range_m: f64, period: Duration) -> Self {
        let mut sizes = BTreeMap::new();
        for (name, k) in &catalogue.kinds {
            if matches!(k.class, Class::Pinger | Class::Placard) {
                continue;
            }
            let reach = k
                .footprint
                .iter()
                .map(|f: &Flat| f.centre()[0].hypot(f.centre()[1]) + f.bounding_radius())
                .fold(0.0, f64::max);
            let top = k
                .solids
                .iter()
                .map(|s| match *s {
                    Solid::Sphere { radius_m, at_m } => at_m[2] + radius_m,
                    Solid::Cylinder { height_m, at_m, .. } => at_m[2] + height_m,
                    Solid::Box { size_m, at_m } => at_m[2] + size_m[2],
                })
                .fold(0.0, f64::max);
            sizes.insert(name.clone(), ((2.0 * reach) as f32, top as f32));
        }
        Self {
            sizes,
            range_m,
            period,
            reveal: None,
            ports: None,
            nav: None,
            objects: Box::default(),
            out: Box::default(),
        }
    }

    /// Objects are features only while `reveal` says so.
    pub fn with_reveal(mut self, reveal: impl FnMut(&TruthObject, &NavState) -> bool + Send + 'static) -> Self {
        self.reveal = Some(Box::new(reveal));
        self
    }
}

impl Node for TruthFeed {
    fn name(&self) -> &str {
        "truth_feed"
    }

    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        self.ports = Some(Ports {
            truth_nav: s.subscribe::<topic::TruthNav>(Trigger::Poll)?,
            objects: s.subscribe::<topic::TruthObjects>(Trigger::Poll)?,
            nav: s.publish::<topic::NavState>()?,
            features: s.publish::<topic::LidarFeatures>()?,
        });
        s.period(self.period);
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let Some(p) = self.ports else { return Err("truth feed not set up".into()) };
        if let Some(n) = ctx.latest(&p.truth_nav) {
            self.nav = Some(n);
        }
        let objects = &mut self.objects;
        ctx.read(&p.objects, |o| **objects = *o);
        let Some(nav) = self.nav else { return Ok(()) };
        ctx.publish(&p.nav, &NavState { valid: true, ..nav });
        let now = ctx.now();
        let out = &mut self.out;
        out.stamp = now;
        out.features.clear();
        for o in self.objects.objects.iter() {
            let Some(&(size, height)) = self.sizes.get(o.kind.as_str()) else { continue };
            let range = (o.position.x - nav.pose.x).hypot(o.position.y - nav.pose.y);
            if range > self.range_m || !self.reveal.as_mut().is_none_or(|r| r(o, &nav)) {
                continue;
            }
            let f = Feature {
                id: o.id + 1,
                stamp: now,
                position: o.position,
                extent: [size, size, height],
                height,
                point_count: 100,
                hits: 1,
                confidence: 1.0,
                ..Default::default()
            };
            if out.features.push(f).is_err() {
                break;
            }
        }
        ctx.publish(&p.features, out);
        Ok(())
    }
}
