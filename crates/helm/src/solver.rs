//! The solver: the exact argmax over the grid of the weighted sum of the objective functions
//! (the paper's eq. 12), `x* = argmax_x sum_i w_i f_i(x)`.
//!
//! Ties (cells whose sums are equal, as where every function is flat) go to the course nearest
//! the current heading, then to the lower speed: the helm does not turn, or speed up, for
//! nothing.

use crate::domain::{Domain, Grid, Rows};

/// The chosen cell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Choice {
    /// Course index.
    pub course: usize,
    /// Speed index.
    pub speed: usize,
    /// The weighted sum there.
    pub utility: f32,
}

/// Sums `parts` (weight, function) into `combined` and returns its argmax, ties broken
/// towards `heading` (ENU yaw). With no parts the sum is zero everywhere and the choice is the
/// current heading at speed 0.
pub fn solve<'a>(
    domain: &Domain,
    parts: impl IntoIterator<Item = (f32, &'a Grid)>,
    combined: &mut Grid,
    heading: f64,
) -> Choice {
    sum(parts, combined);
    argmax(domain, combined, heading)
}

/// `combined = sum_i w_i f_i`.
pub fn sum<'a>(parts: impl IntoIterator<Item = (f32, &'a Grid)>, combined: &mut Grid) {
    combined.fill(0.0);
    for (w, f) in parts {
        for (c, &u) in combined.values_mut().iter_mut().zip(f.values()) {
            *c += w * u;
        }
    }
}

