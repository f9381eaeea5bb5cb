//! The least-squares cross-check: a Gauss-Newton maximum-likelihood fix from bearings.
//!
//! 1. **Pseudo-linear**: bearing `i` is the line `n_i . p = n_i . o_i`,
//!    `n_i = (sin theta_i, -cos theta_i)`; minimising the squared orthogonal distances
//!    `sum w_i (n_i . (p - o_i))^2` solves `(sum w_i n_i n_i^T) p = sum w_i n_i (n_i . o_i)`,
//!    first with `w_i = 1`.
//! 2. **Stansfield**: again with `w_i = 1 / (sigma_i^2 r_i^2)`, `r_i = |p - o_i|` at step 1's
//!    fix (at least 1 m): a bearing error `sigma` moves the line by `sigma r` at range `r`.
//! 3. **Gauss-Newton** on the wrapped residuals `e_i = wrap(theta_i - atan2(d_y, d_x))`,
//!    `d = p - o_i`, weighted by `1 / sigma_i^2`: with `J_i = (-d_y, d_x) / r_i^2` (the
//!    bearing's gradient), `H = sum J_i J_i^T / sigma_i^2` and `g = sum J_i e_i / sigma_i^2`, the
//!    step is `p <- p + H^-1 g`, halved while it raises `sum e_i^2 / sigma_i^2`.
//!
//! The covariance is `H^-1` at the fix (the Cramer-Rao form for Gaussian bearing noise). With
//! fewer than two bearings, or all of them (nearly) parallel, there is no fix, and it says so.
//! Without an outlier model a single ghost bearing can pull the fix far off: it is a
//! cross-check, not the estimator.

use super::BearingObs;
use robotx_msgs::wrap_pi;

/// Gauss-Newton iterations at most.
const MAX_ITERATIONS: u32 = 10;
/// Steps shorter than this end the iteration, m.
const STEP_TOL_M: f64 = 1e-6;
/// The normal matrix is singular when `det <= SINGULAR * trace^2` (condition number ~1e12).
const SINGULAR: f64 = 1e-12;

/// A least-squares fix.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LsEstimate {
    /// ENU m.
    pub position: [f64; 2],
    /// `H^-1`, `[xx, xy, yy]`, m^2.
    pub covariance: [f64; 3],
    /// Gauss-Newton iterations run.
    pub iterations: u32,
}

/// Why there is no fix.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum LsError {
    /// Fewer than two bearings.
    #[error("least squares: {0} bearings, at least 2 needed")]
    TooFew(usize),
    /// Bearing `0` has a non-finite observer, azimuth or sigma.
    #[error("least squares: bearing {0} is not finite")]
    NonFinite(usize),
    /// All bearings (nearly) parallel: the lines do not cross at one point.
    #[error("least squares: bearings parallel, no intersection")]
    Parallel,
}

/// Solves the symmetric `[[a, b], [b, c]] p = r`, `None` when singular.
fn solve2(m: [f64; 3], r: [f64; 2]) -> Option<[f64; 2]> {
    let [a, b, c] = m;
    let det = a * c - b * b;
    let tr = a + c;
    if det.is_nan() || det <= SINGULAR * tr * tr {
        return None;
    }
    Some([(c * r[0] - b * r[1]) / det, (a * r[1] - b * r[0]) / det])
}

/// The inverse of the symmetric `[[a, b], [b, c]]` as `[xx, xy, yy]`, `None` when singular.
fn invert2(m: [f64; 3]) -> Option<[f64; 3]> {
    let [a, b, c] = m;
    let det = a * c - b * b;
    let tr = a + c;
    if det.is_nan() || det <= SINGULAR * tr * tr {
        return None;
    }
    Some([c / det, -b / det, a / det])
}

fn check(obs: &[BearingObs]) -> Result<(), LsError> {
    if let Some(i) = obs.iter().position(|o| {
        !(o.observer[0].is_finite() && o.observer[1].is_finite() && o.azimuth.is_finite() && o.sigma.is_finite())
    }) {
        return Err(LsError::NonFinite(i));
    }
    if obs.len() < 2 {
        return Err(LsError::TooFew(obs.len()));
    }
    Ok(())
}

/// Step 1 with weights `weight(i)`: the point nearest all lines.
fn lines_fix(obs: &[BearingObs], weight: impl Fn(usize) -> f64) -> Result<[f64; 2], LsError> {
    let (mut m, mut r) = ([0.0; 3], [0.0; 2]);
    for (i, o) in obs.iter().enumerate() {
        let (s, c) = o.azimuth.sin_cos();
        let (nx, ny) = (s, -c);
        let w = weight(i);
        let d = nx * o.observer[0] + ny * o.observer[1];
        m[0] += w * nx * nx;
        m[1] += w * nx * ny;
        m[2] += w * ny * ny;
        r[0] += w * nx * d;
        r[1] += w * ny * d;
    }
    solve2(m, r).ok_or(LsError::Parallel)
}

/// The pseudo-linear fix (step 1).
pub fn pseudo_linear(obs: &[BearingObs]) -> Result<[f64; 2], LsError> {
    check(obs)?;
    lines_fix(obs, |_| 1.0)
}

