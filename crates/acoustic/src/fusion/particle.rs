//! The paper's particle filter (section 4.2, eqs. 9-11) over the pinger's ENU position.
//!
//! - **First bearing**: particles along the part of its ray inside the boundary, as in the
//!   paper's Fig. 8, spread sideways by the bearing's sigma. The proposal is a defensive mixture
//!   `q(p) = s / A + (1 - s) g(p)`: a share `s` uniform over the boundary (area `A`), the rest
//!   on lines near the ray. Angular likelihood: the ray turned by `e ~ N(0, sigma)`, range drawn
//!   with density `r / M(e)` over that ray's pieces inside (`M = sum (t1^2 - t0^2) / 2`), so
//!   `g(p) = N(e; 0, sigma) / M(e)`. Distance likelihood: the parallel ray `l ~ N(0, sigma_m)`
//!   to the side, range uniform over its pieces of length `L(l)`, `g(p) = N(l; 0, sigma_m) /
//!   L(l)`. (Offsets whose line misses the boundary are redrawn; `g` is divided by the share
//!   that hit.) Each particle starts with weight `w = L(p) / q(p)`, so the cloud is the
//!   posterior after one bearing under a uniform prior on the boundary, wedge edges included,
//!   and an outlier first bearing still leaves particles everywhere.
//! - **Later bearings** (eq. 9 with the transition prior as importance function, so eq. 10):
//!   `w_i <- w_i L(p_i) / sum_j w_j L(p_j)`, with `L` the chosen [`Likelihood`] and the
//!   observation's own sigma, floored. If every `w_i L(p_i)` is zero the bearing is refused and
//!   the cloud kept.
//! - **Degeneracy** (eq. 11): `N_eff = 1 / sum w_i^2`. Below `resample_share N`, systematic
//!   resampling ([`super::resample`]) and roughening by `roughening_m` (Irwin-Hall jitter; a
//!   particle that would leave the boundary keeps its place), weights reset to `1 / N`.
//! - **Estimate**: the weighted mean `mu = sum w_i p_i` and covariance
//!   `sum w_i (p_i - mu)(p_i - mu)^T`; converged when the 95 % ellipse ([`super::ellipse`]) is
//!   small enough after two or more bearings.
//!
//! Particles are structure-of-arrays `f64`; every buffer is allocated in [`ParticleFilter::new`],
//! so updates do not allocate. The angular residual comes from cross and dot products through
//! [`super::angle::fast_atan2`], so the loop has no branch and no libm `atan2`.

use super::angle::fast_atan2;
use super::boundary::Boundary;
use super::ellipse::semi_major_95;
use super::fast_exp::exp_neg;
use super::params::{FusionParams, Likelihood};
use super::resample::systematic;
use super::rng::Rng;
use super::{BearingObs, FusionError};
use std::f64::consts::TAU;

/// `1 / sqrt(2 pi)`.
const INV_SQRT_TAU: f64 = 0.398_942_280_401_432_7;
/// Normalised weights under this are set to zero (they could only turn subnormal).
const WEIGHT_FLOOR: f64 = 1e-280;
/// Offsets drawn for a first-bearing particle before it is put on the ray itself.
const SPREAD_TRIES: usize = 16;
/// Draws in the bounding box for a uniform particle before it is put on the ray instead.
const UNIFORM_TRIES: usize = 64;

/// Why a bearing was not fused. The filter counts these ([`ParticleFilter::rejected`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum Rejection {
    /// The observer, azimuth or sigma is NaN or infinite.
    #[error("bearing refused: non-finite observer, azimuth or sigma")]
    NonFinite,
    /// The first bearing's ray does not cross the boundary, so it cannot start the cloud.
    #[error("bearing refused: the first bearing's ray misses the boundary")]
    MissesBoundary,
    /// Every particle's weight times likelihood is zero (possible with the distance
    /// likelihood, which has no outlier component): the cloud is kept as it was.
    #[error("bearing refused: zero likelihood at every particle, cloud kept")]
    ZeroLikelihood,
}

