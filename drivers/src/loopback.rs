//! A device simulator: it acknowledges every command and reports the
//! commanded level back as its measurement.

use std::collections::BTreeSet;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use tokio::sync::broadcast;

use crate::{Ack, Action, DeviceCommand, DeviceEvent, Driver, DriverError, DriverFuture, Health, SequenceGuard};

/// Loopback driver over a fixed set of channels.
pub struct LoopbackDriver {
    name: String,
    channels: BTreeSet<String>,
    connected: AtomicBool,
    guard: SequenceGuard,
    sent: Mutex<Vec<DeviceCommand>>,
    events: broadcast::Sender<DeviceEvent>,
}

impl LoopbackDriver {
    /// A loopback device with the given channel names.
    pub fn new(name: &str, channels: &[&str]) -> Self {
        let (events, _) = broadcast::channel(1024);
        Self {
            name: name.to_string(),
            channels: channels.iter().map(|c| c.to_string()).collect(),
            connected: AtomicBool::new(false),
            guard: SequenceGuard::default(),
            sent: Mutex::new(Vec::new()),
            events,
        }
    }

    /// Every command accepted so far, in order.
    pub fn sent(&self) -> Vec<DeviceCommand> {
        match self.sent.lock() {
            Ok(g) => g.clone(),
            Err(p) => p.into_inner().clone(),
        }
    }

    /// Simulates a cable pull.
    pub fn disconnect(&self) {
        self.connected.store(false, Ordering::SeqCst);
    }
}

impl Driver for LoopbackDriver {
    fn name(&self) -> &str {
        &self.name
    }

    fn connect(&self) -> DriverFuture<'_, ()> {
        Box::pin(async move {
            self.connected.store(true, Ordering::SeqCst);
            Ok(())
        })
    }

    fn send(&self, command: DeviceCommand) -> DriverFuture<'_, Ack> {
        Box::pin(async move {
            if !self.connected.load(Ordering::SeqCst) {
                return Err(DriverError::NotConnected { driver: self.name.clone() });
            }
            if !self.channels.contains(&command.channel) {
                return Err(DriverError::UnknownChannel { driver: self.name.clone(), channel: command.channel });
            }
            self.guard.accept(&self.name, command.seq)?;
            let value = match command.action {
                Action::On | Action::Set => command.value,
                Action::Off => 0.0,
                Action::Trigger => 1.0,
            };
            let seq = command.seq;
            let channel = command.channel.clone();
            match self.sent.lock() {
                Ok(mut g) => g.push(command),
                Err(p) => p.into_inner().push(command),
            }
            // No subscriber is fine: a measurement nobody reads is dropped.
            let _ = self.events.send(DeviceEvent { channel, value, seq: Some(seq) });
            Ok(Ack { seq })
        })
    }

    fn subscribe(&self) -> broadcast::Receiver<DeviceEvent> {
        self.events.subscribe()
    }

    fn health(&self) -> Health {
        if self.connected.load(Ordering::SeqCst) {
            Health::Connected
        } else {
            Health::Disconnected { reason: "not connected".into() }
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn cmd(seq: u64, channel: &str, action: Action, value: f64) -> DeviceCommand {
        DeviceCommand { seq, channel: channel.into(), action, value, sim_time: seq as f64 * 0.1 }
    }

    #[tokio::test]
    async fn echoes_commands_and_never_accepts_one_twice() {
        let d = LoopbackDriver::new("loop", &["led0", "laser"]);
        assert!(matches!(d.send(cmd(1, "led0", Action::On, 0.5)).await, Err(DriverError::NotConnected { .. })));
        d.connect().await.unwrap();
        assert_eq!(d.health(), Health::Connected);
        let mut rx = d.subscribe();
        assert_eq!(d.send(cmd(1, "led0", Action::On, 0.5)).await.unwrap(), Ack { seq: 1 });
        assert_eq!(rx.recv().await.unwrap(), DeviceEvent { channel: "led0".into(), value: 0.5, seq: Some(1) });
        d.send(cmd(2, "laser", Action::Trigger, 0.0)).await.unwrap();
        assert_eq!(rx.recv().await.unwrap().value, 1.0);
        assert!(matches!(d.send(cmd(2, "led0", Action::Off, 0.0)).await, Err(DriverError::Duplicate { seq: 2, .. })));
        assert!(matches!(d.send(cmd(3, "pump", Action::Set, 1.0)).await, Err(DriverError::UnknownChannel { .. })));
        d.send(cmd(3, "led0", Action::Off, 0.0)).await.unwrap();
        assert_eq!(rx.recv().await.unwrap().value, 0.0);
        assert_eq!(d.sent().iter().map(|c| c.seq).collect::<Vec<_>>(), vec![1, 2, 3]);
        d.disconnect();
        assert!(matches!(d.health(), Health::Disconnected { .. }));
    }
}
