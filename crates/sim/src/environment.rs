//! The air and the water around the boat: a seeded gusty wind and a uniform current.
//!
//! Wind velocity over ground, ENU: `W(t) = (mean_speed + g(t)) * (cos(toward), sin(toward))`, with
//! the gust `g` a first-order Gauss-Markov process of standard deviation `gust_sigma` and time
//! constant `gust_tau` (robotx-world.md: tau 2 s), sampled exactly at each step:
//!
//! `g_{k+1} = phi g_k + gust_sigma sqrt(1 - phi^2) n_k`, `phi = exp(-dt / gust_tau)`, `n_k ~ N(0, 1)`.
//!
//! The noise comes from a `ChaCha8Rng` seeded from [`Environment::seed`], so a run is a pure
//! function of its inputs.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Why an environment was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("environment field `{field}` is {value}, allowed: {allowed}")]
pub struct EnvironmentError {
    /// The field.
    pub field: &'static str,
    /// The value found.
    pub value: f64,
    /// The allowed range.
    pub allowed: &'static str,
}

/// Mean wind and its gusts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wind {
    /// Mean speed over ground, m/s (>= 0).
    pub mean_speed_m_s: f64,
    /// ENU direction the air moves toward (from East, counter-clockwise), rad. Note: the opposite
    /// of the meteorological "wind from" direction.
    pub toward_rad: f64,
    /// Standard deviation of the gust speed along the mean direction, m/s (>= 0).
    pub gust_sigma_m_s: f64,
    /// Gust correlation time, s (> 0).
    pub gust_tau_s: f64,
}

impl Wind {
    /// No wind.
    pub const CALM: Wind = Wind { mean_speed_m_s: 0.0, toward_rad: 0.0, gust_sigma_m_s: 0.0, gust_tau_s: 2.0 };
}

/// Wind, current and the seed of the random processes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Environment {
    /// The wind.
    pub wind: Wind,
    /// Water velocity over ground, ENU `[east, north]`, m/s; damping acts on the boat's velocity
    /// relative to it.
    pub current_m_s: [f64; 2],
    /// Seed of the gust process.
    pub seed: u64,
}

impl Environment {
    /// Calm air, still water.
    pub const CALM: Environment = Environment { wind: Wind::CALM, current_m_s: [0.0, 0.0], seed: 0 };

    /// Checks every field.
    pub fn validate(&self) -> Result<(), EnvironmentError> {
        let w = &self.wind;
        let check = |field, value: f64, ok: bool, allowed| {
            if value.is_finite() && ok { Ok(()) } else { Err(EnvironmentError { field, value, allowed }) }
        };
        check("wind.mean_speed_m_s", w.mean_speed_m_s, w.mean_speed_m_s >= 0.0, "finite and >= 0")?;
        check("wind.toward_rad", w.toward_rad, true, "finite")?;
        check("wind.gust_sigma_m_s", w.gust_sigma_m_s, w.gust_sigma_m_s >= 0.0, "finite and >= 0")?;
        check("wind.gust_tau_s", w.gust_tau_s, w.gust_tau_s > 0.0, "finite and > 0")?;
        check("current_m_s[0]", self.current_m_s[0], true, "finite")?;
        check("current_m_s[1]", self.current_m_s[1], true, "finite")
    }
}

/// The gust process and the wind it gives, advanced once per step.
#[derive(Clone, Debug)]
pub struct WindState {
    wind: Wind,
    gust_m_s: f64,
    rng: ChaCha8Rng,
}

impl WindState {
    /// Starts the process at `g = 0` (the mean wind), seeded from `env.seed`.
    pub fn new(env: &Environment) -> Self {
        Self { wind: env.wind, gust_m_s: 0.0, rng: ChaCha8Rng::seed_from_u64(env.seed) }
    }

    /// Advances the gust by `dt` seconds (exact discretisation, see the module doc).
    pub fn advance(&mut self, dt: f64) {
        if self.wind.gust_sigma_m_s == 0.0 {
            return;
        }
        let phi = (-dt / self.wind.gust_tau_s).exp();
        let n = self.standard_normal();
        self.gust_m_s = phi * self.gust_m_s + self.wind.gust_sigma_m_s * (1.0 - phi * phi).sqrt() * n;
    }

    /// Current gust speed along the mean direction, m/s.
    pub fn gust_m_s(&self) -> f64 {
        self.gust_m_s
    }

    /// Wind velocity over ground, ENU `[east, north]`, m/s.
    pub fn velocity_m_s(&self) -> [f64; 2] {
        let s = self.wind.mean_speed_m_s + self.gust_m_s;
        let (sin, cos) = self.wind.toward_rad.sin_cos();
        [s * cos, s * sin]
    }

    /// One N(0, 1) sample by Box-Muller: `sqrt(-2 ln u1) cos(2 pi u2)`, `u1` in (0, 1].
    fn standard_normal(&mut self) -> f64 {
        let u1 = 1.0 - self.rng.random::<f64>();
        let u2 = self.rng.random::<f64>();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gust_process_has_the_requested_spread_and_is_seeded() {
        let env = Environment {
            wind: Wind { mean_speed_m_s: 5.0, toward_rad: 0.0, gust_sigma_m_s: 1.5, gust_tau_s: 2.0 },
            ..Environment::CALM
        };
        let mut w = WindState::new(&env);
        let (mut sum, mut sum2, n) = (0.0, 0.0, 200_000);
        for _ in 0..n {
            w.advance(0.05);
            sum += w.gust_m_s();
            sum2 += w.gust_m_s() * w.gust_m_s();
        }
        let mean = sum / n as f64;
        let sd = (sum2 / n as f64 - mean * mean).sqrt();
        // 10 000 s of a 2 s process: about 2 500 independent samples.
        assert!(mean.abs() < 0.15 && (sd - 1.5).abs() < 0.15, "mean {mean} sd {sd}");
        let mut a = WindState::new(&env);
        let mut b = WindState::new(&env);
        for _ in 0..100 {
            a.advance(0.01);
            b.advance(0.01);
        }
        assert_eq!(a.velocity_m_s(), b.velocity_m_s());
        assert!(Environment { current_m_s: [f64::NAN, 0.0], ..env }.validate().is_err());
    }
}