/// What one fused bearing did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UpdateReport {
    /// `N_eff` after the reweighting, before any resampling (eq. 11).
    pub n_eff: f64,
    /// This bearing started the cloud.
    pub initialised: bool,
    /// The cloud was resampled.
    pub resampled: bool,
}

/// The fused pinger position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PfEstimate {
    /// Weighted mean of the particles, ENU m.
    pub position: [f64; 2],
    /// Weighted covariance `[xx, xy, yy]`, m^2.
    pub covariance: [f64; 3],
    /// Effective particle count now (eq. 11; `N` just after a resampling).
    pub n_eff: f64,
    /// Bearings fused.
    pub bearings: u32,
    /// Semi-major axis of the 95 % ellipse, m.
    pub semi_major_95_m: f64,
    /// Two or more bearings and `semi_major_95_m <= converged_semi_major_m`.
    pub converged: bool,
}

/// The particle filter; see the module documentation.
#[derive(Clone, Debug)]
pub struct ParticleFilter {
    params: FusionParams,
    boundary: Boundary,
    rng: Rng,
    x: Vec<f64>,
    y: Vec<f64>,
    w: Vec<f64>,
    next_x: Vec<f64>,
    next_y: Vec<f64>,
    scratch: Vec<f64>,
    parents: Vec<u32>,
    ts: Vec<f64>,
    pieces: Vec<[f64; 2]>,
    initialised: bool,
    n_eff: f64,
    bearings: u32,
    rejected: u32,
    resamples: u32,
}

impl ParticleFilter {
    /// A filter with `params` over the boundary polygon `boundary` (ENU m).
    pub fn new(params: FusionParams, boundary: &[[f64; 2]]) -> Result<Self, FusionError> {
        params.validate()?;
        let boundary = Boundary::new(boundary)?;
        let n = params.particles;
        let edges = boundary.len() + 1;
        Ok(Self {
            rng: Rng::new(params.seed),
            x: vec![0.0; n],
            y: vec![0.0; n],
            w: vec![1.0 / n as f64; n],
            next_x: vec![0.0; n],
            next_y: vec![0.0; n],
            scratch: vec![0.0; n],
            parents: vec![0; n],
            ts: Vec::with_capacity(edges),
            pieces: Vec::with_capacity(edges),
            initialised: false,
            n_eff: n as f64,
            bearings: 0,
            rejected: 0,
            resamples: 0,
            params,
            boundary,
        })
    }

    /// Forgets every bearing (a new pinger); the generator runs on.
    pub fn reset(&mut self) {
        self.initialised = false;
        self.n_eff = self.params.particles as f64;
        self.w.fill(1.0 / self.params.particles as f64);
        self.bearings = 0;
        self.rejected = 0;
        self.resamples = 0;
    }

    /// The parameters.
    pub fn params(&self) -> &FusionParams {
        &self.params
    }

    /// The boundary.
    pub fn boundary(&self) -> &Boundary {
        &self.boundary
    }

    /// Bearings fused since construction or [`Self::reset`].
    pub fn bearings(&self) -> u32 {
        self.bearings
    }

    /// Bearings refused since construction or [`Self::reset`].
    pub fn rejected(&self) -> u32 {
        self.rejected
    }

    /// Resamplings since construction or [`Self::reset`].
    pub fn resamples(&self) -> u32 {
        self.resamples
    }

    /// The particles' east and north coordinates and weights (meaningless before a bearing).
    pub fn particles(&self) -> (&[f64], &[f64], &[f64]) {
        (&self.x, &self.y, &self.w)
    }

    /// Fuses one bearing. A refused one changes nothing but the refusal count.
    pub fn update(&mut self, obs: &BearingObs) -> Result<UpdateReport, Rejection> {
        let finite = obs.observer[0].is_finite()
            && obs.observer[1].is_finite()
            && obs.azimuth.is_finite()
            && obs.sigma.is_finite();
        let done = if !finite {
            Err(Rejection::NonFinite)
        } else {
            let sigma = obs.sigma.max(self.params.sigma_floor_rad);
            let (s, c) = obs.azimuth.sin_cos();
            let k = Kernel { o: obs.observer, u: [c, s], sigma };
            if self.initialised { self.reweight(&k) } else { self.initialise(&k) }
        };
        let initialised = !self.initialised;
        match done {
            Err(e) => {
                self.rejected += 1;
                Err(e)
            }
            Ok(n_eff) => {
                self.initialised = true;
                self.bearings += 1;
                self.n_eff = n_eff;
                let resampled = n_eff < self.params.resample_share * self.params.particles as f64;
                if resampled {
                    self.resample();
                }
                Ok(UpdateReport { n_eff, initialised, resampled })
            }
        }
    }

