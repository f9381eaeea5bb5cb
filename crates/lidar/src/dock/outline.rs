//! The dock's outline as a lidar sees it from the water: the faces of its boxes and boards that
//! no part at least as tall stands against.
//!
//! Each part is an axis-aligned rectangle of the dock frame with a height. An edge of part `A`
//! is hidden where the point just outside it, `q + eps n`, lies inside a part `B` with
//! `h_B >= h_A`: a finger's back end against the wall, the wall's front behind a board. The
//! board's back stays (it rises above the 0.4 m wall).

/// A footprint: an axis-aligned rectangle of the dock frame and the height of what stands on it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    /// Lower corner (x, y), m.
    pub min: [f64; 2],
    /// Upper corner, m.
    pub max: [f64; 2],
    /// Height of its top above the water, m.
    pub top: f64,
}

impl Rect {
    /// True when `p` is inside or on the edge.
    #[inline]
    pub fn contains(&self, p: [f64; 2]) -> bool {
        p[0] >= self.min[0] && p[0] <= self.max[0] && p[1] >= self.min[1] && p[1] <= self.max[1]
    }
}

/// One face of the outline: from `a` to `b`, with its outward unit normal `n`, standing from
/// the water to `top`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// Start, m.
    pub a: [f64; 2],
    /// End, m.
    pub b: [f64; 2],
    /// Outward unit normal.
    pub n: [f64; 2],
    /// Height of the face's top above the water, m.
    pub top: f64,
    /// `b - a`.
    d: [f64; 2],
    /// `1 / |b - a|^2`.
    inv_len2: f64,
}

impl Segment {
    /// The face from `a` to `b` (distinct points) facing `n`, `top` high.
    pub fn new(a: [f64; 2], b: [f64; 2], n: [f64; 2], top: f64) -> Self {
        let d = [b[0] - a[0], b[1] - a[1]];
        Self { a, b, n, top, d, inv_len2: 1.0 / (d[0] * d[0] + d[1] * d[1]) }
    }

    /// Length, m.
    pub fn length(&self) -> f64 {
        self.d[0].hypot(self.d[1])
    }

    /// Where along the face `p`'s closest point lies, `t = clamp((p - a) . d / |d|^2, 0, 1)`.
    #[inline]
    pub fn param(&self, p: [f64; 2]) -> f64 {
        (((p[0] - self.a[0]) * self.d[0] + (p[1] - self.a[1]) * self.d[1]) * self.inv_len2).clamp(0.0, 1.0)
    }

    /// The point at `t`.
    #[inline]
    pub fn at(&self, t: f64) -> [f64; 2] {
        [self.a[0] + t * self.d[0], self.a[1] + t * self.d[1]]
    }

    /// True when `s` is in front of the face (on its normal's side): a sensor there can see it.
    #[inline]
    pub fn faces(&self, s: [f64; 2]) -> bool {
        (s[0] - self.a[0]) * self.n[0] + (s[1] - self.a[1]) * self.n[1] > 0.0
    }
}

/// Pieces shorter than this are left out, m: a board's 5 cm ends explain nothing.
const MIN_PIECE_M: f64 = 0.1;

/// The visible outline of `parts` (see the module's doc), appended to `out`.
pub fn outline(parts: &[Rect], out: &mut Vec<Segment>) {
    let eps = 1e-6;
    for (i, r) in parts.iter().enumerate() {
        // Each side: the axis its coordinate is fixed on, that coordinate, the outward sign.
        for (k, c, sign) in [(0, r.min[0], -1.0), (0, r.max[0], 1.0), (1, r.min[1], -1.0), (1, r.max[1], 1.0)] {
            let o = 1 - k;
            let (lo, hi) = (r.min[o], r.max[o]);
            let probe = c + sign * eps;
            let mut covered: Vec<(f64, f64)> = parts
                .iter()
                .enumerate()
                .filter(|&(j, q)| j != i && q.top >= r.top && q.min[k] < probe && probe < q.max[k])
                .map(|(_, q)| (q.min[o].max(lo), q.max[o].min(hi)))
                .filter(|(a, b)| b > a)
                .collect();
            covered.sort_by(|a, b| a.0.total_cmp(&b.0));
            let mut from = lo;
            let mut pieces = Vec::new();
            for (a, b) in covered {
                if a > from {
                    pieces.push((from, a));
                }
                from = from.max(b);
            }
            pieces.push((from, hi));
            for (a, b) in pieces.into_iter().filter(|(a, b)| b - a >= MIN_PIECE_M) {
                let point = |t: f64| if k == 0 { [c, t] } else { [t, c] };
                let n = if k == 0 { [sign, 0.0] } else { [0.0, sign] };
                out.push(Segment::new(point(a), point(b), n, r.top));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_segment_projects_and_faces() {
        let s = Segment::new([0.0, -1.0], [0.0, 1.0], [-1.0, 0.0], 0.4);
        assert_eq!(s.param([-3.0, 0.0]), 0.5);
        assert_eq!(s.at(s.param([-3.0, 5.0])), [0.0, 1.0]);
        assert!(s.faces([-3.0, 0.0]) && !s.faces([3.0, 0.0]));
        assert_eq!(s.length(), 2.0);
    }

    #[test]
    fn touching_parts_hide_each_others_faces_and_a_taller_board_stays_whole() {
        // A box 2 x 2 against a wall 2 x 6 behind it (+x), a board in front of the wall.
        let parts = [
            Rect { min: [0.0, 0.0], max: [2.0, 2.0], top: 0.4 },
            Rect { min: [2.0, -2.0], max: [4.0, 4.0], top: 0.4 },
            Rect { min: [1.95, -1.5], max: [2.05, -0.5], top: 3.0 },
        ];
        let mut segs = Vec::new();
        outline(&parts, &mut segs);
        // The box's back (x = 2) is gone; the wall's front keeps 2..4 and -2..-1.5 and
        // -0.5..0 (the board's face covers -1.5..-0.5).
        assert!(!segs.iter().any(|s| s.a[0] == 2.0 && s.n == [1.0, 0.0]));
        let mut front: Vec<(f64, f64)> =
            segs.iter().filter(|s| s.a[0] == 2.0 && s.n == [-1.0, 0.0]).map(|s| (s.a[1], s.b[1])).collect();
        front.sort_by(|a, b| a.0.total_cmp(&b.0));
        assert_eq!(front, vec![(-2.0, -1.5), (-0.5, 0.0), (2.0, 4.0)]);
        // The board's front and its back (which rises above the wall) are whole.
        assert!(segs.iter().any(|s| s.a == [1.95, -1.5] && s.b == [1.95, -0.5]));
        assert!(segs.iter().any(|s| s.a == [2.05, -1.5] && s.b == [2.05, -0.5]));
    }
}
