//! Every parameter of the acoustic nodes in one file: the water, the compass, the detector and
//! the filter, with units in the names (`data/acoustic/acoustic.toml`, embedded as the
//! defaults). Loaded by [`robotx_config::Config`]: every key may be left out (its default),
//! unknown keys are refused.

use crate::detect::DetectorParams;
use crate::fusion::{FusionError, FusionParams, Likelihood};
use crate::node::BearingParams;
use robotx_config::{Checks, Config, Range};
use serde::Deserialize;

pub use robotx_config::ConfigError;

/// The defaults as a file, embedded.
pub const ACOUSTIC_TOML: &str = include_str!("../../../data/acoustic/acoustic.toml");

/// [`Likelihood::Distance`]'s sigma when the file does not give one, m.
const DISTANCE_SIGMA_M: f64 = 2.0;

/// The file's `likelihood`.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(rename_all = "snake_case")]
enum LikelihoodName {
    Angular,
    Distance,
}

/// The file's `[fusion]` table: [`FusionParams`] in degrees, the likelihood by name.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct FusionFile {
    particles: usize,
    sigma_floor_deg: f64,
    likelihood: LikelihoodName,
    outlier_share: f64,
    distance_sigma_m: f64,
    resample_share: f64,
    roughening_m: f64,
    init_uniform_share: f64,
    converged_semi_major_m: f64,
    seed: u64,
}

impl Default for FusionFile {
    fn default() -> Self {
        let u = FusionParams::default();
        let (likelihood, distance_sigma_m) = match u.likelihood {
            Likelihood::Angular => (LikelihoodName::Angular, DISTANCE_SIGMA_M),
            Likelihood::Distance { sigma_m } => (LikelihoodName::Distance, sigma_m),
        };
        Self {
            particles: u.particles,
            sigma_floor_deg: u.sigma_floor_rad.to_degrees(),
            likelihood,
            outlier_share: u.outlier_share,
            distance_sigma_m,
            resample_share: u.resample_share,
            roughening_m: u.roughening_m,
            init_uniform_share: u.init_uniform_share,
            converged_semi_major_m: u.converged_semi_major_m,
            seed: u.seed,
        }
    }
}

/// The file.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct File {
    sound_speed_m_s: f64,
    heading_sigma_deg: f64,
    min_quality: f32,
    detector: DetectorParams,
    fusion: FusionFile,
}

impl Default for File {
    fn default() -> Self {
        let c = AcousticConfig::default();
        Self {
            sound_speed_m_s: c.bearing.sound_speed_m_s,
            heading_sigma_deg: c.bearing.heading_sigma_rad.to_degrees(),
            min_quality: c.min_quality,
            detector: c.bearing.detector,
            fusion: FusionFile::default(),
        }
    }
}

impl From<File> for AcousticConfig {
    fn from(f: File) -> Self {
        let u = f.fusion;
        let likelihood = match u.likelihood {
            LikelihoodName::Angular => Likelihood::Angular,
            LikelihoodName::Distance => Likelihood::Distance { sigma_m: u.distance_sigma_m },
        };
        Self {
            bearing: BearingParams {
                detector: f.detector,
                sound_speed_m_s: f.sound_speed_m_s,
                heading_sigma_rad: f.heading_sigma_deg.to_radians(),
            },
            fusion: FusionParams {
                particles: u.particles,
                sigma_floor_rad: u.sigma_floor_deg.to_radians(),
                outlier_share: u.outlier_share,
                likelihood,
                resample_share: u.resample_share,
                roughening_m: u.roughening_m,
                init_uniform_share: u.init_uniform_share,
                converged_semi_major_m: u.converged_semi_major_m,
                seed: u.seed,
            },
            min_quality: f.min_quality,
        }
    }
}

