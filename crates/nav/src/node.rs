//! The navigation node: `nav/fix` and `nav/heading` in, `nav/state` out, one state per fix.
//!
//! - Latency: a GPS compass delivers a fix some tens of milliseconds after the instant it
//!   describes, stamped with that instant. The state keeps the fix's stamp (so a consumer
//!   brings it to its sensor's time with [`crate::NavPose::at`]) and says how late it was in
//!   `position_age_s`; the heading is brought to the fix's instant with its rate.
//! - Jumps: [`FixSmoother`] leaves out a fix far from the prediction and rides it out on the
//!   velocity; each is counted.
//! - Stale: with no fix for [`FIX_STALE_S`], or a heading older than [`HEADING_STALE_S`] at the
//!   fix's instant, the state goes out marked invalid, and consumers stop using it.
//! - Bad fixes (no fix quality, non-finite position) are dropped and counted.

use crate::{FixSmoother, POSE_TAU_S};
use robotx_bus::{BusError, Context, Input, Node, NodeError, Output, Setup, TickCause, Trigger};
use robotx_msgs::{FixQuality, GeoOrigin, GpsFix, Heading, NavState, Pose2, Stamp, topic, wrap_pi};
use std::time::Duration;

/// No fix for this long makes the state invalid, s (the V102 gives 20 a second).
pub const FIX_STALE_S: f64 = 1.0;
/// A heading this much older than the fix makes the state invalid, s.
pub const HEADING_STALE_S: f64 = 1.0;

/// What the node has counted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct NavStats {
    /// States published.
    pub states: u64,
    /// Fixes dropped as unusable (no fix, non-finite).
    pub bad_fixes: u64,
    /// Fixes left out as jumps.
    pub jumps: u64,
    /// States published invalid (stale fix or heading).
    pub invalid: u64,
}

#[derive(Clone, Copy)]
struct Ports {
    fix: Input<topic::Fix>,
    heading: Input<topic::Heading>,
    out: Output<topic::NavState>,
}

/// The node.
pub struct NavNode {
    origin: GeoOrigin,
    smoother: FixSmoother,
    heading: Option<Heading>,
    last: Option<NavState>,
    ports: Option<Ports>,
    fixes: Vec<GpsFix>,
    stats: NavStats,
    /// Whether the last state sent was valid, to log the change once.
    sent_valid: Option<bool>,
}

impl NavNode {
    /// A node making fixes local with `origin`.
    pub fn new(origin: GeoOrigin) -> Self {
        Self {
            origin,
            smoother: FixSmoother::new(POSE_TAU_S),
            heading: None,
            last: None,
            ports: None,
            fixes: Vec::new(),
            stats: NavStats::default(),
            sent_valid: None,
        }
    }

    /// The counters so far.
    pub fn stats(&self) -> NavStats {
        NavStats { jumps: self.smoother.jumps(), ..self.stats }
    }

    /// The state for `fix` received at `now`, or `None` for an unusable fix.
    pub fn on_fix(&mut self, fix: &GpsFix, now: Stamp) -> Option<NavState> {
        if fix.quality == FixQuality::NoFix || !(fix.lat_deg.is_finite() && fix.lon_deg.is_finite()) {
            self.stats.bad_fixes += 1;
            return None;
        }
        let (x, y) = self.origin.to_enu(fix.lat_deg, fix.lon_deg);
        let over_ground = (fix.velocity_valid && fix.sog_mps.is_finite() && fix.cog_rad.is_finite()).then(|| {
            let (s, c) = (fix.cog_rad as f64).sin_cos();
            [fix.sog_mps as f64 * c, fix.sog_mps as f64 * s]
        });
        let [x, y] = self.smoother.update(fix.stamp, [x, y], over_ground);
        let [vx, vy] = over_ground.unwrap_or([0.0, 0.0]);
        let (yaw, yaw_rate, heading_fresh) = match self.heading {
            Some(h) if h.yaw.is_finite() => {
                let rate = if h.rate_valid && h.yaw_rate.is_finite() { h.yaw_rate as f64 } else { 0.0 };
                let gap = fix.stamp.secs_since(h.stamp);
                (wrap_pi(h.yaw + rate * gap), rate, gap.abs() <= HEADING_STALE_S)
            }
            _ => (0.0, 0.0, false),
        };
        let state = NavState {
            stamp: fix.stamp,
            origin: self.origin,
            pose: Pose2 { x, y, yaw },
            vx,
            vy,
            yaw_rate,
            valid: heading_fresh,
            position_age_s: now.secs_since(fix.stamp) as f32,
        };
        self.last = Some(state);
        Some(state)
    }

    /// The last state, marked invalid, aged to `now`: what goes out when the fixes stop.
    pub fn stale(&self, now: Stamp) -> Option<NavState> {
        self.last.map(|s| NavState { valid: false, position_age_s: now.secs_since(s.stamp) as f32, ..s })
    }

    fn send(&mut self, ctx: &mut Context<'_>, out: &Output<topic::NavState>, s: &NavState) {
        self.stats.states += 1;
        if !s.valid {
            self.stats.invalid += 1;
        }
        if self.sent_valid != Some(s.valid) {
            if s.valid {
                tracing::info!("navigation state valid");
            } else {
                tracing::warn!(age_s = s.position_age_s, "navigation state invalid: stale fix or heading");
            }
            self.sent_valid = Some(s.valid);
        }
        ctx.publish(out, s);
    }
}

