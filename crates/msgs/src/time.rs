//! Time: nanosecond stamps on the runtime's clock.

use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A point in time: nanoseconds on the clock the executor hands to every node.
///
/// Under `LockStep` this is simulated time from the start of the run; under `Realtime` it is
/// UTC nanoseconds since the Unix epoch. Nodes never read the wall clock themselves, so the same
/// code replays bit for bit.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, ZeroCopySend, Serialize, Deserialize, JsonSchema,
)]
#[repr(C)]
#[serde(transparent)]
pub struct Stamp(pub i64);

impl Stamp {
    /// The zero stamp (start of a simulated run).
    pub const ZERO: Stamp = Stamp(0);

    /// From seconds.
    pub fn from_secs_f64(s: f64) -> Self {
        Stamp((s * 1e9).round() as i64)
    }

    /// From nanoseconds.
    pub const fn from_nanos(ns: i64) -> Self {
        Stamp(ns)
    }

    /// Nanoseconds.
    pub const fn nanos(self) -> i64 {
        self.0
    }

    /// Seconds as f64.
    pub fn secs_f64(self) -> f64 {
        self.0 as f64 * 1e-9
    }

    /// `self - earlier` in seconds.
    pub fn secs_since(self, earlier: Stamp) -> f64 {
        (self.0 - earlier.0) as f64 * 1e-9
    }
}

impl core::ops::Add<core::time::Duration> for Stamp {
    type Output = Stamp;
    /// This stamp plus a duration, saturating.
    fn add(self, d: core::time::Duration) -> Stamp {
        Stamp(self.0.saturating_add(d.as_nanos().min(i64::MAX as u128) as i64))
    }
}

/// The clock a run is on, announced on [`crate::topic::Clock`] once per executor step.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct ClockTick {
    /// Now.
    pub stamp: Stamp,
    /// True under a simulated clock.
    pub simulated: bool,
    /// Simulated seconds per wall second when known (0 when not measured).
    pub rate: f32,
}