/// The Stansfield fix (steps 1 and 2); sigmas floored at `sigma_floor_rad`.
pub fn stansfield(obs: &[BearingObs], sigma_floor_rad: f64) -> Result<[f64; 2], LsError> {
    let p = pseudo_linear(obs)?;
    lines_fix(obs, |i| {
        let o = &obs[i];
        let (dx, dy) = (p[0] - o.observer[0], p[1] - o.observer[1]);
        let s = o.sigma.max(sigma_floor_rad);
        1.0 / (s * s * (dx * dx + dy * dy).max(1.0))
    })
}

/// `(H, g, cost)` of step 3 at `p`.
fn normal_equations(obs: &[BearingObs], sigma_floor_rad: f64, p: [f64; 2]) -> ([f64; 3], [f64; 2], f64) {
    let (mut h, mut g, mut cost) = ([0.0; 3], [0.0; 2], 0.0);
    for o in obs {
        let (dx, dy) = (p[0] - o.observer[0], p[1] - o.observer[1]);
        let r2 = (dx * dx + dy * dy).max(1e-9);
        let e = wrap_pi(o.azimuth - dy.atan2(dx));
        let s = o.sigma.max(sigma_floor_rad);
        let iv = 1.0 / (s * s);
        let (jx, jy) = (-dy / r2, dx / r2);
        h[0] += iv * jx * jx;
        h[1] += iv * jx * jy;
        h[2] += iv * jy * jy;
        g[0] += iv * jx * e;
        g[1] += iv * jy * e;
        cost += iv * e * e;
    }
    (h, g, cost)
}

/// The maximum-likelihood fix (steps 1-3) and its covariance; sigmas floored at
/// `sigma_floor_rad` (> 0).
pub fn gauss_newton(obs: &[BearingObs], sigma_floor_rad: f64) -> Result<LsEstimate, LsError> {
    let floor = if sigma_floor_rad > 0.0 { sigma_floor_rad } else { f64::MIN_POSITIVE };
    let mut p = stansfield(obs, floor)?;
    let (mut h, mut g, mut cost) = normal_equations(obs, floor, p);
    let mut iterations = 0;
    while iterations < MAX_ITERATIONS {
        iterations += 1;
        let Some(step) = solve2(h, g) else { break };
        let mut scale = 1.0;
        let mut moved = false;
        for _ in 0..8 {
            let q = [p[0] + scale * step[0], p[1] + scale * step[1]];
            let (hq, gq, cq) = normal_equations(obs, floor, q);
            if cq <= cost {
                (p, h, g, cost, moved) = (q, hq, gq, cq, true);
                break;
            }
            scale *= 0.5;
        }
        if !moved || scale * step[0].hypot(step[1]) < STEP_TOL_M {
            break;
        }
    }
    let covariance = invert2(h).ok_or(LsError::Parallel)?;
    if !(p[0].is_finite() && p[1].is_finite()) {
        return Err(LsError::Parallel);
    }
    Ok(LsEstimate { position: p, covariance, iterations })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn toward(observer: [f64; 2], target: [f64; 2], sigma: f64) -> BearingObs {
        BearingObs { observer, azimuth: (target[1] - observer[1]).atan2(target[0] - observer[0]), sigma }
    }

    #[test]
    fn exact_bearings_give_the_target() {
        let t = [3.0, -4.0];
        let obs: Vec<BearingObs> =
            [[-20.0, -35.0], [0.0, -35.0], [20.0, -35.0], [30.0, 0.0]].iter().map(|&o| toward(o, t, 0.01)).collect();
        for p in
            [pseudo_linear(&obs).unwrap(), stansfield(&obs, 1e-3).unwrap(), gauss_newton(&obs, 1e-3).unwrap().position]
        {
            assert!((p[0] - t[0]).abs() < 1e-9 && (p[1] - t[1]).abs() < 1e-9, "{p:?}");
        }
    }

    #[test]
    fn covariance_is_the_inverse_fisher_information() {
        // Two perpendicular bearings at 10 m and 20 m, sigma 0.01: variances (0.01 r)^2 across each.
        let t = [0.0, 0.0];
        let obs = [toward([-10.0, 0.0], t, 0.01), toward([0.0, -20.0], t, 0.01)];
        let e = gauss_newton(&obs, 1e-3).unwrap();
        assert!((e.covariance[0] - 0.04).abs() < 1e-9, "{e:?}");
        assert!((e.covariance[2] - 0.01).abs() < 1e-9, "{e:?}");
        assert!(e.covariance[1].abs() < 1e-9);
    }

    #[test]
    fn degenerate_geometry_is_an_error() {
        let t = [0.0, 10.0];
        assert_eq!(gauss_newton(&[], 1e-3), Err(LsError::TooFew(0)));
        assert_eq!(gauss_newton(&[toward([0.0, 0.0], t, 0.01)], 1e-3), Err(LsError::TooFew(1)));
        // Both on the same line through the target.
        let par = [toward([0.0, 0.0], t, 0.01), toward([0.0, -5.0], t, 0.01)];
        assert_eq!(gauss_newton(&par, 1e-3), Err(LsError::Parallel));
        let nan = [toward([0.0, 0.0], t, 0.01), BearingObs { azimuth: f64::NAN, ..toward([5.0, 0.0], t, 0.01) }];
        assert_eq!(gauss_newton(&nan, 1e-3), Err(LsError::NonFinite(1)));
    }
}
