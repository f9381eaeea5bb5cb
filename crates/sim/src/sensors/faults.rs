//! Sensor faults for the reliability tests: a sensor that goes quiet, freezes, gets noisy, or (a
//! GPS) jumps. Scheduled from the course file's `[[faults]]` or by a test.

use serde::Deserialize;

/// Which sensor a fault hits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SensorId {
    /// The 3D lidar.
    Lidar,
    /// The camera.
    Camera,
    /// The GPS position (`nav/fix`).
    Gps,
    /// The heading (`nav/heading`).
    Compass,
    /// The hydrophone array.
    Hydrophones,
}

/// What goes wrong.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum FaultKind {
    /// No output at all (a dead sensor, an unplugged cable).
    Dropout,
    /// The last output repeated with new stamps (a hung driver).
    Frozen,
    /// Noise multiplied by `gain` (interference, spray on the window).
    NoiseBurst {
        /// Noise multiplier, >= 1.
        gain: f64,
    },
    /// The GPS position offset by `offset_m` (multipath, a bad fix): GPS only.
    GpsJump {
        /// East, north offset, m.
        offset_m: [f64; 2],
    },
}

/// One scheduled fault.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fault {
    /// The sensor.
    pub sensor: SensorId,
    /// When it starts, s of simulated time.
    pub start_s: f64,
    /// How long it lasts, s.
    pub duration_s: f64,
    /// What happens.
    pub kind: FaultKind,
}

impl Fault {
    /// Checks the numbers and that the kind suits the sensor; `field` names it in the error.
    pub fn validate(&self, field: &str) -> Result<(), String> {
        if !(self.start_s.is_finite() && self.start_s >= 0.0) {
            return Err(format!("{field}.start_s: {} must be >= 0", self.start_s));
        }
        if !(self.duration_s.is_finite() && self.duration_s > 0.0) {
            return Err(format!("{field}.duration_s: {} must be > 0", self.duration_s));
        }
        match self.kind {
            FaultKind::NoiseBurst { gain } if !(gain.is_finite() && (1.0..=1000.0).contains(&gain)) => {
                Err(format!("{field}.kind.gain: {gain} is outside 1..=1000"))
            }
            FaultKind::GpsJump { offset_m } => {
                if self.sensor != SensorId::Gps {
                    Err(format!("{field}.kind: gps_jump applies to the gps, not {:?}", self.sensor))
                } else if offset_m.iter().any(|v| !v.is_finite() || v.abs() > 10_000.0) {
                    Err(format!("{field}.kind.offset_m: {offset_m:?} is not a plausible jump"))
                } else {
                    Ok(())
                }
            }
            _ => Ok(()),
        }
    }

    /// True at `t_s` while the fault lasts.
    pub fn active(&self, t_s: f64) -> bool {
        t_s >= self.start_s && t_s < self.start_s + self.duration_s
    }
}

/// The state of one sensor at an instant, after every fault that applies.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorCondition {
    /// No output.
    pub dropout: bool,
    /// Repeat the last output.
    pub frozen: bool,
    /// Noise multiplier (1 when healthy).
    pub noise_gain: f64,
    /// Position offset, m (GPS).
    pub offset_m: [f64; 2],
}

impl SensorCondition {
    /// A healthy sensor.
    pub const HEALTHY: SensorCondition =
        SensorCondition { dropout: false, frozen: false, noise_gain: 1.0, offset_m: [0.0; 2] };
}

/// Every scheduled fault.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FaultPlan {
    faults: Vec<Fault>,
}

impl FaultPlan {
    /// A plan of `faults`, each validated.
    pub fn new(faults: Vec<Fault>) -> Result<Self, String> {
        for (i, f) in faults.iter().enumerate() {
            f.validate(&format!("faults[{i}]"))?;
        }
        Ok(Self { faults })
    }

    /// Adds a fault.
    pub fn push(&mut self, f: Fault) -> Result<(), String> {
        f.validate(&format!("faults[{}]", self.faults.len()))?;
        self.faults.push(f);
        Ok(())
    }

    /// The faults.
    pub fn faults(&self) -> &[Fault] {
        &self.faults
    }

    /// The condition of `sensor` at `t_s`: overlapping faults combine (noise gains multiply,
    /// offsets add).
    pub fn condition(&self, sensor: SensorId, t_s: f64) -> SensorCondition {
        let mut c = SensorCondition::HEALTHY;
        for f in self.faults.iter().filter(|f| f.sensor == sensor && f.active(t_s)) {
            match f.kind {
                FaultKind::Dropout => c.dropout = true,
                FaultKind::Frozen => c.frozen = true,
                FaultKind::NoiseBurst { gain } => c.noise_gain *= gain,
                FaultKind::GpsJump { offset_m } => {
                    c.offset_m[0] += offset_m[0];
                    c.offset_m[1] += offset_m[1];
                }
            }
        }
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faults_apply_in_their_window_and_combine() {
        let plan = FaultPlan::new(vec![
            Fault {
                sensor: SensorId::Gps,
                start_s: 10.0,
                duration_s: 5.0,
                kind: FaultKind::GpsJump { offset_m: [3.0, 0.0] },
            },
            Fault { sensor: SensorId::Gps, start_s: 12.0, duration_s: 1.0, kind: FaultKind::NoiseBurst { gain: 4.0 } },
            Fault { sensor: SensorId::Lidar, start_s: 0.0, duration_s: 1.0, kind: FaultKind::Dropout },
        ])
        .unwrap();
        assert_eq!(plan.condition(SensorId::Gps, 9.99), SensorCondition::HEALTHY);
        let c = plan.condition(SensorId::Gps, 12.5);
        assert_eq!((c.offset_m, c.noise_gain), ([3.0, 0.0], 4.0));
        assert!(plan.condition(SensorId::Lidar, 0.5).dropout && !plan.condition(SensorId::Lidar, 1.0).dropout);
        assert!(!plan.condition(SensorId::Camera, 0.5).dropout);
    }

    #[test]
    fn nonsense_is_refused_by_field() {
        let jump = Fault {
            sensor: SensorId::Lidar,
            start_s: 0.0,
            duration_s: 1.0,
            kind: FaultKind::GpsJump { offset_m: [1.0, 0.0] },
        };
        assert!(FaultPlan::new(vec![jump]).unwrap_err().contains("faults[0].kind"));
        let neg = Fault { sensor: SensorId::Gps, start_s: -1.0, duration_s: 1.0, kind: FaultKind::Frozen };
        assert!(FaultPlan::new(vec![neg]).unwrap_err().contains("start_s"));
    }
}
