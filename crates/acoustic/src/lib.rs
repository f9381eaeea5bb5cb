//! Acoustics: ping detection, delay-and-sum beamforming on the 4-element T array (paper
//! eqs. 5-8), and bearing-fusion pinger localization (paper eqs. 9-11). Built in issue 7; this
//! crate holds no code until then.

pub mod fusion;

pub use fusion::{BearingObs, FusionParams, Likelihood, ParticleFilter};
