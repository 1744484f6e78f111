//! Typed ports: the only way the rest of longwall sends or receives on iceoryx2. Each wraps one
//! iceoryx2 publisher or subscriber and turns its errors into [`WireError`], so callers never
//! see an iceoryx2 type.

use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;

use crate::error::WireError;
use crate::messages::{Command, Estimate, Expect, Measurement};

fn connect(port: &impl UpdateConnections, service: &str) -> Result<(), WireError> {
    port.update_connections()
        .map_err(|e| failed("update connections", service, e))
}

fn failed<E: core::fmt::Debug>(what: &'static str, service: &str, e: E) -> WireError {
    WireError::Iceoryx {
        what,
        service: service.to_owned(),
        detail: format!("{e:?}"),
    }
}

/// A publisher of one message type on one service.
#[derive(Debug)]
pub struct Sender<T: core::fmt::Debug + ZeroCopySend + 'static> {
    publisher: Publisher<ipc::Service, T, ()>,
    service: String,
}

/// A subscriber of one message type on one service.
#[derive(Debug)]
pub struct Receiver<T: core::fmt::Debug + ZeroCopySend + 'static> {
    subscriber: Subscriber<ipc::Service, T, ()>,
    service: String,
}

impl<T: core::fmt::Debug + Copy + ZeroCopySend + 'static> Sender<T> {
    pub(crate) fn new(publisher: Publisher<ipc::Service, T, ()>, service: String) -> Self {
        Self { publisher, service }
    }

    pub fn send(&self, message: T) -> Result<(), WireError> {
        self.publisher
            .send_copy(message)
            .map(|_| ())
            .map_err(|e| failed("send", &self.service, e))
    }

    /// Connect the subscribers that came since the last send now, not at the next send: a late
    /// one gets the kept sample (history) at once, and the first send of a tick costs no more
    /// than any other (see [`Receiver::connect_now`]).
    pub fn connect_now(&self) -> Result<(), WireError> {
        connect(&self.publisher, &self.service)
    }
}

impl<T: core::fmt::Debug + Copy + ZeroCopySend + 'static> Receiver<T> {
    pub(crate) fn new(subscriber: Subscriber<ipc::Service, T, ()>, service: String) -> Self {
        Self {
            subscriber,
            service,
        }
    }

    /// Connect to the publishers there are now, not at the first receive. A port's first
    /// connection maps the other side's segments; a face connects every port before its first
    /// tick, which it would otherwise pay for (tens of ms with hundreds of processes).
    pub fn connect_now(&self) -> Result<(), WireError> {
        connect(&self.subscriber, &self.service)
    }

    /// The next buffered message, if any.
    pub fn receive(&self) -> Result<Option<T>, WireError> {
        self.subscriber
            .receive()
            .map(|s| s.map(|sample| *sample))
            .map_err(|e| failed("receive", &self.service, e))
    }
}

pub type CommandSender = Sender<Command>;
pub type CommandReceiver = Receiver<Command>;

/// The plant's publisher of the tick's measurement slice (one entry per support).
#[derive(Debug)]
pub struct MeasurementSender {
    publisher: Publisher<ipc::Service, [Measurement], ()>,
    service: String,
    supports: usize,
}

impl MeasurementSender {
    pub(crate) fn new(
        publisher: Publisher<ipc::Service, [Measurement], ()>,
        service: String,
        supports: usize,
    ) -> Self {
        Self {
            publisher,
            service,
            supports,
        }
    }

    /// See [`Sender::connect_now`].
    pub fn connect_now(&self) -> Result<(), WireError> {
        connect(&self.publisher, &self.service)
    }

    /// Publish one slice, entry j being `entry(j)`.
    pub fn send(&self, entry: impl FnMut(usize) -> Measurement) -> Result<(), WireError> {
        let sample = self
            .publisher
            .loan_slice_uninit(self.supports)
            .map_err(|e| failed("loan", &self.service, e))?;
        sample
            .write_from_fn(entry)
            .send()
            .map(|_| ())
            .map_err(|e| failed("send", &self.service, e))
    }
}

