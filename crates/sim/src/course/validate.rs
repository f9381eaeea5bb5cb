//! [`Course::validate`]: every check a course must pass before a run.

use super::{
    AREA_CLEARANCE_M, AREA_MIN_WIDTH_M, Course, CourseError, OBSTACLES, PINGER_HZ, PINGER_STEP_HZ, Placed, WorldFlat,
    dist, sub,
};
use crate::catalogue::{Catalogue, Class, ObjectKind, names::colour_name};
use robotx_msgs::{Colour, cross, point_segment_distance, polygon_contains, twice_signed_area};

/// Clearance a gate must leave on each side of the boat, m.
pub const GATE_MARGIN_M: f64 = 1.0;
/// Smallest gap between two objects' footprints, m.
pub const OBJECT_MARGIN_M: f64 = 0.5;
/// The closest acoustic buoy must be closer than the next one by at least this, m, so the
/// answer is not a coin toss.
pub const CLOSEST_MARGIN_M: f64 = 1.0;
/// Cell size of the obstacle-field passability grid, m.
const GRID_M: f64 = 0.5;

fn bad(field: impl Into<String>, message: impl Into<String>) -> CourseError {
    CourseError::invalid(super::NAME, field, message)
}

impl Course {
    /// Checks the course against `catalogue` and a boat of beam `beam_m` (m): see the module doc.
    pub fn validate(&self, catalogue: &Catalogue, beam_m: f64) -> Result<(), CourseError> {
        if !(beam_m.is_finite() && beam_m > 0.0) {
            return Err(bad("beam_m", format!("boat beam is {beam_m}, allowed: finite and > 0")));
        }
        if self.name.trim().is_empty() {
            return Err(bad("name", "empty"));
        }
        let o = &self.origin;
        if !(o.lat_deg.is_finite() && o.lat_deg.abs() <= 90.0 && o.lon_deg.is_finite() && o.lon_deg.abs() <= 180.0) {
            return Err(bad("origin", format!("({}, {}) is not a latitude, longitude", o.lat_deg, o.lon_deg)));
        }
        self.check_boundary()?;
        for (i, f) in self.faults.iter().enumerate() {
            let field = format!("faults[{i}]");
            f.validate(&field).map_err(|m| match m.split_once(": ") {
                Some((field, message)) => bad(field, message),
                None => bad(&field, m.clone()),
            })?;
        }
        let s = &self.start;
        if ![s.x_m, s.y_m, s.yaw_rad].iter().all(|v| v.is_finite()) || !self.inside([s.x_m, s.y_m], 0.0) {
            return Err(bad("start", "not finite or outside the boundary"));
        }
        let t = &self.tasks;
        for (f, v) in [
            ("tasks.navigation.time_limit_s", t.navigation.time_limit_s),
            ("tasks.acoustic.time_limit_s", t.acoustic.time_limit_s),
            ("tasks.docking.time_limit_s", t.docking.time_limit_s),
            ("tasks.light_buoy.time_limit_s", t.light_buoy.time_limit_s),
            ("tasks.obstacles.time_limit_s", t.obstacles.time_limit_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(f, format!("is {v}, allowed: finite and > 0")));
            }
        }

        // Every object: a known kind, one of its paints, finite, inside, apart from the others.
        let placed = self.placed();
        let mut parts: Vec<(usize, WorldFlat)> = Vec::new();
        for (i, (path, p)) in placed.iter().enumerate() {
            let k = kind_of(catalogue, path, p)?;
            if !(p.position_m.iter().all(|v| v.is_finite()) && p.yaw_rad.is_finite()) {
                return Err(bad(format!("{path}.position_m"), "not finite"));
            }
            for f in &k.footprint {
                let w = WorldFlat::place(f, p);
                if !self.part_inside(&w) {
                    return Err(bad(format!("{path}.position_m"), "outside the boundary"));
                }
                parts.push((i, w));
            }
            if k.footprint.is_empty() && !self.inside(p.position_m, 0.0) {
                return Err(bad(format!("{path}.position_m"), "outside the boundary"));
            }
        }
        for (a, (ia, pa)) in parts.iter().enumerate() {
            for (ib, pb) in &parts[a + 1..] {
                if ia != ib && pa.gap(pb) < OBJECT_MARGIN_M {
                    let (pa_path, pb_path) = (&placed[*ia].0, &placed[*ib].0);
                    return Err(bad(
                        format!("{pb_path}.position_m"),
                        format!("overlaps `{pa_path}` (footprints closer than {OBJECT_MARGIN_M} m)"),
                    ));
                }
            }
        }

