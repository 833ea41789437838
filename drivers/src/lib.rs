//! # dynmesh-drivers
//!
//! The bridge between an experiment's schedule (light pulses, ablation,
//! drug steps) and real controllers. A [`Driver`] takes [`DeviceCommand`]s,
//! acknowledges each one, and reports what the device measured as a stream of
//! [`DeviceEvent`]s (mirroring: a controller's measured light can become a
//! stimulus of the simulation).
//!
//! This version has the trait and the [`LoopbackDriver`], a device simulator
//! that echoes every command back as a measurement; serial, Modbus and CAN
//! transports are not implemented yet.

use std::future::Future;
use std::pin::Pin;
use std::sync::Mutex;

use tokio::sync::broadcast;

mod loopback;

pub use loopback::LoopbackDriver;

/// A boxed future, so that drivers can be trait objects.
pub type DriverFuture<'a, T> = Pin<Box<dyn Future<Output = Result<T, DriverError>> + Send + 'a>>;

/// What a command asks a channel to do.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Action {
    /// Switch the channel on at `value` (e.g. light intensity, 0–1).
    On,
    /// Switch the channel off.
    Off,
    /// Set a level (e.g. a drug concentration, in the protocol's units).
    Set,
    /// A one-shot trigger (e.g. a laser ablation pulse).
    Trigger,
}

/// One timed command for a device channel.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DeviceCommand {
    /// Sequence number, unique and increasing per driver: a command is never sent twice.
    pub seq: u64,
    /// The device channel (`"led0"`, `"pump"`, `"laser"`).
    pub channel: String,
    pub action: Action,
    /// Level for `On`/`Set`; ignored otherwise.
    pub value: f64,
    /// Simulation time the command belongs to (simulation units).
    pub sim_time: f64,
}

/// The device's answer to one command.
#[derive(Debug, Clone, PartialEq)]
pub struct Ack {
    pub seq: u64,
}

/// Something the device reported (a measurement or a state change).
#[derive(Debug, Clone, PartialEq)]
pub struct DeviceEvent {
    pub channel: String,
    /// The measured level.
    pub value: f64,
    /// The command this answers, when it answers one.
    pub seq: Option<u64>,
}

/// Whether the device can be used.
#[derive(Debug, Clone, PartialEq)]
pub enum Health {
    Connected,
    Disconnected { reason: String },
}

/// Driver failures.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DriverError {
    #[error("{driver}: not connected")]
    NotConnected { driver: String },
    #[error("{driver}: command {seq} was already sent (sequence numbers must increase)")]
    Duplicate { driver: String, seq: u64 },
    #[error("{driver}: unknown channel '{channel}'")]
    UnknownChannel { driver: String, channel: String },
    #[error("{driver}: {reason}")]
    Io { driver: String, reason: String },
}

/// A stimulus/event controller.
pub trait Driver: Send + Sync {
    /// A name for logs and errors.
    fn name(&self) -> &str;
    /// Opens the transport.
    fn connect(&self) -> DriverFuture<'_, ()>;
    /// Sends one command and waits for its acknowledgement.
    fn send(&self, command: DeviceCommand) -> DriverFuture<'_, Ack>;
    /// A stream of what the device reports from now on.
    fn subscribe(&self) -> broadcast::Receiver<DeviceEvent>;
    /// Current health.
    fn health(&self) -> Health;
}

/// Guards the "never sent twice" rule shared by every driver.
#[derive(Debug, Default)]
pub struct SequenceGuard {
    last: Mutex<Option<u64>>,
}

impl SequenceGuard {
    /// Accepts `seq` if it is newer than every accepted one.
    pub fn accept(&self, driver: &str, seq: u64) -> Result<(), DriverError> {
        let mut last = match self.last.lock() {
            Ok(g) => g,
            Err(p) => p.into_inner(),
        };
        if last.is_some_and(|l| seq <= l) {
            return Err(DriverError::Duplicate { driver: driver.to_string(), seq });
        }
        *last = Some(seq);
        Ok(())
    }
}
