//! Gates: pairs of tracked buoys to pass between, recognised by their colours and spacing.
//!
//! Each [`GateRule`] names the colour to leave to port, the colour to leave to starboard and
//! the spacing: RobotX's navigation gates are green to port and red to starboard, 10-20 m
//! wide; the obstacle field's gates are two buoys of one colour, about 8 m apart. Rules pair
//! independently (a buoy may be in a gate of each rule: the red buoy beside the field's green
//! gate must still be free to make the red gate), and within a rule candidate pairs are taken
//! nearest first, each buoy in one gate at most. Both buoys need a colour decided with at least
//! `min_confidence`.
//!
//! The passing direction is perpendicular to the line from the left buoy to the right one,
//! `v = R - L`, turned by +90 deg: `dir = atan2(v_x, -v_y)`, so the left buoy is on the port
//! side. A gate of one colour has no side of its own: its buoys are ordered by track id, and
//! whoever passes it chooses the side (the helm's `gate_any_side`). A pair keeps its gate id
//! for as long as both tracks live.

use crate::track::Track;
use robotx_msgs::{Colour, Gate, GateList, MAX_GATES, Point2, Stamp};

/// One kind of gate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GateRule {
    /// Colour to leave to port.
    pub left: Colour,
    /// Colour to leave to starboard (the same as `left` for a gate of one colour).
    pub right: Colour,
    /// Least and greatest distance between the two buoys, m.
    pub spacing_m: [f64; 2],
}

/// Parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct GateParams {
    /// The kinds of gate to look for.
    pub rules: Vec<GateRule>,
    /// Least colour confidence of either buoy.
    pub min_confidence: f32,
}

impl Default for GateParams {
    /// The course's gates: green to port and red to starboard 4-30 m apart (navigation), and
    /// red, green or blue pairs 4-14 m apart (the obstacle field's entry and exit).
    fn default() -> Self {
        let one = |c| GateRule { left: c, right: c, spacing_m: [4.0, 14.0] };
        Self {
            rules: vec![
                GateRule { left: Colour::Green, right: Colour::Red, spacing_m: [4.0, 30.0] },
                one(Colour::Red),
                one(Colour::Green),
                one(Colour::Blue),
            ],
            min_confidence: 0.6,
        }
    }
}

/// The gate finder, the ids it has handed out, and its buffers.
#[derive(Clone, Debug, Default)]
pub struct GateFinder {
    params: GateParams,
    /// (left track, right track, gate id).
    known: Vec<(u32, u32, u32)>,
    next_id: u32,
    /// This cycle's tracks of the left and the right colour, and the pairs within spacing.
    left: Vec<usize>,
    right: Vec<usize>,
    pairs: Vec<(f64, usize, usize)>,
    used: Vec<bool>,
}

impl GateFinder {
    /// A finder with `params`.
    pub fn new(params: GateParams) -> Self {
        Self { params, next_id: 1, ..Self::default() }
    }

    /// The gates among `tracks` into `out`, stamped `stamp`.
    pub fn update(&mut self, tracks: &[Track], stamp: Stamp, out: &mut GateList) {
        out.stamp = stamp;
        out.gates.clear();
        for k in 0..self.params.rules.len() {
            let rule = self.params.rules[k];
            self.pair(tracks, rule, out);
        }
        // Forget the pairs whose tracks have ended.
        self.known.retain(|k| tracks.iter().any(|t| t.id == k.0) && tracks.iter().any(|t| t.id == k.1));
    }

