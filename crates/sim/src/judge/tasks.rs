//! The five task scorers. Each holds its time window, its contacts and its notes, is fed the
//! events of its task, and turns them into a [`TaskScore`] with the rules of the module
//! [`crate::judge`].

use robotx_msgs::{Colour, TaskId, TaskReport};

use super::geom::{Crossing, GateLine, WorldRect};
use super::scorecard::TaskScore;

/// Points per navigation gate passed in order and direction.
pub const GATE_POINTS: f64 = 10.0;
/// Bonus for passing every navigation gate.
pub const NAVIGATION_BONUS: f64 = 1.0;
/// Most points for the pinger position.
pub const PINGER_POINTS: f64 = 20.0;
/// Pinger error up to which the position scores in full, m.
pub const PINGER_FULL_M: f64 = 3.0;
/// Pinger error from which the position scores nothing, m (VRX: the error starts at 10 m).
pub const PINGER_ZERO_M: f64 = 10.0;
/// Points for the colour of the buoy closest to the pinger.
pub const PINGER_COLOUR_POINTS: f64 = 10.0;
/// Points for docking in any bay.
pub const DOCK_ANY_POINTS: f64 = 15.0;
/// Extra points when that bay is the target's.
pub const DOCK_RIGHT_POINTS: f64 = 5.0;
/// Points for the right light sequence.
pub const LIGHT_POINTS: f64 = 10.0;
/// Points for the right obstacle entry gate, and again for the right exit gate.
pub const OBSTACLE_GATE_POINTS: f64 = 10.0;

/// When a task's events count: from `start_s` to `start_s + limit_s`, both included.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Window {
    pub(crate) start_s: f64,
    pub(crate) limit_s: f64,
}

impl Window {
    pub(crate) fn contains(&self, t_s: f64) -> bool {
        t_s.is_finite() && t_s >= self.start_s && t_s <= self.start_s + self.limit_s
    }
}

/// What every task keeps: its window, contacts and notes.
#[derive(Clone, Debug)]
pub(crate) struct Base {
    pub(crate) window: Window,
    pub(crate) contacts: u32,
    pub(crate) notes: Vec<String>,
}

impl Base {
    pub(crate) fn new(limit_s: f64) -> Self {
        Base { window: Window { start_s: 0.0, limit_s }, contacts: 0, notes: Vec::new() }
    }

    /// Counts a contact at `t_s` if inside the window.
    pub(crate) fn contact(&mut self, t_s: f64, object: usize, how: Option<super::ContactHow>) {
        if self.window.contains(t_s) {
            self.contacts += 1;
            let how = how.map(|h| format!(" ({h})")).unwrap_or_default();
            self.notes.push(format!("contact with object {object} at {t_s:.2} s{how}"));
        }
    }

    /// The task line: `points` less `penalty` per contact, never below 0.
    pub(crate) fn score(&self, task: TaskId, max: f64, points: f64, penalty: f64) -> TaskScore {
        let mut s = TaskScore::new(task, max);
        s.score = (points - penalty * f64::from(self.contacts)).max(0.0);
        s.contacts = self.contacts;
        s.notes = self.notes.clone();
        s
    }
}

/// Task 1.
#[derive(Clone, Debug)]
pub(crate) struct Navigation {
    pub(crate) base: Base,
    gates: Vec<GateLine>,
    /// Gates scored so far, in order: the next gate that can score.
    next: usize,
}

impl Navigation {
    pub(crate) fn new(limit_s: f64, gates: Vec<GateLine>) -> Self {
        Navigation { base: Base::new(limit_s), gates, next: 0 }
    }

    pub(crate) fn step(&mut self, t_s: f64, from: [f64; 2], to: [f64; 2]) {
        if !self.base.window.contains(t_s) {
            return;
        }
        for (i, g) in self.gates.iter().enumerate() {
            let n = i + 1;
            let note = match g.crossing(from, to) {
                None => continue,
                Some(Crossing::Backward) => format!("gate {n} crossed backwards at {t_s:.2} s: invalid"),
                Some(Crossing::Forward) if i == self.next => {
                    self.next += 1;
                    format!("gate {n} passed at {t_s:.2} s")
                }
                Some(Crossing::Forward) if i < self.next => format!("gate {n} passed again at {t_s:.2} s"),
                Some(Crossing::Forward) => {
                    format!("gate {n} passed at {t_s:.2} s before gate {}: out of order, no points", self.next + 1)
                }
            };
            self.base.notes.push(note);
        }
    }

    pub(crate) fn score(&self, penalty: f64) -> TaskScore {
        let all = !self.gates.is_empty() && self.next == self.gates.len();
        let bonus = if all { NAVIGATION_BONUS } else { 0.0 };
        let max = GATE_POINTS * self.gates.len() as f64 + NAVIGATION_BONUS;
        self.base.score(TaskId::Navigation, max, GATE_POINTS * self.next as f64 + bonus, penalty)
    }
}

