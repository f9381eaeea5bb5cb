//! Gates: pairs of tracked buoys to pass between, recognised by their colours and spacing.
//!
//! A gate is a buoy of the left colour (to port when passing) and one of the right colour (to
//! starboard), each decided with at least `min_confidence`, `spacing_m` apart. Candidate pairs
//! are taken nearest first, each buoy in one gate at most. The passing direction is
//! perpendicular to the line from the left buoy to the right one, `v = R - L`, turned by +90
//! deg: `dir = atan2(v_x, -v_y)`, so the left buoy is on the port side. A pair keeps its gate
//! id for as long as both tracks live.

use crate::track::Track;
use robotx_msgs::{Colour, Gate, GateList, MAX_GATES, Point2, Stamp};

/// Parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GateParams {
    /// Colour to leave to port.
    pub left: Colour,
    /// Colour to leave to starboard.
    pub right: Colour,
    /// Least and greatest distance between the two buoys, m.
    pub spacing_m: [f64; 2],
    /// Least colour confidence of either buoy.
    pub min_confidence: f32,
}

impl Default for GateParams {
    /// Green to port, red to starboard (the course's gates), 4-30 m apart.
    fn default() -> Self {
        Self { left: Colour::Green, right: Colour::Red, spacing_m: [4.0, 30.0], min_confidence: 0.6 }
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
        let p = self.params;
        let (left, right) = (&mut self.left, &mut self.right);
        left.clear();
        right.clear();
        for (i, t) in tracks.iter().enumerate() {
            let (colour, conf) = t.colour();
            if conf >= p.min_confidence {
                if colour == p.left {
                    left.push(i);
                } else if colour == p.right {
                    right.push(i);
                }
            }
        }
        let (lo2, hi2) = (p.spacing_m[0].powi(2), p.spacing_m[1].powi(2));
        self.pairs.clear();
        for &l in left.iter() {
            for &r in right.iter() {
                let (a, b) = (tracks[l].position, tracks[r].position);
                let d2 = (b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2);
                if (lo2..=hi2).contains(&d2) {
                    self.pairs.push((d2, l, r));
                }
            }
        }
        self.pairs.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
        out.stamp = stamp;
        out.gates.clear();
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
        // Forget the pairs whose tracks have ended.
        self.known.retain(|k| tracks.iter().any(|t| t.id == k.0) && tracks.iter().any(|t| t.id == k.1));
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