    /// The gates of one rule, appended to `out`.
    fn pair(&mut self, tracks: &[Track], rule: GateRule, out: &mut GateList) {
        let min_conf = self.params.min_confidence;
        let (left, right) = (&mut self.left, &mut self.right);
        left.clear();
        right.clear();
        for (i, t) in tracks.iter().enumerate() {
            let (colour, conf) = t.colour();
            if conf >= min_conf {
                if colour == rule.left {
                    left.push(i);
                }
                if colour == rule.right && rule.right != rule.left {
                    right.push(i);
                }
            }
        }
        let one_colour = rule.left == rule.right;
        let (lo2, hi2) = (rule.spacing_m[0].powi(2), rule.spacing_m[1].powi(2));
        self.pairs.clear();
        let others: &[usize] = if one_colour { left } else { right };
        for (a, &l) in left.iter().enumerate() {
            for &r in others.iter().skip(if one_colour { a + 1 } else { 0 }) {
                let (p, q) = (tracks[l].position, tracks[r].position);
                let d2 = (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2);
                if (lo2..=hi2).contains(&d2) {
                    // One colour: the lower track id is the "left" one, so the pair is stable.
                    let (l, r) = if one_colour && tracks[r].id < tracks[l].id { (r, l) } else { (l, r) };
                    self.pairs.push((d2, l, r));
                }
            }
        }
        self.pairs.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
        self.used.clear();
        self.used.resize(tracks.len(), false);
        for &(_, li, ri) in &self.pairs {
            if self.used[li] || self.used[ri] || out.gates.len() == MAX_GATES {
                continue;
            }
            (self.used[li], self.used[ri]) = (true, true);
            let (l, r) = (&tracks[li], &tracks[ri]);
            let id = match self.known.iter().find(|k| k.0 == l.id && k.1 == r.id) {
                Some(k) => k.2,
                None => {
                    let id = self.next_id;
                    self.next_id = self.next_id.wrapping_add(1).max(1);
                    self.known.push((l.id, r.id, id));
                    id
                }
            };
            let v = [r.position[0] - l.position[0], r.position[1] - l.position[1]];
            let ((lc, lconf), (rc, rconf)) = (l.colour(), r.colour());
            let _ = out.gates.push(Gate {
                id,
                left: Point2 { x: l.position[0], y: l.position[1] },
                right: Point2 { x: r.position[0], y: r.position[1] },
                left_id: l.id,
                right_id: r.id,
                left_colour: lc,
                right_colour: rc,
                direction: v[0].atan2(-v[1]),
                confidence: lconf.min(rconf),
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::{Tracker, TrackerParams};
    use robotx_msgs::{ColourVote, ColourVotes, Feature, FeatureList};

    #[test]
    fn gates_pair_green_left_and_red_right_with_the_passing_direction() {
        // Two gates across the boat's way north: green on the west (port going north), red on
        // the east; a white buoy and a red one too far apart to pair with anything.
        let at = [
            (1, 0.0, 10.0, Colour::Green),
            (2, 10.0, 10.0, Colour::Red),
            (3, 0.0, 30.0, Colour::Green),
            (4, 10.0, 30.0, Colour::Red),
            (5, 5.0, 20.0, Colour::White),
            (6, 60.0, 60.0, Colour::Red),
        ];
        let mut tr = Tracker::new(TrackerParams::default());
        let mut l = FeatureList::default();
        for &(id, x, y, _) in &at {
            l.features.push(Feature { id, position: Point2 { x, y }, ..Default::default() }).unwrap();
        }
        tr.update(&l);
        let mut v = ColourVotes::default();
        for &(id, _, _, c) in &at {
            v.votes.push(ColourVote { feature_id: id, colour: c, confidence: 0.9, u: 0.0, v: 0.0 }).unwrap();
        }
        tr.on_colours(&v);
        let mut gf = GateFinder::new(GateParams::default());
        let mut out = GateList::default();
        gf.update(tr.tracks(), Stamp::ZERO, &mut out);
        let gates = out.gates.as_slice();
        assert_eq!(gates.len(), 2, "{gates:?}");
        for g in gates {
            assert_eq!((g.left_colour, g.right_colour), (Colour::Green, Colour::Red));
            assert!(g.left.x < g.right.x);
            // North.
            assert!((g.direction - std::f64::consts::FRAC_PI_2).abs() < 1e-9, "{g:?}");
        }
        // The same pairs keep their ids.
        let ids: Vec<u32> = gates.iter().map(|g| g.id).collect();
        gf.update(tr.tracks(), Stamp::ZERO, &mut out);
        assert_eq!(out.gates.iter().map(|g| g.id).collect::<Vec<_>>(), ids);
    }
}

#[cfg(test)]
mod one_colour {
    use super::*;
    use crate::track::{Tracker, TrackerParams};
    use robotx_msgs::{ColourVote, ColourVotes, Feature, FeatureList};

    #[test]
    fn a_row_of_one_colour_gates_pairs_each_colour_even_where_red_and_green_are_nearer() {
        // The 2014 entry row, along y at x = 40: red at -66 and -58, green at -54 and -46, blue
        // at -42 and -34. The red at -58 and the green at -54 are 4 m apart, nearer than any
        // gate's own pair: a green-red rule pairs them, and still each colour's gate is found.
        let at = [
            (1, 40.0, -66.0, Colour::Red),
            (2, 40.0, -58.0, Colour::Red),
            (3, 40.0, -54.0, Colour::Green),
            (4, 40.0, -46.0, Colour::Green),
            (5, 40.0, -42.0, Colour::Blue),
            (6, 40.0, -34.0, Colour::Blue),
            (7, 50.0, -55.0, Colour::Black),
        ];
        let mut tr = Tracker::new(TrackerParams::default());
        let mut l = FeatureList::default();
        for &(id, x, y, _) in &at {
            l.features.push(Feature { id, position: Point2 { x, y }, ..Default::default() }).unwrap();
        }
        tr.update(&l);
        let mut v = ColourVotes::default();
        for &(id, _, _, c) in &at {
            v.votes.push(ColourVote { feature_id: id, colour: c, confidence: 0.9, u: 0.0, v: 0.0 }).unwrap();
        }
        tr.on_colours(&v);
        let mut gf = GateFinder::new(GateParams::default());
        let mut out = GateList::default();
        gf.update(tr.tracks(), Stamp::ZERO, &mut out);
        for c in [Colour::Red, Colour::Green, Colour::Blue] {
            let g: Vec<&Gate> = out.gates.iter().filter(|g| g.left_colour == c && g.right_colour == c).collect();
            assert_eq!(g.len(), 1, "{c:?}: {:?}", out.gates);
            let width = (g[0].left.x - g[0].right.x).hypot(g[0].left.y - g[0].right.y);
            assert!((width - 8.0).abs() < 1e-9, "{c:?} {width}");
            // Passing it either way is a matter for the helm; the direction is across the row.
            assert!((g[0].direction.cos().abs() - 1.0).abs() < 1e-9, "{:?}", g[0]);
        }
        // The green-to-port, red-to-starboard rule finds its own pairs too (a navigation gate
        // of the wrong area; the mission judges by area).
        assert!(out.gates.iter().any(|g| (g.left_colour, g.right_colour) == (Colour::Green, Colour::Red)));
        let ids: Vec<u32> = out.gates.iter().map(|g| g.id).collect();
        gf.update(tr.tracks(), Stamp::ZERO, &mut out);
        assert_eq!(out.gates.iter().map(|g| g.id).collect::<Vec<_>>(), ids, "ids kept");
    }
}