/// Task 2.
#[derive(Clone, Debug)]
pub(crate) struct Acoustic {
    pub(crate) base: Base,
    pinger_m: [f64; 2],
    closest_colour: Option<Colour>,
    last: Option<(f64, TaskReport)>,
}

impl Acoustic {
    pub(crate) fn new(limit_s: f64, pinger_m: [f64; 2], closest_colour: Option<Colour>) -> Self {
        Acoustic { base: Base::new(limit_s), pinger_m, closest_colour, last: None }
    }

    pub(crate) fn report(&mut self, t_s: f64, r: &TaskReport) {
        if self.base.window.contains(t_s) {
            self.last = Some((t_s, *r));
        } else {
            self.base.notes.push(format!("report at {t_s:.2} s outside the task's time window: ignored"));
        }
    }

    /// Position points for a horizontal error `e_m`: full up to [`PINGER_FULL_M`], linear to 0 at
    /// [`PINGER_ZERO_M`], 0 beyond or when not finite.
    pub(crate) fn position_points(e_m: f64) -> f64 {
        if !e_m.is_finite() || e_m >= PINGER_ZERO_M {
            0.0
        } else if e_m <= PINGER_FULL_M {
            PINGER_POINTS
        } else {
            PINGER_POINTS * (PINGER_ZERO_M - e_m) / (PINGER_ZERO_M - PINGER_FULL_M)
        }
    }

    pub(crate) fn score(&self, penalty: f64) -> TaskScore {
        let max = PINGER_POINTS + PINGER_COLOUR_POINTS;
        let Some((t_s, r)) = self.last else {
            let mut s = self.base.score(TaskId::Acoustic, max, 0.0, penalty);
            s.notes.push("no report within the time window".into());
            return s;
        };
        let e = (r.position.x - self.pinger_m[0]).hypot(r.position.y - self.pinger_m[1]);
        let pos = Self::position_points(e);
        let right_colour = r.colour != Colour::Unknown && Some(r.colour) == self.closest_colour;
        let colour = if right_colour { PINGER_COLOUR_POINTS } else { 0.0 };
        let mut s = self.base.score(TaskId::Acoustic, max, pos + colour, penalty);
        s.notes.push(format!("report at {t_s:.2} s: position error {e:.2} m, {pos:.2} points"));
        s.notes.push(match (right_colour, self.closest_colour) {
            (true, _) => format!("colour {:?} right", r.colour),
            (false, Some(c)) => format!("colour {:?} wrong (closest buoy is {c:?})", r.colour),
            (false, None) => "no buoy around the pinger: no colour points".into(),
        });
        s
    }
}

/// Task 3.
#[derive(Clone, Debug)]
pub(crate) struct Docking {
    pub(crate) base: Base,
    /// Each bay's inner zone.
    zones: Vec<WorldRect>,
    target: Option<usize>,
    dwell_s: f64,
    /// The bay the footprint is in now, and since when.
    inside: Option<(usize, f64)>,
    docked: Vec<bool>,
}

impl Docking {
    pub(crate) fn new(limit_s: f64, zones: Vec<WorldRect>, target: Option<usize>, dwell_s: f64) -> Self {
        let docked = vec![false; zones.len()];
        Docking { base: Base::new(limit_s), zones, target, dwell_s, inside: None, docked }
    }

    pub(crate) fn step(&mut self, t_s: f64, footprint: &WorldRect) {
        let now = if self.base.window.contains(t_s) {
            self.zones.iter().position(|z| z.contains_rect(footprint))
        } else {
            None
        };
        match (self.inside, now) {
            (Some((b, since)), Some(n)) if b == n => {
                if t_s - since >= self.dwell_s && !self.docked[b] {
                    self.docked[b] = true;
                    self.base.notes.push(format!("docked in bay {b} for {:.2} s at {t_s:.2} s", t_s - since));
                }
            }
            (was, now) => {
                if let Some((b, since)) = was
                    && !self.docked[b]
                {
                    self.base.notes.push(format!(
                        "left bay {b} after {:.2} s, short of the {:.1} s dwell",
                        t_s - since,
                        self.dwell_s
                    ));
                }
                self.inside = now.map(|n| (n, t_s));
            }
        }
    }

    pub(crate) fn report(&mut self, t_s: f64, r: &TaskReport) {
        self.base.notes.push(format!("report at {t_s:.2} s: bay {}, symbol {:?} (not scored)", r.bay, r.shape));
    }