    /// The estimate, or `None` before the first fused bearing.
    pub fn estimate(&self) -> Option<PfEstimate> {
        if !self.initialised {
            return None;
        }
        let (mut mx, mut my) = (0.0, 0.0);
        for ((x, y), w) in self.x.iter().zip(&self.y).zip(&self.w) {
            mx += w * x;
            my += w * y;
        }
        let (mut xx, mut xy, mut yy) = (0.0, 0.0, 0.0);
        for ((x, y), w) in self.x.iter().zip(&self.y).zip(&self.w) {
            let (dx, dy) = (x - mx, y - my);
            xx += w * dx * dx;
            xy += w * dx * dy;
            yy += w * dy * dy;
        }
        let covariance = [xx, xy, yy];
        let semi_major_95_m = semi_major_95(covariance);
        Some(PfEstimate {
            position: [mx, my],
            covariance,
            n_eff: self.n_eff,
            bearings: self.bearings,
            semi_major_95_m,
            converged: self.bearings >= 2 && semi_major_95_m <= self.params.converged_semi_major_m,
        })
    }

    /// Likelihood of every particle into `scratch`, times its weight; returns the sum.
    fn weighted_likelihoods(&mut self, k: &Kernel) -> f64 {
        let eps = self.params.outlier_share;
        // No reduction in these loops, so they vectorise; the sum is taken after.
        match self.params.likelihood {
            Likelihood::Angular => {
                let a = k.angular(eps);
                for (((l, x), y), w) in self.scratch.iter_mut().zip(&self.x).zip(&self.y).zip(&self.w) {
                    *l = w * a.eval(k, *x, *y);
                }
            }
            Likelihood::Distance { sigma_m } => {
                let d = k.distance(sigma_m);
                for (((l, x), y), w) in self.scratch.iter_mut().zip(&self.x).zip(&self.y).zip(&self.w) {
                    *l = w * d.eval(k, *x, *y);
                }
            }
        }
        sum(&self.scratch)
    }

    /// Normalises `scratch` (summing to `sum`) into the weights; returns `N_eff`.
    fn normalise(&mut self, total: f64) -> Result<f64, Rejection> {
        if !(total > 0.0 && total.is_finite()) {
            return Err(Rejection::ZeroLikelihood);
        }
        let inv = 1.0 / total;
        for (w, l) in self.w.iter_mut().zip(&self.scratch) {
            let v = l * inv;
            *w = if v < WEIGHT_FLOOR { 0.0 } else { v };
        }
        Ok(1.0 / sum_squares(&self.w))
    }

    fn reweight(&mut self, k: &Kernel) -> Result<f64, Rejection> {
        let sum = self.weighted_likelihoods(k);
        self.normalise(sum)
    }