        self.check_navigation(catalogue, beam_m)?;
        self.check_acoustic()?;
        self.check_docking(catalogue, beam_m)?;
        self.check_light(catalogue)?;
        self.check_obstacles(catalogue, beam_m)?;
        self.check_announcement(catalogue)
    }

    /// The map is true: each area a convex counter-clockwise polygon inside the boundary, at
    /// least [`AREA_MIN_WIDTH_M`] wide, holding every object of its task [`AREA_CLEARANCE_M`]
    /// from its edge; the field's entry area holds no exit gate and the other way round.
    fn check_announcement(&self, catalogue: &Catalogue) -> Result<(), CourseError> {
        let a = &self.announcement;
        let t = &self.tasks;
        let limits = [
            t.navigation.time_limit_s,
            t.acoustic.time_limit_s,
            t.docking.time_limit_s,
            t.light_buoy.time_limit_s,
            t.obstacles.time_limit_s,
        ];
        let longest = limits.iter().copied().fold(0.0, f64::max);
        if !(a.run_time_s.is_finite() && a.run_time_s >= longest && a.run_time_s <= 86_400.0) {
            return Err(bad(
                "announcement.run_time_s",
                format!("is {}, allowed: at least the longest task limit ({longest} s), at most 86400 s", a.run_time_s),
            ));
        }
        let pts = |v: Vec<&Placed>| v.into_iter().map(|p| p.position_m).collect::<Vec<_>>();
        let nav = pts(t.navigation.gates.iter().flat_map(|g| [&g.red, &g.green]).collect());
        let mut acoustic = pts(t.acoustic.buoys.iter().collect());
        acoustic.push(t.acoustic.pinger.position_m);
        let o = &t.obstacles;
        let entry = pts(o.entry_gates.iter().flat_map(|g| [&g.left, &g.right]).collect());
        let exit = pts(o.exit_gates.iter().flat_map(|g| [&g.left, &g.right]).collect());
        let mut field = pts(o.buoys.iter().collect());
        field.extend(&entry);
        field.extend(&exit);
        for (field_name, area, inside) in [
            ("announcement.navigation.area", &a.navigation.area, nav),
            ("announcement.acoustic.area", &a.acoustic.area, acoustic),
            ("announcement.docking.area", &a.docking.area, footprint_corners(catalogue, &t.docking.dock)),
            ("announcement.light_buoy.area", &a.light_buoy.area, vec![t.light_buoy.buoy.position_m]),
            ("announcement.obstacles.area", &a.obstacles.area, field),
            ("announcement.obstacles.entry_area", &a.obstacles.entry_area, entry.clone()),
            ("announcement.obstacles.exit_area", &a.obstacles.exit_area, exit.clone()),
        ] {
            self.check_area(field_name, area)?;
            if let Some(p) = inside.iter().find(|p| area_margin(area, **p) < AREA_CLEARANCE_M) {
                return Err(bad(
                    field_name,
                    format!("does not hold its task's object at {p:?} with {AREA_CLEARANCE_M} m to spare"),
                ));
            }
        }
        for (other, area, name) in [
            (&exit, &a.obstacles.entry_area, "announcement.obstacles.entry_area"),
            (&entry, &a.obstacles.exit_area, "announcement.obstacles.exit_area"),
        ] {
            if let Some(p) = other.iter().find(|p| area_margin(area, **p) >= 0.0) {
                return Err(bad(name, format!("holds a gate of the other side, at {p:?}")));
            }
        }
        Ok(())
    }

    fn check_area(&self, field: &str, area: &[[f64; 2]]) -> Result<(), CourseError> {
        if !(3..=robotx_msgs::MAX_REGION).contains(&area.len()) || !area.iter().flatten().all(|v| v.is_finite()) {
            return Err(bad(field, format!("needs 3 to {} finite [x, y] corners", robotx_msgs::MAX_REGION)));
        }
        let n = area.len();
        for i in 0..n {
            let (a, b, c) = (area[i], area[(i + 1) % n], area[(i + 2) % n]);
            if cross(sub(b, a), sub(c, b)) <= 0.0 {
                return Err(bad(field, "corners must make a convex polygon, counter-clockwise"));
            }
        }
        if let Some(c) = area.iter().find(|c| !self.inside(**c, 0.0)) {
            return Err(bad(field, format!("corner {c:?} is outside the boundary")));
        }
        // Width: the least extent over the edge normals.
        let width = (0..n)
            .map(|i| {
                let (a, b) = (area[i], area[(i + 1) % n]);
                let e = sub(b, a);
                let l = e[0].hypot(e[1]);
                area.iter().map(|p| cross(e, sub(*p, a)) / l).fold(0.0, f64::max)
            })
            .fold(f64::INFINITY, f64::min);
        if width < AREA_MIN_WIDTH_M {
            return Err(bad(field, format!("is {width:.1} m wide, allowed: at least {AREA_MIN_WIDTH_M} m")));
        }
        Ok(())
    }

    fn check_boundary(&self) -> Result<(), CourseError> {
        let b = &self.boundary_m;
        if !(3..=16).contains(&b.len()) || !b.iter().flatten().all(|v| v.is_finite()) {
            return Err(bad("boundary_m", "needs 3 to 16 finite [x, y] vertices"));
        }
        if twice_signed_area(b) <= 0.0 {
            return Err(bad("boundary_m", "vertices must run counter-clockwise (positive area)"));
        }
        Ok(())
    }

    /// `q` inside the boundary with at least `clearance` m to every edge.
    fn inside(&self, q: [f64; 2], clearance: f64) -> bool {
        let b = &self.boundary_m;
        let n = b.len();
        polygon_contains(b, q) && (0..n).all(|i| point_segment_distance(q, b[i], b[(i + 1) % n]) >= clearance)
    }

    fn part_inside(&self, w: &WorldFlat) -> bool {
        match *w {
            WorldFlat::Circle { c, r } => self.inside(c, r),
            WorldFlat::Rect { .. } => w.corners().iter().all(|&c| self.inside(c, 0.0)),
        }
    }

    fn check_navigation(&self, cat: &Catalogue, beam_m: f64) -> Result<(), CourseError> {
        let gates = &self.tasks.navigation.gates;
        if gates.is_empty() {
            return Err(bad("tasks.navigation.gates", "no gates"));
        }
        for (i, g) in gates.iter().enumerate() {
            let f = format!("tasks.navigation.gates[{i}]");
            for (side, p, want) in [("red", &g.red, Colour::Red), ("green", &g.green, Colour::Green)] {
                let fs = format!("{f}.{side}");
                buoy_class(cat, &fs, p)?;
                if p.colour_in(cat) != want {
                    return Err(bad(format!("{fs}.colour"), format!("must be {}", colour_name(want))));
                }
            }
            check_gate_width(cat, &f, &g.red, &g.green, beam_m)?;
        }
        Ok(())
    }

    fn check_acoustic(&self) -> Result<(), CourseError> {
        let a = &self.tasks.acoustic;
        let p = &a.pinger;
        let hz = p.frequency_hz;
        if !PINGER_HZ.contains(&hz) || !hz.is_multiple_of(PINGER_STEP_HZ) {
            return Err(bad(
                "tasks.acoustic.pinger.frequency_hz",
                format!("is {hz} Hz, allowed: 25000..=40000 Hz in steps of {PINGER_STEP_HZ} Hz"),
            ));
        }
        if !(p.depth_m.is_finite() && p.depth_m > 0.0) {
            return Err(bad("tasks.acoustic.pinger.depth_m", format!("is {}, allowed: finite and > 0", p.depth_m)));
        }
        if !(p.position_m.iter().all(|v| v.is_finite()) && self.inside(p.position_m, 0.0)) {
            return Err(bad("tasks.acoustic.pinger.position_m", "not finite or outside the boundary"));
        }
        if a.buoys.len() < 2 {
            return Err(bad("tasks.acoustic.buoys", "needs at least 2 buoys"));
        }
        let mut d: Vec<f64> = a.buoys.iter().map(|b| dist(b.position_m, p.position_m)).collect();
        d.sort_by(f64::total_cmp);
        if d[1] - d[0] < CLOSEST_MARGIN_M {
            return Err(bad(
                "tasks.acoustic.buoys",
                format!("the two buoys closest to the pinger are within {CLOSEST_MARGIN_M} m of the same distance"),
            ));
        }
        Ok(())
    }

    fn check_docking(&self, cat: &Catalogue, beam_m: f64) -> Result<(), CourseError> {
        let d = &self.tasks.docking;
        let k = kind_of(cat, "tasks.docking.dock", &d.dock)?;
        let Some(geom) = k.dock.as_ref().filter(|_| k.class == Class::Dock) else {
            return Err(bad("tasks.docking.dock.kind", format!("`{}` is not a dock", d.dock.kind)));
        };
        for (i, b) in geom.bays.iter().enumerate() {
            if b.clear_width_m <= beam_m {
                return Err(bad(
                    "tasks.docking.dock.kind",
                    format!("bay {i} is {} m wide, the boat {beam_m} m", b.clear_width_m),
                ));
            }
        }
        let mut seen = vec![false; geom.bays.len()];
        for (i, p) in d.placards.iter().enumerate() {
            let f = format!("tasks.docking.placards[{i}]");
            let Some(s) = seen.get_mut(p.bay) else {
                return Err(bad(
                    format!("{f}.bay"),
                    format!("bay index {} does not exist (the dock has {} bays)", p.bay, geom.bays.len()),
                ));
            };
            if std::mem::replace(s, true) {
                return Err(bad(format!("{f}.bay"), format!("bay {} has two placards", p.bay)));
            }
            if d.placards[..i].iter().any(|q| q.symbol == p.symbol) {
                return Err(bad(format!("{f}.symbol"), "the same symbol is on two bays"));
            }
        }
        if d.target_bay().is_none() {
            return Err(bad("tasks.docking.target", "no bay shows this symbol"));
        }
        Ok(())
    }

    fn check_light(&self, cat: &Catalogue) -> Result<(), CourseError> {
        let l = &self.tasks.light_buoy;
        let k = kind_of(cat, "tasks.light_buoy.buoy", &l.buoy)?;
        let Some(geom) = k.light.as_ref().filter(|_| k.class == Class::LightBuoy) else {
            return Err(bad("tasks.light_buoy.buoy.kind", format!("`{}` is not a light buoy", l.buoy.kind)));
        };
        if l.sequence.len() != 3 {
            return Err(bad("tasks.light_buoy.sequence", format!("has {} colours, allowed: 3", l.sequence.len())));
        }
        for (i, c) in l.sequence.iter().enumerate() {
            if !geom.leds.iter().any(|p| p.colour == *c) {
                return Err(bad(
                    "tasks.light_buoy.sequence",
                    format!("colour {i} ({}) is not an LED colour", colour_name(*c)),
                ));
            }
            if i > 0 && l.sequence[i - 1] == *c {
                return Err(bad(
                    "tasks.light_buoy.sequence",
                    format!("colour {i} repeats {} (no colour twice in a row)", colour_name(*c)),
                ));
            }
        }
        Ok(())
    }

    fn check_obstacles(&self, cat: &Catalogue, beam_m: f64) -> Result<(), CourseError> {
        let t = &self.tasks.obstacles;
        let mut chosen = [None, None];
        for (side, (name, gates, want)) in
            [("entry_gates", &t.entry_gates, t.entry_colour), ("exit_gates", &t.exit_gates, t.exit_colour)]
                .into_iter()
                .enumerate()
        {
            let fl = format!("tasks.obstacles.{name}");
            if gates.is_empty() {
                return Err(bad(fl, "no gates"));
            }
            let mut colours = Vec::new();
            for (i, g) in gates.iter().enumerate() {
                let f = format!("{fl}[{i}]");
                buoy_class(cat, &format!("{f}.left"), &g.left)?;
                buoy_class(cat, &format!("{f}.right"), &g.right)?;
                let c = g.left.colour_in(cat);
                if g.right.colour_in(cat) != c {
                    return Err(bad(format!("{f}.right.colour"), "a gate's two buoys must have one colour"));
                }
                if colours.contains(&c) {
                    return Err(bad(format!("{f}.left.colour"), "two gates of one colour"));
                }
                colours.push(c);
                // Left must be to port when crossing toward the field's far side: checked by the
                // judge; here only the width.
                check_gate_width(cat, &f, &g.left, &g.right, beam_m)?;
            }
            let Some(j) = colours.iter().position(|c| *c == want) else {
                let key = if side == 0 { "entry_colour" } else { "exit_colour" };
                return Err(bad(format!("tasks.obstacles.{key}"), format!("no gate is {}", colour_name(want))));
            };
            chosen[side] = Some(gates[j].centre_m());
        }
        if !OBSTACLES.contains(&t.buoys.len()) {
            return Err(bad("tasks.obstacles.buoys", format!("has {} buoys, allowed: 15..=30", t.buoys.len())));
        }
        for (i, b) in t.buoys.iter().enumerate() {
            buoy_class(cat, &format!("tasks.obstacles.buoys[{i}]"), b)?;
        }
        let (Some(entry), Some(exit)) = (chosen[0], chosen[1]) else { return Ok(()) };
        if !self.field_passable(cat, entry, exit, beam_m / 2.0 + GATE_MARGIN_M / 2.0) {
            return Err(bad(
                "tasks.obstacles.buoys",
                "no passable path for the boat from the entry gate to the exit gate through the field",
            ));
        }
        Ok(())
    }

    /// Breadth-first search on a grid over the obstacle field's bounding box, for a disc of radius
    /// `clearance` from `from` to `to`.
    fn field_passable(&self, cat: &Catalogue, from: [f64; 2], to: [f64; 2], clearance: f64) -> bool {
        let t = &self.tasks.obstacles;
        let all: Vec<&Placed> =
            t.entry_gates.iter().chain(&t.exit_gates).flat_map(|g| [&g.left, &g.right]).chain(&t.buoys).collect();
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in &all {
            for k in 0..2 {
                lo[k] = lo[k].min(p.position_m[k]);
                hi[k] = hi[k].max(p.position_m[k]);
            }
        }
        let parts: Vec<WorldFlat> = all
            .iter()
            .filter_map(|p| cat.get(&p.kind).map(|k| (p, k)))
            .flat_map(|(p, k)| k.footprint.iter().map(move |f| WorldFlat::place(f, p)))
            .collect();
        let nx = ((hi[0] - lo[0]) / GRID_M).ceil() as usize + 1;
        let ny = ((hi[1] - lo[1]) / GRID_M).ceil() as usize + 1;
        if nx * ny > 4_000_000 {
            return false;
        }
        let cell = |q: [f64; 2]| {
            let i = ((q[0] - lo[0]) / GRID_M).round().clamp(0.0, (nx - 1) as f64) as usize;
            let j = ((q[1] - lo[1]) / GRID_M).round().clamp(0.0, (ny - 1) as f64) as usize;
            (i, j)
        };
        let free = |i: usize, j: usize| {
            let q = [lo[0] + i as f64 * GRID_M, lo[1] + j as f64 * GRID_M];
            parts.iter().all(|w| w.distance_to(q) >= clearance)
        };
        let (start, goal) = (cell(from), cell(to));
        if !free(start.0, start.1) || !free(goal.0, goal.1) {
            return false;
        }
        let mut seen = vec![false; nx * ny];
        let mut queue = std::collections::VecDeque::from([start]);
        seen[start.1 * nx + start.0] = true;
        while let Some((i, j)) = queue.pop_front() {
            if (i, j) == goal {
                return true;
            }
            let n = [(i.wrapping_sub(1), j), (i + 1, j), (i, j.wrapping_sub(1)), (i, j + 1)];
            for (a, b) in n {
                if a < nx && b < ny && !seen[b * nx + a] {
                    seen[b * nx + a] = true;
                    if free(a, b) {
                        queue.push_back((a, b));
                    }
                }
            }
        }
        false
    }
}

