//! Every parameter of the acoustic nodes in one file: the water, the compass, the detector and
//! the filter, with units in the names (`data/acoustic/acoustic.toml`, embedded as the
//! defaults).

use crate::detect::DetectorParams;
use crate::fusion::{FusionParams, Likelihood};
use crate::node::BearingParams;
use serde::Deserialize;
use std::path::Path;

/// The defaults as a file, embedded.
pub const ACOUSTIC_TOML: &str = include_str!("../../../data/acoustic/acoustic.toml");

/// Why a configuration was refused.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// A value outside its range; `field` names it.
    #[error("acoustic config: {field}: {reason}")]
    Invalid {
        /// The field's name.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// Not TOML, or unknown or mistyped keys.
    #[error("acoustic config: {0}")]
    Parse(#[from] toml::de::Error),
    /// The file could not be read.
    #[error("acoustic config: {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The error.
        source: std::io::Error,
    },
}

/// The file's `[detector]` table.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct DetectorFile {
    frequency_hz: Option<f64>,
    search_hz: [f64; 2],
    step_hz: f64,
    ping_length_s: f64,
    false_alarm: f64,
    min_snr_db: f64,
    holdoff_s: f64,
}

/// The file's `[fusion]` table.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct FusionFile {
    particles: usize,
    sigma_floor_deg: f64,
    likelihood: String,
    outlier_share: f64,
    distance_sigma_m: f64,
    resample_share: f64,
    roughening_m: f64,
    init_uniform_share: f64,
    converged_semi_major_m: f64,
    seed: u64,
}

/// The file.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    sound_speed_m_s: f64,
    heading_sigma_deg: f64,
    min_quality: f32,
    detector: DetectorFile,
    fusion: FusionFile,
}

/// The acoustic nodes' parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct AcousticConfig {
    /// The bearing node's.
    pub bearing: BearingParams,
    /// The pinger node's filter.
    pub fusion: FusionParams,
    /// Bearings under this quality are not fused.
    pub min_quality: f32,
}

impl Default for AcousticConfig {
    /// `data/acoustic/acoustic.toml`.
    fn default() -> Self {
        Self { bearing: BearingParams::default(), fusion: FusionParams::default(), min_quality: 0.1 }
    }
}

impl AcousticConfig {
    /// From TOML text: every key present, none unknown, every value in range.
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        let f: File = toml::from_str(text)?;
        let d = f.detector;
        let u = f.fusion;
        let likelihood = match u.likelihood.as_str() {
            "angular" => Likelihood::Angular,
            "distance" => Likelihood::Distance { sigma_m: u.distance_sigma_m },
            other => {
                return Err(ConfigError::Invalid {
                    field: "fusion.likelihood",
                    reason: format!("{other:?} is neither \"angular\" nor \"distance\""),
                });
            }
        };
        let c = Self {
            bearing: BearingParams {
                detector: DetectorParams {
                    frequency_hz: d.frequency_hz,
                    search_hz: d.search_hz,
                    step_hz: d.step_hz,
                    ping_length_s: d.ping_length_s,
                    false_alarm: d.false_alarm,
                    min_snr_db: d.min_snr_db,
                    holdoff_s: d.holdoff_s,
                },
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
        };
        c.validate()?;
        Ok(c)
    }

    /// From a file.
    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| ConfigError::Io { path: path.display().to_string(), source })?;
        Self::from_toml_str(&text)
    }

    /// Every value in range: the detector's and the filter's own checks, and the water's.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let b = &self.bearing;
        if !(b.sound_speed_m_s.is_finite() && (1300.0..=1700.0).contains(&b.sound_speed_m_s)) {
            return Err(ConfigError::Invalid {
                field: "sound_speed_m_s",
                reason: format!("{} is outside 1300..=1700", b.sound_speed_m_s),
            });
        }
        if !(b.heading_sigma_rad.is_finite() && (0.0..=0.5).contains(&b.heading_sigma_rad)) {
            return Err(ConfigError::Invalid {
                field: "heading_sigma_deg",
                reason: format!("{} deg is outside 0..=28", b.heading_sigma_rad.to_degrees()),
            });
        }
        if !(0.0..=1.0).contains(&self.min_quality) {
            return Err(ConfigError::Invalid {
                field: "min_quality",
                reason: format!("{} is outside 0..=1", self.min_quality),
            });
        }
        // The detector checks itself at a sample rate; a typical one here.
        crate::detect::PingDetector::new(b.detector.clone(), 250e3, 4)
            .map_err(|e| ConfigError::Invalid { field: "detector", reason: e.to_string() })?;
        self.fusion.validate().map_err(|e| ConfigError::Invalid { field: "fusion", reason: e.to_string() })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_file_is_the_defaults() {
        assert_eq!(AcousticConfig::from_toml_str(ACOUSTIC_TOML).unwrap(), AcousticConfig::default());
    }

    #[test]
    fn bad_files_are_refused_naming_the_field() {
        let edit = |from: &str, to: &str| ACOUSTIC_TOML.replace(from, to);
        let e =
            AcousticConfig::from_toml_str(&edit("sound_speed_m_s = 1534.0", "sound_speed_m_s = 340.0")).unwrap_err();
        assert!(e.to_string().contains("sound_speed_m_s"), "{e}");
        let e =
            AcousticConfig::from_toml_str(&edit("likelihood = \"angular\"", "likelihood = \"gaussian\"")).unwrap_err();
        assert!(e.to_string().contains("fusion.likelihood"), "{e}");
        let e = AcousticConfig::from_toml_str(&edit("particles = 5000", "particles = 3")).unwrap_err();
        assert!(e.to_string().contains("particles"), "{e}");
        let e = AcousticConfig::from_toml_str(&edit("step_hz = 500.0", "step_hz = -1.0")).unwrap_err();
        assert!(e.to_string().contains("detector"), "{e}");
        let e = AcousticConfig::from_toml_str(&edit("min_quality = 0.1", "min_quality = 0.1\nmin_qualty = 0.2"))
            .unwrap_err();
        assert!(e.to_string().contains("min_qualty"), "{e}");
        let e = AcousticConfig::from_toml_str(&edit("min_quality = 0.1", "")).unwrap_err();
        assert!(e.to_string().contains("min_quality"), "{e}");
        // A known frequency parses.
        let c = AcousticConfig::from_toml_str(&edit("# frequency_hz = 37000.0", "frequency_hz = 37000.0")).unwrap();
        assert_eq!(c.bearing.detector.frequency_hz, Some(37000.0));
    }
}