    /// Draws the first cloud from the defensive mixture (module documentation) and weights it.
    fn initialise(&mut self, k: &Kernel) -> Result<f64, Rejection> {
        let angular = matches!(self.params.likelihood, Likelihood::Angular);
        if self.line_mass(k, angular, 0.0) <= 0.0 {
            return Err(Rejection::MissesBoundary);
        }
        let n = self.params.particles;
        let share = self.params.init_uniform_share;
        let n_uniform = (share * n as f64).round() as usize;
        let (lo, hi) = self.boundary.bounds();
        let lateral = match self.params.likelihood {
            Likelihood::Angular => k.sigma,
            Likelihood::Distance { sigma_m } => sigma_m,
        };
        let (mut draws, mut hits) = (0u64, 0u64);
        for i in 0..n {
            let mut p = None;
            if i < n_uniform {
                for _ in 0..UNIFORM_TRIES {
                    let (x, y) = (self.rng.uniform_in(lo[0], hi[0]), self.rng.uniform_in(lo[1], hi[1]));
                    if self.boundary.contains(x, y) {
                        p = Some((x, y));
                        break;
                    }
                }
            }
            if p.is_none() {
                for _ in 0..SPREAD_TRIES {
                    draws += 1;
                    let off = lateral * self.rng.normal();
                    let mass = self.line_mass(k, angular, off);
                    if mass > 0.0 {
                        hits += 1;
                        p = Some(self.line_point(k, angular, off, mass));
                        break;
                    }
                }
            }
            let (x, y) = match p {
                Some(p) => p,
                None => {
                    let mass = self.line_mass(k, angular, 0.0);
                    self.line_point(k, angular, 0.0, mass)
                }
            };
            self.x[i] = x;
            self.y[i] = y;
        }
        // Weights L(p) / q(p), q(p) = s / A + (1 - s) g(p), g(p) = N(off; 0, lateral) /
        // (M(off) P(hit)), where off is the particle's own offset, M(off) the mass of its line
        // and P(hit) the share of offsets whose line met the boundary.
        let p_hit = if draws > 0 { hits as f64 / draws as f64 } else { 1.0 };
        let inv_area = 1.0 / self.boundary.area();
        let eps = self.params.outlier_share;
        let half_inv_var = 0.5 / (lateral * lateral);
        let a = k.angular(eps);
        let d = k.distance(lateral);
        for i in 0..n {
            let (x, y) = (self.x[i], self.y[i]);
            let (dx, dy) = (x - k.o[0], y - k.o[1]);
            let off = if angular {
                fast_atan2(k.u[0] * dy - k.u[1] * dx, k.u[0] * dx + k.u[1] * dy)
            } else {
                k.u[0] * dy - k.u[1] * dx
            };
            let mass = self.line_mass(k, angular, off);
            let gauss = exp_neg(off * off * half_inv_var);
            let g = if mass > 0.0 { INV_SQRT_TAU / lateral * gauss / (mass * p_hit) } else { 0.0 };
            let q = share * inv_area + (1.0 - share) * g;
            let l = if angular { a.norm * gauss + a.floor } else { d.eval(k, x, y) };
            self.scratch[i] = if q > 0.0 { l / q } else { 0.0 };
        }
        self.normalise(sum(&self.scratch))
    }

    /// The line a first-bearing particle is drawn on, for offset `off`: the ray from the
    /// observer turned by `off` (angular), or the parallel ray `off` metres to its left
    /// (distance). Its pieces inside the boundary go into `self.pieces`; returns their mass
    /// under the range density (`r dr`, or `dr`).
    fn line_mass(&mut self, k: &Kernel, angular: bool, off: f64) -> f64 {
        let (origin, dir) = if angular {
            let (s, c) = off.sin_cos();
            (k.o, [k.u[0] * c - k.u[1] * s, k.u[1] * c + k.u[0] * s])
        } else {
            ([k.o[0] - off * k.u[1], k.o[1] + off * k.u[0]], k.u)
        };
        self.boundary.ray_intervals(origin, dir, &mut self.ts, &mut self.pieces);
        self.pieces.iter().map(|p| if angular { 0.5 * (p[1] * p[1] - p[0] * p[0]) } else { p[1] - p[0] }).sum()
    }

    /// A point on the line of [`Self::line_mass`] (just called with the same `off`, whose mass
    /// is `mass`), range drawn with density `r` (angular) or uniform (distance).
    fn line_point(&mut self, k: &Kernel, angular: bool, off: f64, mass: f64) -> (f64, f64) {
        let mut rem = self.rng.uniform() * mass;
        let mut t = 0.0;
        for p in &self.pieces {
            let m = if angular { 0.5 * (p[1] * p[1] - p[0] * p[0]) } else { p[1] - p[0] };
            t = if angular { (p[0] * p[0] + 2.0 * rem.min(m)).sqrt() } else { p[0] + rem.min(m) };
            if rem <= m {
                break;
            }
            rem -= m;
        }
        if angular {
            let (s, c) = off.sin_cos();
            (k.o[0] + t * (k.u[0] * c - k.u[1] * s), k.o[1] + t * (k.u[1] * c + k.u[0] * s))
        } else {
            (k.o[0] - off * k.u[1] + t * k.u[0], k.o[1] + off * k.u[0] + t * k.u[1])
        }
    }

