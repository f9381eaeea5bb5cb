//! Every parameter of the pinger filter, with its unit, range and default.

use super::FusionError;

/// The measurement model `p(theta | pinger at p)` the particles are weighted by.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Likelihood {
    /// Gaussian on the wrapped bearing residual `e` with a uniform outlier component:
    /// `L = (1 - eps) N(e; 0, sigma) + eps / (2 pi)`, `sigma` the observation's own (floored).
    /// Range-independent, so it neither trusts near particles more nor drifts towards the
    /// observer as bearings accumulate; the mixture keeps one ghost bearing from wiping out the
    /// particles near the pinger.
    Angular,
    /// The paper's eq. 10: Gaussian on the orthogonal distance `r` from the particle to the
    /// bearing ray (the distance to the observer when the particle is behind it),
    /// `L = N(r; 0, sigma_m)`, with no outlier component. Kept for comparison.
    Distance {
        /// 1-sigma of `r`, m (> 0).
        sigma_m: f64,
    },
}

/// Parameters of [`super::ParticleFilter`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FusionParams {
    /// Particles `N` (16..=1_000_000; default 5000).
    pub particles: usize,
    /// Smallest bearing sigma used, rad (> 0; default 1 deg): an estimator's sigma below it is
    /// raised to it, so an overconfident bearing cannot collapse the cloud onto a line.
    pub sigma_floor_rad: f64,
    /// Outlier share `eps` of [`Likelihood::Angular`] (0..1; default 0.1: multipath ghosts and
    /// aliased bearings at the top of the band, about a tenth at 40 kHz).
    pub outlier_share: f64,
    /// The likelihood (default [`Likelihood::Angular`]).
    pub likelihood: Likelihood,
    /// Resample when `N_eff < resample_share N` (0..=1, exclusive of 0; default 0.5).
    pub resample_share: f64,
    /// 1-sigma of the jitter added to each particle after resampling, m (0..10; default 0.3).
    /// It restores diversity; a jittered particle that would leave the boundary stays put.
    pub roughening_m: f64,
    /// Share of the particles the first bearing spreads uniformly over the boundary instead of
    /// along its ray (0..1; default 0.1): a defensive mixture, so a first bearing that is an
    /// outlier leaves particles near the pinger. Their weights make the cloud the posterior.
    pub init_uniform_share: f64,
    /// The estimate is converged when the 95 % ellipse's semi-major axis is at most this, m
    /// (> 0; default 2.0), after at least two bearings.
    pub converged_semi_major_m: f64,
    /// Seed of the filter's generator (default 0x5eed).
    pub seed: u64,
}

impl Default for FusionParams {
    fn default() -> Self {
        Self {
            particles: 5000,
            sigma_floor_rad: 1f64.to_radians(),
            outlier_share: 0.1,
            likelihood: Likelihood::Angular,
            resample_share: 0.5,
            roughening_m: 0.3,
            init_uniform_share: 0.1,
            converged_semi_major_m: 2.0,
            seed: 0x5eed,
        }
    }
}

fn check(ok: bool, field: &'static str, reason: &str) -> Result<(), FusionError> {
    if ok { Ok(()) } else { Err(FusionError::Param { field, reason: reason.to_owned() }) }
}

impl FusionParams {
    /// Refuses a value outside its range, naming it.
    pub fn validate(&self) -> Result<(), FusionError> {
        check((16..=1_000_000).contains(&self.particles), "particles", "must be in 16..=1000000")?;
        check(self.sigma_floor_rad > 0.0 && self.sigma_floor_rad < 1.0, "sigma_floor_rad", "must be in (0, 1) rad")?;
        check((0.0..1.0).contains(&self.outlier_share), "outlier_share", "must be in [0, 1)")?;
        check(self.resample_share > 0.0 && self.resample_share <= 1.0, "resample_share", "must be in (0, 1]")?;
        check((0.0..=10.0).contains(&self.roughening_m), "roughening_m", "must be in [0, 10] m")?;
        check((0.0..1.0).contains(&self.init_uniform_share), "init_uniform_share", "must be in [0, 1)")?;
        check(
            self.converged_semi_major_m > 0.0 && self.converged_semi_major_m.is_finite(),
            "converged_semi_major_m",
            "must be finite and > 0 m",
        )?;
        if let Likelihood::Distance { sigma_m } = self.likelihood {
            check(sigma_m > 0.0 && sigma_m.is_finite(), "likelihood.sigma_m", "must be finite and > 0 m")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_pass_and_each_bad_value_is_named() {
        assert!(FusionParams::default().validate().is_ok());
        let d = FusionParams::default();
        let bad = [
            (FusionParams { particles: 3, ..d }, "particles"),
            (FusionParams { sigma_floor_rad: 0.0, ..d }, "sigma_floor_rad"),
            (FusionParams { sigma_floor_rad: f64::NAN, ..d }, "sigma_floor_rad"),
            (FusionParams { outlier_share: 1.0, ..d }, "outlier_share"),
            (FusionParams { resample_share: 0.0, ..d }, "resample_share"),
            (FusionParams { roughening_m: -1.0, ..d }, "roughening_m"),
            (FusionParams { init_uniform_share: f64::NAN, ..d }, "init_uniform_share"),
            (FusionParams { converged_semi_major_m: f64::INFINITY, ..d }, "converged_semi_major_m"),
            (FusionParams { likelihood: Likelihood::Distance { sigma_m: 0.0 }, ..d }, "likelihood.sigma_m"),
        ];
        for (p, name) in bad {
            match p.validate() {
                Err(FusionError::Param { field, .. }) => assert_eq!(field, name),
                other => panic!("{name}: {other:?}"),
            }
        }
    }
}