    pub(crate) fn score(&self, penalty: f64) -> TaskScore {
        let any = self.docked.iter().any(|&d| d);
        let right = self.target.is_some_and(|b| self.docked.get(b).copied().unwrap_or(false));
        let points = if any { DOCK_ANY_POINTS } else { 0.0 } + if right { DOCK_RIGHT_POINTS } else { 0.0 };
        let mut s = self.base.score(TaskId::Docking, DOCK_ANY_POINTS + DOCK_RIGHT_POINTS, points, penalty);
        if !any {
            s.notes.push("never docked".into());
        }
        s
    }
}

/// Task 4.
#[derive(Clone, Debug)]
pub(crate) struct Light {
    pub(crate) base: Base,
    sequence: Vec<Colour>,
    first: Option<(f64, [Colour; 3])>,
}

impl Light {
    pub(crate) fn new(limit_s: f64, sequence: Vec<Colour>) -> Self {
        Light { base: Base::new(limit_s), sequence, first: None }
    }

    pub(crate) fn report(&mut self, t_s: f64, r: &TaskReport) {
        if !self.base.window.contains(t_s) {
            self.base.notes.push(format!("report at {t_s:.2} s outside the task's time window: ignored"));
        } else if self.first.is_some() {
            self.base.notes.push(format!("report at {t_s:.2} s ignored: only the first report counts"));
        } else {
            self.first = Some((t_s, r.sequence));
        }
    }

    pub(crate) fn score(&self, penalty: f64) -> TaskScore {
        let (points, note) = match self.first {
            None => (0.0, "no report within the time window".to_owned()),
            Some((t_s, seq)) if seq[..] == self.sequence[..] => (LIGHT_POINTS, format!("report at {t_s:.2} s right")),
            Some((t_s, seq)) => (0.0, format!("report at {t_s:.2} s: {seq:?} wrong, shown {:?}", self.sequence)),
        };
        let mut s = self.base.score(TaskId::LightBuoy, LIGHT_POINTS, points, penalty);
        s.notes.push(note);
        s
    }
}

/// Task 5.
#[derive(Clone, Debug)]
pub(crate) struct Obstacles {
    pub(crate) base: Base,
    entry_colour: Colour,
    exit_colour: Colour,
    entry_gates: Vec<(GateLine, Colour)>,
    exit_gates: Vec<(GateLine, Colour)>,
    entered: bool,
    exited: bool,
}

impl Obstacles {
    pub(crate) fn new(
        limit_s: f64,
        (entry_colour, entry_gates): (Colour, Vec<(GateLine, Colour)>),
        (exit_colour, exit_gates): (Colour, Vec<(GateLine, Colour)>),
    ) -> Self {
        Obstacles {
            base: Base::new(limit_s),
            entry_colour,
            exit_colour,
            entry_gates,
            exit_gates,
            entered: false,
            exited: false,
        }
    }

    pub(crate) fn step(&mut self, t_s: f64, from: [f64; 2], to: [f64; 2]) {
        if !self.base.window.contains(t_s) {
            return;
        }
        for &(g, c) in &self.entry_gates {
            let note = match g.crossing(from, to) {
                None => continue,
                Some(Crossing::Backward) => format!("{c:?} entry gate crossed backwards at {t_s:.2} s: no points"),
                Some(Crossing::Forward) if c != self.entry_colour => {
                    format!("entered through the {c:?} gate at {t_s:.2} s, wanted {:?}: no points", self.entry_colour)
                }
                Some(Crossing::Forward) if self.entered => format!("entered again at {t_s:.2} s"),
                Some(Crossing::Forward) => {
                    self.entered = true;
                    format!("entered through the {c:?} gate at {t_s:.2} s")
                }
            };
            self.base.notes.push(note);
        }
        for &(g, c) in &self.exit_gates {
            let note = match g.crossing(from, to) {
                None => continue,
                Some(Crossing::Backward) => format!("{c:?} exit gate crossed backwards at {t_s:.2} s: no points"),
                Some(Crossing::Forward) if c != self.exit_colour => {
                    format!("left through the {c:?} gate at {t_s:.2} s, wanted {:?}: no points", self.exit_colour)
                }
                Some(Crossing::Forward) if !self.entered => {
                    format!("left through the {c:?} gate at {t_s:.2} s without a correct entry: no points")
                }
                Some(Crossing::Forward) if self.exited => format!("left again at {t_s:.2} s"),
                Some(Crossing::Forward) => {
                    self.exited = true;
                    format!("left through the {c:?} gate at {t_s:.2} s")
                }
            };
            self.base.notes.push(note);
        }
    }

    pub(crate) fn score(&self, penalty: f64) -> TaskScore {
        let points = OBSTACLE_GATE_POINTS * (f64::from(u8::from(self.entered)) + f64::from(u8::from(self.exited)));
        self.base.score(TaskId::Obstacles, 2.0 * OBSTACLE_GATE_POINTS, points, penalty)
    }
}