impl Node for NavNode {
    fn name(&self) -> &str {
        "nav"
    }

    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        self.ports = Some(Ports {
            fix: s.subscribe::<topic::Fix>(Trigger::WakeWithin(Duration::from_secs_f64(FIX_STALE_S)))?,
            heading: s.subscribe::<topic::Heading>(Trigger::Poll)?,
            out: s.publish::<topic::NavState>()?,
        });
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let Some(p) = self.ports else { return Err("nav node not set up".into()) };
        let now = ctx.now();
        if let Some(h) = ctx.latest(&p.heading) {
            self.heading = Some(h);
        }
        let mut fixes = std::mem::take(&mut self.fixes);
        fixes.clear();
        ctx.read(&p.fix, |f| fixes.push(*f));
        let jumps = self.smoother.jumps();
        for f in &fixes {
            if let Some(s) = self.on_fix(f, now) {
                self.send(ctx, &p.out, &s);
            }
        }
        if self.smoother.jumps() > jumps {
            tracing::warn!(total = self.smoother.jumps(), "GPS jump left out");
        }
        if fixes.is_empty()
            && matches!(ctx.cause(), TickCause::InputTimeout(_))
            && let Some(s) = self.stale(now)
        {
            self.send(ctx, &p.out, &s);
        }
        self.fixes = fixes;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use robotx_bus::LockStep;
    use robotx_bus::testing::Script;
    use std::cell::RefCell;
    use std::rc::Rc;

    fn origin() -> GeoOrigin {
        GeoOrigin { lat_deg: -33.8, lon_deg: 151.2, ..Default::default() }
    }

    /// A fix at `t` s, `east` m east of the origin, moving east at 1 m/s.
    fn fix(t: f64, east: f64) -> GpsFix {
        let o = origin();
        let (lat, lon) = o.to_geodetic(east, 0.0);
        GpsFix {
            stamp: Stamp::from_secs_f64(t),
            lat_deg: lat,
            lon_deg: lon,
            quality: FixQuality::Gps,
            velocity_valid: true,
            sog_mps: 1.0,
            cog_rad: 0.0,
            ..Default::default()
        }
    }

    #[test]
    fn a_fix_and_a_heading_make_a_state_at_the_fix_instant_and_bad_fixes_are_counted() {
        let mut n = NavNode::new(origin());
        let s = n.on_fix(&fix(1.0, 5.0), Stamp::from_secs_f64(1.05)).unwrap();
        assert!(!s.valid, "no heading yet");
        n.heading = Some(Heading {
            stamp: Stamp::from_secs_f64(0.9),
            yaw: 0.5,
            yaw_rate: 0.1,
            rate_valid: true,
            ..Default::default()
        });
        let s = n.on_fix(&fix(1.05, 5.05), Stamp::from_secs_f64(1.1)).unwrap();
        assert!(s.valid);
        assert_eq!(s.stamp, Stamp::from_secs_f64(1.05));
        assert!((s.position_age_s - 0.05).abs() < 1e-6, "{}", s.position_age_s);
        assert!((s.pose.yaw - (0.5 + 0.1 * 0.15)).abs() < 1e-9, "heading brought to the fix's instant");
        assert!((s.pose.x - 5.05).abs() < 0.01 && s.pose.y.abs() < 0.01, "{:?}", s.pose);
        assert_eq!((s.vx, s.vy), (1.0, 0.0));
        let nan = GpsFix { lat_deg: f64::NAN, ..fix(1.1, 5.1) };
        assert!(n.on_fix(&nan, Stamp::from_secs_f64(1.2)).is_none());
        assert!(n.on_fix(&GpsFix { quality: FixQuality::NoFix, ..fix(1.1, 5.1) }, Stamp::from_secs_f64(1.2)).is_none());
        assert_eq!(n.stats().bad_fixes, 2);
        // A heading from long before the fix: invalid.
        let s = n.on_fix(&fix(3.0, 7.0), Stamp::from_secs_f64(3.05)).unwrap();
        assert!(!s.valid);
    }

    #[test]
    fn on_the_bus_a_silent_gps_makes_the_state_invalid_within_a_second_and_fixes_bring_it_back() {
        let mut ls = LockStep::new();
        // Fixes and headings at 20 Hz, silent from 5 s to 8 s.
        let silent = |t: f64| (5.0..8.0).contains(&t);
        ls.add(Script::<topic::Fix>::new("gps", Duration::from_millis(50), move |t| {
            let s = t.secs_f64();
            (!silent(s)).then(|| fix(s, s))
        }))
        .unwrap();
        ls.add(Script::<topic::Heading>::new("compass", Duration::from_millis(50), move |t| {
            (!silent(t.secs_f64())).then_some(Heading { stamp: t, yaw: 0.0, ..Default::default() })
        }))
        .unwrap();
        ls.add(NavNode::new(origin())).unwrap();
        let seen: Rc<RefCell<Vec<(f64, bool)>>> = Rc::default();
        let s2 = seen.clone();
        ls.tap::<topic::NavState>(move |now, m| s2.borrow_mut().push((now.secs_f64(), m.valid))).unwrap();
        ls.run_for(Duration::from_secs(10));
        let seen = seen.borrow();
        let valid_before = seen.iter().filter(|(t, v)| *t > 0.5 && *t < 5.0 && *v).count();
        assert!(valid_before > 85, "{valid_before} valid states in 4.5 s at 20 Hz");
        let first_invalid = seen.iter().find(|(t, v)| *t > 5.0 && !*v).map(|p| p.0);
        assert!(first_invalid.is_some_and(|t| t <= 5.0 + FIX_STALE_S + 0.01), "{first_invalid:?}");
        assert!(seen.iter().filter(|(t, _)| (5.0..8.0).contains(t)).all(|(_, v)| !v), "no valid state without fixes");
        assert!(seen.iter().any(|(t, v)| *t > 8.0 && *t < 8.2 && *v), "fixes again: valid again");
    }
}