    /// Systematic resampling, then roughening inside the boundary.
    fn resample(&mut self) {
        let u = self.rng.uniform();
        systematic(&self.w, u, &mut self.parents);
        let m = self.params.roughening_m;
        for k in 0..self.parents.len() {
            let p = self.parents[k] as usize;
            let (px, py) = (self.x[p], self.y[p]);
            let (rx, ry) = self.rng.roughening_pair();
            let (jx, jy) = (px + m * rx, py + m * ry);
            let inside = self.boundary.contains(jx, jy);
            self.next_x[k] = if inside { jx } else { px };
            self.next_y[k] = if inside { jy } else { py };
        }
        std::mem::swap(&mut self.x, &mut self.next_x);
        std::mem::swap(&mut self.y, &mut self.next_y);
        self.w.fill(1.0 / self.params.particles as f64);
        self.resamples += 1;
    }
}

/// `sum x_i` in four interleaved partial sums (a sequential float sum does not vectorise).
fn sum(xs: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let chunks = xs.chunks_exact(4);
    let tail: f64 = chunks.remainder().iter().sum();
    for c in chunks {
        for (a, x) in acc.iter_mut().zip(c) {
            *a += x;
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// `sum x_i^2`, as [`sum`].
fn sum_squares(xs: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let chunks = xs.chunks_exact(4);
    let tail: f64 = chunks.remainder().iter().map(|x| x * x).sum();
    for c in chunks {
        for (a, x) in acc.iter_mut().zip(c) {
            *a += x * x;
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// One bearing: observer `o`, unit direction `u`, floored sigma.
struct Kernel {
    o: [f64; 2],
    u: [f64; 2],
    sigma: f64,
}

impl Kernel {
    fn angular(&self, eps: f64) -> Angular {
        Angular {
            half_inv_var: 0.5 / (self.sigma * self.sigma),
            norm: (1.0 - eps) * INV_SQRT_TAU / self.sigma,
            floor: eps / TAU,
        }
    }

    fn distance(&self, sigma_m: f64) -> Distance {
        Distance { half_inv_var: 0.5 / (sigma_m * sigma_m), norm: INV_SQRT_TAU / sigma_m }
    }
}

/// `L = norm exp(-e^2 / (2 sigma^2)) + floor`, `norm = (1 - eps) / (sigma sqrt(2 pi))`,
/// `floor = eps / (2 pi)`.
struct Angular {
    half_inv_var: f64,
    norm: f64,
    floor: f64,
}

impl Angular {
    /// `exp(-e^2 / (2 sigma^2))` with `e = atan2(u x d, u . d)`, `d = p - o`.
    #[inline(always)]
    fn gauss(&self, k: &Kernel, x: f64, y: f64) -> f64 {
        let (dx, dy) = (x - k.o[0], y - k.o[1]);
        let e = fast_atan2(k.u[0] * dy - k.u[1] * dx, k.u[0] * dx + k.u[1] * dy);
        exp_neg(e * e * self.half_inv_var)
    }

    #[inline(always)]
    fn eval(&self, k: &Kernel, x: f64, y: f64) -> f64 {
        self.norm * self.gauss(k, x, y) + self.floor
    }
}

/// `L = norm exp(-r^2 / (2 sigma_m^2))`, `r` the distance across the ray, or to the observer
/// behind it.
struct Distance {
    half_inv_var: f64,
    norm: f64,
}

impl Distance {
    #[inline(always)]
    fn eval(&self, k: &Kernel, x: f64, y: f64) -> f64 {
        let (dx, dy) = (x - k.o[0], y - k.o[1]);
        let across = k.u[0] * dy - k.u[1] * dx;
        let along = k.u[0] * dx + k.u[1] * dy;
        let r2 = if along >= 0.0 { across * across } else { dx * dx + dy * dy };
        self.norm * exp_neg(r2 * self.half_inv_var)
    }
}
