//! A scripted helmsman for tests and benchmarks: differential thrust at 10 Hz from a function of
//! simulated time, `None` meaning silence (so the thrusters' command timeout can be tested).
//! It stands where the helm would: its commands reach the simulator through the e-stop chain
//! (`robotx_drivers::EStopChain`), which a run must include, as on the boat.

use robotx_bus::{BusError, Context, Node, NodeError, Output, Setup};
use robotx_msgs::{Stamp, ThrustCommand, ThrustSource, topic};
use std::time::Duration;

/// Thrust `(left, right)` in -1..1 at time `t` s, or `None` to send nothing.
pub type ThrustScript = Box<dyn FnMut(f64) -> Option<(f32, f32)> + Send>;

/// Publishes `control/thrust_auto` every 100 ms from a script.
pub struct Helmsman {
    script: ThrustScript,
    out: Option<Output<topic::ThrustAuto>>,
}

impl Helmsman {
    /// A helmsman following `script`.
    pub fn new(script: impl FnMut(f64) -> Option<(f32, f32)> + Send + 'static) -> Self {
        Self { script: Box::new(script), out: None }
    }

    /// Constant thrust.
    pub fn constant(left: f32, right: f32) -> Self {
        Self::new(move |_| Some((left, right)))
    }
}

impl Node for Helmsman {
    fn name(&self) -> &str {
        "helmsman"
    }

    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        self.out = Some(s.publish::<topic::ThrustAuto>()?);
        s.period(Duration::from_millis(100));
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let out = self.out.ok_or("helmsman not set up")?;
        if let Some((left, right)) = (self.script)(ctx.now().secs_f64()) {
            ctx.publish(
                &out,
                &ThrustCommand { stamp: ctx.now(), left, right, source: ThrustSource::Auto, scan_stamp: Stamp::ZERO },
            );
        }
        Ok(())
    }
}