fn kind_of<'c>(cat: &'c Catalogue, path: &str, p: &Placed) -> Result<&'c ObjectKind, CourseError> {
    let Some(k) = cat.get(&p.kind) else {
        return Err(bad(format!("{path}.kind"), format!("unknown kind `{}`", p.kind)));
    };
    if let Some(c) = p.colour
        && k.paint(c).is_none()
    {
        return Err(bad(format!("{path}.colour"), format!("kind `{}` does not come in {}", p.kind, colour_name(c))));
    }
    Ok(k)
}

fn buoy_class(cat: &Catalogue, path: &str, p: &Placed) -> Result<(), CourseError> {
    let k = kind_of(cat, path, p)?;
    if matches!(k.class, Class::Buoy | Class::Totem) {
        Ok(())
    } else {
        Err(bad(format!("{path}.kind"), format!("`{}` is not a buoy or totem", p.kind)))
    }
}

/// Clear width between two gate buoys' footprints against the boat's beam plus a margin each side.
fn check_gate_width(cat: &Catalogue, f: &str, a: &Placed, b: &Placed, beam_m: f64) -> Result<(), CourseError> {
    let r = |p: &Placed| cat.get(&p.kind).map_or(0.0, ObjectKind::footprint_radius);
    let clear = dist(a.position_m, b.position_m) - r(a) - r(b);
    let need = beam_m + 2.0 * GATE_MARGIN_M;
    if clear < need {
        return Err(bad(
            f.to_owned(),
            format!(
                "gate is {clear:.2} m clear, narrower than the boat's beam {beam_m} m plus {GATE_MARGIN_M} m each side"
            ),
        ));
    }
    Ok(())
}

/// The object's position and the corners of its footprint's parts, ENU m.
fn footprint_corners(cat: &Catalogue, p: &Placed) -> Vec<[f64; 2]> {
    let mut v = vec![p.position_m];
    if let Some(k) = cat.get(&p.kind) {
        v.extend(k.footprint.iter().flat_map(|f| WorldFlat::place(f, p).corners()));
    }
    v
}

/// Signed distance of `p` inside the convex counter-clockwise polygon `area` (negative outside).
fn area_margin(area: &[[f64; 2]], p: [f64; 2]) -> f64 {
    let n = area.len();
    (0..n)
        .map(|i| {
            let (a, b) = (area[i], area[(i + 1) % n]);
            let e = sub(b, a);
            cross(e, sub(p, a)) / e[0].hypot(e[1])
        })
        .fold(f64::INFINITY, f64::min)
}
