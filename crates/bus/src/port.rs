//! What a node's ports are, whatever carries them: the trigger of an input and the four port
//! traits the backends (`memory` for LockStep, `shm` for Realtime) implement. Below `node`, so
//! neither backend depends on the node abstraction nor on an executor.

use crate::BusError;
use robotx_msgs::Stamp;
use std::any::Any;
use std::time::Duration;

/// When a subscription wakes its node.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Trigger {
    /// Never: the node reads it on its own ticks.
    Poll,
    /// On every arrival.
    Wake,
    /// On every arrival, and with [`TickCause::InputTimeout`] when it stays silent this long.
    WakeWithin(Duration),
    /// Not on arrival, but with [`TickCause::InputTimeout`] when it stays silent this long.
    Watch(Duration),
}

impl Trigger {
    pub(crate) fn wakes(self) -> bool {
        matches!(self, Trigger::Wake | Trigger::WakeWithin(_))
    }
    pub(crate) fn timeout(self) -> Option<Duration> {
        match self {
            Trigger::WakeWithin(d) | Trigger::Watch(d) => Some(d),
            _ => None,
        }
    }
}

/// A backend's receiving end of a fixed-size topic.
pub(crate) trait InPort<M>: Any {
    fn drain(&mut self, f: &mut dyn FnMut(&M)) -> Result<usize, BusError>;
    /// Messages lost (overwritten in a full queue) since the last call.
    fn take_missed(&mut self) -> u64;
}
/// A backend's sending end of a fixed-size topic.
pub(crate) trait OutPort<M>: Any {
    fn send(&mut self, now: Stamp, m: &M) -> Result<(), BusError>;
}
/// A backend's receiving end of a slice topic.
pub(crate) trait SliceInPort<H, E>: Any {
    fn drain(&mut self, f: &mut dyn FnMut(&H, &[E])) -> Result<usize, BusError>;
    /// Samples lost since the last call.
    fn take_missed(&mut self) -> u64;
}
/// A backend's sending end of a slice topic.
pub(crate) trait SliceOutPort<H, E>: Any {
    fn send_with(&mut self, now: Stamp, h: &H, len: usize, fill: &mut dyn FnMut(&mut [E])) -> Result<(), BusError>;
    /// The open loan, `len` zeroed elements loaned when none is open; it stays open across
    /// ticks until [`Self::send_loan`].
    fn loan(&mut self, len: usize) -> Result<&mut [E], BusError>;
    /// Sends the open loan's first `len` elements (subscribers see those only).
    fn send_loan(&mut self, now: Stamp, h: &H, len: usize) -> Result<(), BusError>;
}