/// A support's (or a monitor's) subscriber of the measurement slices.
#[derive(Debug)]
pub struct MeasurementReceiver {
    subscriber: Subscriber<ipc::Service, [Measurement], ()>,
    service: String,
}

impl MeasurementReceiver {
    pub(crate) fn new(
        subscriber: Subscriber<ipc::Service, [Measurement], ()>,
        service: String,
    ) -> Self {
        Self {
            subscriber,
            service,
        }
    }

    /// See [`Receiver::connect_now`].
    pub fn connect_now(&self) -> Result<(), WireError> {
        connect(&self.subscriber, &self.service)
    }

    /// Drain every buffered slice; the newest one whole, if any came.
    pub fn latest_slice(&self) -> Result<Option<Vec<Measurement>>, WireError> {
        let mut newest = None;
        while let Some(sample) = self
            .subscriber
            .receive()
            .map_err(|e| failed("receive", &self.service, e))?
        {
            newest = Some(sample.payload().to_vec());
        }
        Ok(newest)
    }

    /// Drain every buffered slice; from the newest, `support`'s entry and its neighbours'
    /// estimates, if any came. Only those three entries are read, in place.
    pub fn latest(&self, support: usize) -> Result<Option<Reading>, WireError> {
        let mut newest = None;
        while let Some(sample) = self
            .subscriber
            .receive()
            .map_err(|e| failed("receive", &self.service, e))?
        {
            let entries = sample.payload();
            if let Some(m) = entries.get(support) {
                let around = |i: Option<usize>| i.and_then(|i| entries.get(i)?.previous());
                newest = Some(Reading {
                    measurement: *m,
                    neighbours: [around(support.checked_sub(1)), around(Some(support + 1))],
                });
            }
        }
        Ok(newest)
    }
}

/// What a support reads of one tick's slice: its own entry, and the estimates the plant holds
/// of its previous and next neighbour (None at the face's ends or when it holds none).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reading {
    pub measurement: Measurement,
    pub neighbours: [Option<Estimate>; 2],
}

impl Reading {
    /// The neighbours' estimates of `tick` of this run, as the controller takes them; one the
    /// plant did not take in time (an older tick) is stale: None.
    pub fn neighbours_of(
        &self,
        tick: u64,
        expect: Expect,
    ) -> [Option<control::NeighbourEstimate>; 2] {
        self.neighbours.map(|e| {
            e.filter(|e| e.header.tick == tick && e.header.check(expect).is_ok())
                .map(|e| e.neighbour())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::messages::{Header, Planning};

    const EXPECT: Expect = Expect {
        fingerprint: 7,
        run: 99,
    };

    fn estimate(support: usize, run: u64, tick: u64) -> Estimate {
        let out = control::ControlOutput {
            active: true,
            ..control::ControlOutput::default()
        };
        let header = Header::new(support, 7, run, tick, tick as f64 * 1e-3);
        Command::new(header, &out, &Planning::default(), None, false).estimate()
    }

    #[test]
    fn a_neighbour_counts_only_with_its_estimate_of_the_tick_asked_for_and_of_this_run() {
        let reading = |previous: Option<Estimate>, next: Option<Estimate>| Reading {
            measurement: Measurement::new(Header::new(3, 7, 99, 6, 0.006), 0.1, 0.0, 0, None),
            neighbours: [previous, next],
        };
        let both = reading(Some(estimate(2, 99, 5)), Some(estimate(4, 99, 5)));
        let [p, n] = both.neighbours_of(5, EXPECT);
        assert!(p.is_some_and(|p| p.active) && n.is_some_and(|n| n.t_s == 0.005));
        let stale = reading(Some(estimate(2, 99, 4)), Some(estimate(4, 98, 5)));
        assert_eq!(
            stale.neighbours_of(5, EXPECT),
            [None, None],
            "an older tick is stale, another run's is refused"
        );
        assert_eq!(reading(None, None).neighbours_of(5, EXPECT), [None, None]);
    }
}