/// `combined = sum_i w_i f_i - (max_k p_k + share * (sum_k p_k - max_k p_k))`, with
/// `p_k = w_k (100 - a_k)` the penalty each of `penalties` (weight and function) brings: the
/// terms `parts`, less the worst penalty and `share` of the others, so that with a small share
/// many mild penalties do not add up. `share = 1` is the plain sum (less a constant).
pub fn sum_less_penalties<'a>(
    parts: impl IntoIterator<Item = (f32, &'a Grid)>,
    penalties: impl Iterator<Item = (f32, &'a Grid)> + Clone,
    share: f32,
    combined: &mut Grid,
) {
    let all = Rows::all(combined.courses());
    sum_less_sparse_penalties(parts, penalties.map(|(w, f)| (w, f, &all)), share, combined);
}

/// [`sum_less_penalties`] where each penalty's function is 100 at every moving speed
/// (`j >= 1`) outside its `Rows`: there its penalty is 0, and `max(c, 0) = c` and
/// `c - 0 = c` exactly, so those cells are skipped with the same result to the bit. An
/// avoidance function shapes the few courses that pass near its obstacle; summing fifty of
/// them whole was most of the helm's tick.
pub fn sum_less_sparse_penalties<'a, 'r>(
    parts: impl IntoIterator<Item = (f32, &'a Grid)>,
    penalties: impl IntoIterator<Item = (f32, &'a Grid, &'r Rows)> + Clone,
    share: f32,
    combined: &mut Grid,
) {
    /// `op(cell, utility)` on speed 0 of every row and on the moving cells of `rows`.
    fn each(combined: &mut Grid, f: &Grid, rows: &Rows, op: impl Fn(&mut f32, f32)) {
        let (courses, speeds) = (combined.courses(), combined.speeds());
        let (c, u) = (combined.values_mut(), f.values());
        for i in 0..courses {
            op(&mut c[i * speeds], u[i * speeds]);
        }
        for i in rows.iter().take_while(|&i| i < courses) {
            let cells = i * speeds + 1..(i + 1) * speeds;
            for (c, &u) in c[cells.clone()].iter_mut().zip(&u[cells]) {
                op(c, u);
            }
        }
    }
    let share = share.clamp(0.0, 1.0);
    combined.fill(0.0);
    for (w, f, rows) in penalties.clone() {
        each(combined, f, rows, |c, u| *c = c.max(w * (100.0 - u)));
    }
    for c in combined.values_mut() {
        *c *= share - 1.0;
    }
    if share > 0.0 {
        for (w, f, rows) in penalties {
            each(combined, f, rows, |c, u| *c -= share * w * (100.0 - u));
        }
    }
    for (w, f) in parts {
        for (c, &u) in combined.values_mut().iter_mut().zip(f.values()) {
            *c += w * u;
        }
    }
}

/// The best cell of `combined`, ties broken towards `heading`, then the lower speed.
pub fn argmax(domain: &Domain, combined: &Grid, heading: f64) -> Choice {
    let best = combined.values().iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let here = domain.nearest_course(heading);
    let mut choice = Choice { course: here, speed: 0, utility: best };
    let mut key = (usize::MAX, usize::MAX);
    for i in 0..domain.courses {
        let row = combined.row(i);
        if !row.contains(&best) {
            continue;
        }
        let steps = domain.course_steps(i, here);
        if steps > key.0 {
            continue;
        }
        if let Some(j) = row.iter().position(|&u| u == best)
            && (steps, j) < key
        {
            key = (steps, j);
            choice = Choice { course: i, speed: j, utility: best };
        }
    }
    choice
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_argmax_of_the_weighted_sum_with_ties_to_the_heading() {
        let d = Domain { courses: 36, speeds: 5, speed_max: 2.0 };
        let (mut a, mut b, mut sum) = (Grid::new(&d), Grid::new(&d), Grid::new(&d));
        // a prefers course 9 (north) at speed 3, b course 18 at speed 1; b weighs more.
        for i in 0..36 {
            for j in 0..5 {
                a.row_mut(i)[j] = 100.0 - (d.course_steps(i, 9) * 5 + j.abs_diff(3) * 10) as f32;
                b.row_mut(i)[j] = 100.0 - (d.course_steps(i, 18) * 5 + j.abs_diff(1) * 10) as f32;
            }
        }
        a.normalise();
        b.normalise();
        let c = solve(&d, [(1.0, &a), (2.0, &b)], &mut sum, 0.0);
        assert_eq!((c.course, c.speed), (18, 1));
        // Brute force agrees.
        let mut best = (f32::MIN, 0, 0);
        for i in 0..36 {
            for j in 0..5 {
                let u = a.at(i, j) + 2.0 * b.at(i, j);
                if u > best.0 {
                    best = (u, i, j);
                }
            }
        }
        assert_eq!((best.1, best.2, best.0), (c.course, c.speed, c.utility));
        // All flat: the current heading, speed 0.
        let flat = Grid::new(&d);
        let c = solve(&d, [(1.0, &flat)], &mut sum, 1.75);
        assert_eq!((c.course, c.speed), (d.nearest_course(1.75), 0));
        // Two equal peaks: the one nearer the heading.
        let mut two = Grid::new(&d);
        two.row_mut(5)[2] = 50.0;
        two.row_mut(30)[2] = 50.0;
        assert_eq!(solve(&d, [(1.0, &two)], &mut sum, d.course(28)).course, 30);
        assert_eq!(solve(&d, [(1.0, &two)], &mut sum, d.course(8)).course, 5);
    }

    #[test]
    fn sparse_penalties_sum_to_the_same_bits_as_whole_ones() {
        let d = Domain::default();
        let mut seed = 11u64;
        let mut uniform = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 40) as f32 / (1u64 << 24) as f32
        };
        let mut goal = Grid::new(&d);
        goal.values_mut().iter_mut().for_each(|u| *u = 100.0 * uniform());
        // Thirty functions, each shaping a band of courses and 100 elsewhere but at speed 0.
        let mut grids = Vec::new();
        for k in 0..30 {
            let (mut g, mut rows) = (Grid::new(&d), Rows::default());
            let (from, width) = ((uniform() * 360.0) as usize, 1 + (uniform() * 40.0) as usize);
            for i in 0..d.courses {
                let row = g.row_mut(i);
                row.fill(100.0);
                row[0] = 100.0 * uniform();
                if (i + 360 - from) % 360 < width {
                    rows.insert(i);
                    row[1..].iter_mut().for_each(|u| *u = if k % 7 == 0 { 100.0 } else { 100.0 * uniform() });
                }
            }
            grids.push((0.5 + 59.5 * uniform(), g, rows));
        }
        for share in [0.0, 0.5, 1.0] {
            let (mut whole, mut sparse) = (Grid::new(&d), Grid::new(&d));
            sum_less_penalties([(1.0, &goal)], grids.iter().map(|(w, g, _)| (*w, g)), share, &mut whole);
            sum_less_sparse_penalties([(1.0, &goal)], grids.iter().map(|(w, g, r)| (*w, g, r)), share, &mut sparse);
            let bits = |g: &Grid| g.values().iter().map(|u| u.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&whole), bits(&sparse), "share {share}");
        }
    }

    #[test]
    fn rows_insert_iterate_and_fill() {
        let mut r = Rows::default();
        assert!(r.is_empty());
        for i in [0, 63, 64, 359, 4095, 4096] {
            r.insert(i);
        }
        assert_eq!(r.iter().collect::<Vec<_>>(), vec![0, 63, 64, 359, 4095]);
        assert!(r.contains(359) && !r.contains(358) && !r.contains(4096));
        assert_eq!(Rows::all(360).len(), 360);
        assert_eq!(Rows::all(360).iter().last(), Some(359));
        r.clear();
        r.insert_below(65);
        assert_eq!((r.len(), r.contains(64), r.contains(65)), (65, true, false));
    }

    #[test]
    fn many_mild_threats_do_not_outweigh_the_goal_when_only_the_worst_counts() {
        let d = Domain { courses: 4, speeds: 2, speed_max: 2.0 };
        // The goal wants course 0; ten buoys each dislike course 0 mildly (90), one buoy
        // dislikes course 1 badly (20); course 2 is clear of all and far from the goal.
        let mut goal = Grid::new(&d);
        for (i, u) in [100.0, 90.0, 40.0, 0.0].into_iter().enumerate() {
            goal.row_mut(i).fill(u);
        }
        let mut mild = Grid::new(&d);
        let mut bad = Grid::new(&d);
        for i in 0..4 {
            mild.row_mut(i).fill(if i == 0 { 90.0 } else { 100.0 });
            bad.row_mut(i).fill(if i == 1 { 20.0 } else { 100.0 });
        }
        let avoids: Vec<(f32, &Grid)> = std::iter::repeat_n((0.6, &mild), 10).chain([(0.6, &bad)]).collect();
        let (mut summed, mut worst) = (Grid::new(&d), Grid::new(&d));
        sum(std::iter::once((1.0, &goal)).chain(avoids.iter().copied()), &mut summed);
        sum_less_penalties([(1.0, &goal)], avoids.iter().copied(), 0.0, &mut worst);
        // Summed, the ten mild ones cost course 0 sixty, more than the 48 the bad buoy costs
        // course 1: the course closest to a buoy wins.
        let best = |g: &Grid| (0..4).max_by(|&a, &b| g.at(a, 1).total_cmp(&g.at(b, 1))).unwrap_or(0);
        assert_eq!(best(&summed), 1);
        // Worst only: course 0 costs 6, course 1 costs 48; the goal's course wins.
        assert_eq!(best(&worst), 0);
        for (i, want) in [(0, 100.0 - 6.0), (1, 90.0 - 48.0), (2, 40.0)] {
            assert!((worst.at(i, 0) - want).abs() < 1e-3, "course {i}: {} not {want}", worst.at(i, 0));
        }
        // Half the others (the default): course 0 costs 6 + 0.5 * 54 = 33, still less than 48.
        let mut half = Grid::new(&d);
        sum_less_penalties([(1.0, &goal)], avoids.iter().copied(), 0.5, &mut half);
        assert_eq!(best(&half), 0);
        for (i, want) in [(0, 100.0 - 33.0), (1, 90.0 - 48.0), (2, 40.0)] {
            assert!((half.at(i, 0) - want).abs() < 1e-3, "course {i}: {} not {want}", half.at(i, 0));
        }
        // Share 1 is the sum less a constant, the avoidance weights times 100.
        let mut one = Grid::new(&d);
        sum_less_penalties([(1.0, &goal)], avoids.iter().copied(), 1.0, &mut one);
        for (&a, &b) in one.values().iter().zip(summed.values()) {
            assert!((a - (b - 11.0 * 0.6 * 100.0)).abs() < 1e-3, "{a} against {b}");
        }
    }
}
