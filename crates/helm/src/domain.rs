//! The decision space and objective functions over it.
//!
//! The helm decides a course and a speed. The domain samples courses over a full turn, course
//! `i` being the ENU yaw `i 2 pi / courses` (0 = east, counter-clockwise), and speeds from 0 to
//! `speed_max` in `speeds` steps (MOOS-IvP's marine default is 360 x 21 over 0..4 m/s). An
//! objective function is a dense grid of f32 utilities over it, row-major by course, each in
//! 0..100: on a grid the weighted sum and its argmax are exact, and both vectorise.

use robotx_config::Range;

/// The decision space.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Domain {
    /// Course samples over a full turn (range [`Self::COURSES`]).
    pub courses: usize,
    /// Speed samples from 0 to `speed_max` inclusive (range [`Self::SPEEDS`]).
    pub speeds: usize,
    /// Highest speed, m/s.
    pub speed_max: f64,
}

impl Default for Domain {
    /// 1 degree by 0.2 m/s up to 4 m/s.
    fn default() -> Self {
        Self { courses: 360, speeds: 21, speed_max: 4.0 }
    }
}

impl Domain {
    /// `None` unless the courses are in [`Self::COURSES`], the speeds in [`Self::SPEEDS`] and
    /// `speed_max` positive and finite.
    pub fn checked(self) -> Option<Self> {
        let ok = Self::COURSES.contains(self.courses as f64)
            && Self::SPEEDS.contains(self.speeds as f64)
            && Range::POSITIVE.contains(self.speed_max);
        ok.then_some(self)
    }

    /// Range of [`Self::courses`].
    pub const COURSES: Range = Range::new(8.0, 4096.0);
    /// Range of [`Self::speeds`].
    pub const SPEEDS: Range = Range::new(2.0, 256.0);

    /// Cells of a grid.
    pub fn cells(&self) -> usize {
        self.courses * self.speeds
    }

    /// Course `i`'s ENU yaw, rad, in `[0, 2 pi)`.
    pub fn course(&self, i: usize) -> f64 {
        i as f64 * std::f64::consts::TAU / self.courses as f64
    }

    /// Speed `j`, m/s.
    pub fn speed(&self, j: usize) -> f64 {
        j as f64 * self.speed_max / (self.speeds - 1) as f64
    }

    /// The course sample nearest the yaw `yaw` (any angle; NaN gives 0).
    pub fn nearest_course(&self, yaw: f64) -> usize {
        let k = (yaw.rem_euclid(std::f64::consts::TAU) / std::f64::consts::TAU * self.courses as f64).round();
        if k.is_finite() { (k as usize) % self.courses } else { 0 }
    }

    /// The speed sample nearest `v` (clamped to the domain).
    pub fn nearest_speed(&self, v: f64) -> usize {
        let k = (v / self.speed_max * (self.speeds - 1) as f64).round();
        if k.is_finite() { (k.max(0.0) as usize).min(self.speeds - 1) } else { 0 }
    }

    /// Steps around the circle between two course indices.
    pub fn course_steps(&self, a: usize, b: usize) -> usize {
        let d = a.abs_diff(b) % self.courses;
        d.min(self.courses - d)
    }
}

/// A set of course rows of a grid (up to the domain's largest, 4096), as a bitset: the rows
/// an avoidance function shaped this tick, the others being 100 at every moving speed, so
/// that summing and vetoing skip them (see [`crate::solver::sum_less_sparse_penalties`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rows {
    bits: [u64; 64],
}

impl Default for Rows {
    fn default() -> Self {
        Self { bits: [0; 64] }
    }
}

impl Rows {
    /// No row.
    pub fn clear(&mut self) {
        self.bits = [0; 64];
    }

    /// Rows `0..n`.
    pub fn all(n: usize) -> Self {
        let mut r = Self::default();
        r.insert_below(n);
        r
    }

    /// Every row below `n` added.
    pub fn insert_below(&mut self, n: usize) {
        let n = n.min(64 * 64);
        for w in 0..n / 64 {
            self.bits[w] = u64::MAX;
        }
        if !n.is_multiple_of(64) {
            self.bits[n / 64] |= (1u64 << (n % 64)) - 1;
        }
    }

    /// Row `i` added (ignored beyond the largest domain).
    pub fn insert(&mut self, i: usize) {
        if let Some(w) = self.bits.get_mut(i / 64) {
            *w |= 1 << (i % 64);
        }
    }

    /// Whether row `i` is in.
    pub fn contains(&self, i: usize) -> bool {
        self.bits.get(i / 64).is_some_and(|w| w & (1 << (i % 64)) != 0)
    }

    /// How many rows are in.
    pub fn len(&self) -> usize {
        self.bits.iter().map(|w| w.count_ones() as usize).sum()
    }

    /// Whether no row is in.
    pub fn is_empty(&self) -> bool {
        self.bits.iter().all(|&w| w == 0)
    }

