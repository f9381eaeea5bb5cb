//! The ports Realtime hands its nodes: iceoryx2 publishers and subscribers through [`Bus`], and
//! the listeners that wake a node's WaitSet for its waking inputs.

use crate::BusError;
use crate::ipc::{Bus, Publisher, SlicePublisher, SliceSubscriber, Subscriber};
use crate::port::{InPort, OutPort, SliceInPort, SliceOutPort, Trigger};
use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::*;
use robotx_msgs::{SliceTopic, Stamp, Topic};
use std::any::Any;

/// A Realtime thread's ports.
pub struct IpcPorts {
    pub(crate) bus: Bus,
    pub(crate) listeners: Vec<(usize, Listener<ipc::Service>, Trigger)>,
}

impl IpcPorts {
    fn listen(&mut self, port: usize, topic: &str, trig: Trigger) -> Result<(), BusError> {
        if trig != Trigger::Poll {
            let l = self.bus.listener(topic)?;
            self.listeners.push((port, l, trig));
        }
        Ok(())
    }

    pub(crate) fn fixed_in<T: Topic>(&mut self, port: usize, trig: Trigger) -> Result<Box<dyn Any>, BusError> {
        let sub = self.bus.subscriber::<T>()?;
        self.listen(port, T::NAME, trig)?;
        let p: Box<dyn InPort<T::Msg>> = Box::new(IpcIn::<T> { sub, reported: 0 });
        Ok(Box::new(p))
    }

    pub(crate) fn fixed_out<T: Topic>(&mut self) -> Result<Box<dyn Any>, BusError> {
        let p: Box<dyn OutPort<T::Msg>> = Box::new(IpcOut::<T>(self.bus.publisher::<T>(true)?));
        Ok(Box::new(p))
    }

    pub(crate) fn slice_in<T: SliceTopic>(&mut self, port: usize, trig: Trigger) -> Result<Box<dyn Any>, BusError> {
        let sub = self.bus.slice_subscriber::<T>()?;
        self.listen(port, T::NAME, trig)?;
        let p: Box<dyn SliceInPort<T::Meta, T::Elem>> = Box::new(IpcSliceIn::<T> { sub, reported: 0 });
        Ok(Box::new(p))
    }

    pub(crate) fn slice_out<T: SliceTopic>(&mut self) -> Result<Box<dyn Any>, BusError> {
        let p: Box<dyn SliceOutPort<T::Meta, T::Elem>> =
            Box::new(IpcSliceOut::<T>(self.bus.slice_publisher::<T>(true)?));
        Ok(Box::new(p))
    }
}

struct IpcIn<T: Topic> {
    sub: Subscriber<T>,
    reported: u64,
}
impl<T: Topic> InPort<T::Msg> for IpcIn<T> {
    fn drain(&mut self, f: &mut dyn FnMut(&T::Msg)) -> Result<usize, BusError> {
        self.sub.drain_with_envelope(|_, m| f(m))
    }
    fn take_missed(&mut self) -> u64 {
        let m = self.sub.missed();
        let d = m - self.reported;
        self.reported = m;
        d
    }
}

struct IpcOut<T: Topic>(Publisher<T>);
impl<T: Topic> OutPort<T::Msg> for IpcOut<T> {
    fn send(&mut self, now: Stamp, m: &T::Msg) -> Result<(), BusError> {
        self.0.send(now, m)
    }
}

struct IpcSliceIn<T: SliceTopic> {
    sub: SliceSubscriber<T>,
    reported: u64,
}
impl<T: SliceTopic> SliceInPort<T::Meta, T::Elem> for IpcSliceIn<T> {
    fn drain(&mut self, f: &mut dyn FnMut(&T::Meta, &[T::Elem])) -> Result<usize, BusError> {
        self.sub.drain_with_envelope(|_, h, d| f(h, d))
    }
    fn take_missed(&mut self) -> u64 {
        let m = self.sub.missed();
        let d = m - self.reported;
        self.reported = m;
        d
    }
}

struct IpcSliceOut<T: SliceTopic>(SlicePublisher<T>);
impl<T: SliceTopic> SliceOutPort<T::Meta, T::Elem> for IpcSliceOut<T> {
    fn send_with(
        &mut self,
        now: Stamp,
        h: &T::Meta,
        len: usize,
        fill: &mut dyn FnMut(&mut [T::Elem]),
    ) -> Result<(), BusError> {
        self.0.send_with(now, h, len, fill)
    }
    fn loan(&mut self, len: usize) -> Result<&mut [T::Elem], BusError> {
        self.0.open_loan(len)
    }
    fn send_loan(&mut self, now: Stamp, h: &T::Meta, len: usize) -> Result<(), BusError> {
        self.0.send_open(now, h, len)
    }
}