/// The acoustic nodes' parameters.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(from = "File")]
pub struct AcousticConfig {
    /// The bearing node's.
    pub bearing: BearingParams,
    /// The pinger node's filter.
    pub fusion: FusionParams,
    /// Bearings under this quality are not fused (range [`Range::SHARE`]).
    pub min_quality: f32,
}

impl Default for AcousticConfig {
    /// `data/acoustic/acoustic.toml`.
    fn default() -> Self {
        Self { bearing: BearingParams::default(), fusion: FusionParams::default(), min_quality: 0.1 }
    }
}

impl AcousticConfig {
    /// Range of [`BearingParams::sound_speed_m_s`], m/s: any water, nothing like air.
    pub const SOUND_SPEED_M_S: Range = Range::new(1300.0, 1700.0);
    /// Range of the file's `heading_sigma_deg` ([`BearingParams::heading_sigma_rad`]), degrees.
    pub const HEADING_SIGMA_DEG: Range = Range::new(0.0, 28.0);
}

impl Config for AcousticConfig {
    const NAME: &'static str = "acoustic config";

    /// The water's and the compass's ranges, then the detector's and the filter's own checks.
    fn check(&self, c: &mut Checks) {
        let b = &self.bearing;
        c.range("sound_speed_m_s", b.sound_speed_m_s, Self::SOUND_SPEED_M_S);
        c.range("heading_sigma_deg", b.heading_sigma_rad.to_degrees(), Self::HEADING_SIGMA_DEG);
        c.range("min_quality", self.min_quality, Range::SHARE);
        // The detector checks itself at a sample rate; a typical one here.
        if let Err(e) = crate::detect::PingDetector::new(b.detector.clone(), 250e3, 4) {
            c.refuse("detector", e.to_string());
        }
        match self.fusion.validate() {
            Err(FusionError::Param { field, reason }) => {
                let key = match field {
                    "sigma_floor_rad" => "sigma_floor_deg",
                    "likelihood.sigma_m" => "distance_sigma_m",
                    f => f,
                };
                c.refuse(&format!("fusion.{key}"), reason);
            }
            Err(e) => c.refuse("fusion", e.to_string()),
            Ok(()) => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_file_is_the_defaults() {
        let c = AcousticConfig::from_toml_named("data/acoustic/acoustic.toml", ACOUSTIC_TOML).unwrap();
        assert_eq!(c, AcousticConfig::default());
        let c = AcousticConfig::from_toml_str("[fusion]\nlikelihood = \"distance\"\n").unwrap();
        assert_eq!(
            c.fusion.likelihood,
            Likelihood::Distance { sigma_m: DISTANCE_SIGMA_M },
            "every key has its default"
        );
    }

    #[test]
    fn bad_files_are_refused_by_line_and_field() {
        let line = |s: &str| robotx_config::line_of(ACOUSTIC_TOML, ACOUSTIC_TOML.find(s).unwrap());
        for (from, to, field) in [
            ("sound_speed_m_s = 1534.0", "sound_speed_m_s = 340.0", "sound_speed_m_s"),
            ("likelihood = \"angular\"", "likelihood = \"gaussian\"", "fusion.likelihood"),
            ("particles = 5000", "particles = 3", "fusion.particles"),
            ("sigma_floor_deg = 1.0", "sigma_floor_deg = 0.0", "fusion.sigma_floor_deg"),
            ("step_hz = 500.0", "step_hz = -1.0", "detector"),
            ("min_quality = 0.1", "min_qualty = 0.2", "min_qualty"),
        ] {
            let want = if field == "detector" { line("[detector]") } else { line(from) };
            robotx_config::refusal::<AcousticConfig>(&ACOUSTIC_TOML.replacen(from, to, 1), want, field).unwrap();
        }
        // A known frequency parses.
        let c =
            AcousticConfig::from_toml_str(&ACOUSTIC_TOML.replace("# frequency_hz = 37000.0", "frequency_hz = 37000.0"))
                .unwrap();
        assert_eq!(c.bearing.detector.frequency_hz, Some(37000.0));
    }
}