    /// The rows, ascending.
    pub fn iter(&self) -> impl Iterator<Item = usize> + '_ {
        self.bits.iter().enumerate().flat_map(|(k, &w)| {
            let mut w = w;
            std::iter::from_fn(move || {
                (w != 0).then(|| {
                    let b = w.trailing_zeros() as usize;
                    w &= w - 1;
                    64 * k + b
                })
            })
        })
    }
}

/// An objective function (or the sum of several): utilities over a [`Domain`], row-major
/// `[course][speed]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    courses: usize,
    speeds: usize,
    v: Vec<f32>,
}

impl Grid {
    /// A grid of zeros over `domain`.
    pub fn new(domain: &Domain) -> Self {
        Self { courses: domain.courses, speeds: domain.speeds, v: vec![0.0; domain.cells()] }
    }

    /// Courses (rows).
    pub fn courses(&self) -> usize {
        self.courses
    }

    /// Speeds (columns).
    pub fn speeds(&self) -> usize {
        self.speeds
    }

    /// All utilities, row-major `[course][speed]`.
    pub fn values(&self) -> &[f32] {
        &self.v
    }

    /// All utilities, mutable.
    pub fn values_mut(&mut self) -> &mut [f32] {
        &mut self.v
    }

    /// The utilities of course `i` over the speeds.
    pub fn row(&self, i: usize) -> &[f32] {
        &self.v[i * self.speeds..(i + 1) * self.speeds]
    }

    /// The utilities of course `i`, mutable.
    pub fn row_mut(&mut self, i: usize) -> &mut [f32] {
        &mut self.v[i * self.speeds..(i + 1) * self.speeds]
    }

    /// The utility at course `i`, speed `j`.
    pub fn at(&self, i: usize, j: usize) -> f32 {
        self.v[i * self.speeds + j]
    }

    /// Every cell set to `u`.
    pub fn fill(&mut self, u: f32) {
        self.v.fill(u);
    }

    /// The separable function `w_c c(i) + w_s s(j)` from a course profile and a speed profile
    /// (the waypoint's, station keeping's and constant heading's shape).
    pub fn set_separable(&mut self, course: &[f32], speed: &[f32], w_course: f32, w_speed: f32) {
        for (i, &c) in course.iter().enumerate().take(self.courses) {
            for (cell, &s) in self.row_mut(i).iter_mut().zip(speed) {
                *cell = w_course * c + w_speed * s;
            }
        }
    }

    /// Every utility brought into 0..=100, NaN to 0: a behavior's bug cannot outweigh the
    /// others or poison the sum.
    pub fn normalise(&mut self) {
        self.v.iter_mut().for_each(normalise_cell);
    }

    /// [`Self::normalise`] on the rows of `rows` and on speed 0 of every row (an avoidance
    /// function's other cells are 100 already).
    pub fn normalise_rows(&mut self, rows: &Rows) {
        for i in 0..self.courses {
            normalise_cell(&mut self.v[i * self.speeds]);
        }
        let courses = self.courses;
        for i in rows.iter().take_while(|&i| i < courses) {
            self.row_mut(i).iter_mut().for_each(normalise_cell);
        }
    }
}

fn normalise_cell(u: &mut f32) {
    *u = if u.is_nan() { 0.0 } else { u.clamp(0.0, 100.0) };
}

/// The utility of being `off` rad from a peak: 100 within `peak / 2`, then falling linearly to
/// 0 over `base` (a ZAIC-style peak).
pub fn peak_utility(off: f64, peak: f64, base: f64) -> f32 {
    let d = off.abs() - 0.5 * peak;
    if d <= 0.0 {
        100.0
    } else if base <= 0.0 {
        0.0
    } else {
        (100.0 * (1.0 - d / base)).max(0.0) as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn courses_and_speeds_map_both_ways() {
        let d = Domain::default();
        assert_eq!(d.cells(), 7560);
        assert!((d.course(90) - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert_eq!(d.nearest_course(-std::f64::consts::FRAC_PI_2), 270);
        assert_eq!(d.nearest_course(std::f64::consts::TAU - 1e-9), 0);
        assert_eq!(d.nearest_course(f64::NAN), 0);
        assert!((d.speed(20) - 4.0).abs() < 1e-12);
        assert_eq!(d.nearest_speed(1.5), 8);
        assert_eq!(d.nearest_speed(-3.0), 0);
        assert_eq!(d.nearest_speed(9.0), 20);
        assert_eq!(d.course_steps(359, 2), 3);
        assert!(Domain { courses: 4, ..d }.checked().is_none());
        assert!(Domain { speed_max: f64::NAN, ..d }.checked().is_none());
        let mut g = Grid::new(&d);
        g.values_mut()[3] = f32::NAN;
        g.values_mut()[4] = 250.0;
        g.normalise();
        assert_eq!((g.values()[3], g.values()[4]), (0.0, 100.0));
        assert_eq!(peak_utility(0.04, 0.1, 1.0), 100.0);
        assert!((peak_utility(0.55, 0.1, 1.0) - 50.0).abs() < 1e-4);
        assert_eq!(peak_utility(3.0, 0.1, 1.0), 0.0);
    }
}
