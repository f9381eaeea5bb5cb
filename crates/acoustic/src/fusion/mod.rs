//! Pinger localization from successive bearings (paper section 4.2, eqs. 9-11).
//!
//! Each ping gives a bearing line from the boat's position. [`ParticleFilter`] fuses them into
//! a position inside the task boundary: the paper's filter, with an angular likelihood that has
//! an outlier component by default ([`Likelihood`]). [`least_squares`] is the cross-check, a
//! Gauss-Newton maximum-likelihood fix from the pseudo-linear estimate.
//!
//! - [`angle`]: wrapping and the branch-free `atan2` of the inner loop.
//! - [`boundary`]: the boundary polygon, inside tests and ray pieces.
//! - [`ellipse`]: the 95 % ellipse behind the converged flag.
//! - [`fast_exp`]: the branch-free `exp(-z)` of the likelihoods.
//! - [`params`]: every parameter, with its range and default.
//! - [`particle`]: the filter.
//! - [`resample`]: systematic resampling.
//! - [`rng`]: the seeded generator (xoshiro256++).

pub mod angle;
pub mod boundary;
pub mod ellipse;
pub mod fast_exp;
pub mod least_squares;
pub mod params;
pub mod particle;
pub mod resample;
pub mod rng;

pub use boundary::Boundary;
pub use least_squares::{LsError, LsEstimate, gauss_newton};
pub use params::{FusionParams, Likelihood};
pub use particle::{ParticleFilter, PfEstimate, Rejection, UpdateReport};

/// One bearing line.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BearingObs {
    /// Where the boat was, ENU m.
    pub observer: [f64; 2],
    /// Direction to the pinger, ENU rad from East, counter-clockwise.
    pub azimuth: f64,
    /// The estimator's 1-sigma, rad.
    pub sigma: f64,
}

/// Why a filter could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FusionError {
    /// A parameter outside its range; `field` names it.
    #[error("fusion params: {field}: {reason}")]
    Param {
        /// The field's name.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// The boundary polygon is unusable.
    #[error("fusion boundary: {0}")]
    Boundary(String),
}
