//! How a driver's links stand. A real robot loses a link now and then (a cable, a Wi-Fi
//! drop, a sensor that goes silent); the driver reports it here instead of failing, keeps
//! reconnecting on its own, and the mission pauses until every link is up again.

use serde::{Deserialize, Serialize};

/// State of one link (a serial port, a TCP connection, a WebSocket).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LinkState {
    /// Connected and data arriving.
    Up,
    /// Not yet connected, or reconnecting after a fault (with backoff).
    Connecting,
    /// Connected, but the device stopped sending (silent for longer than its timeout).
    Silent,
}

/// One device of a robot: `base`, `laser`, `head`, `camera`, `rosbridge`, ...
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DeviceHealth {
    pub device: String,
    pub state: LinkState,
    /// The last fault, worded for an operator ("laser 10.0.0.3:2112: connection refused").
    pub last_error: Option<String>,
    /// Connection attempts since the link was last up.
    pub reconnect_attempts: u32,
    /// Faults seen since the driver started (dropped links, corrupt packets, silences).
    pub faults: u64,
    /// For a device whose frames are processed on their way in (the camera's recogniser):
    /// how many arrived, were used and were dropped, so that an operator can see a
    /// recogniser that cannot keep up.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frames: Option<FrameCounts>,
    /// For a base whose firmware reports them (P2OS SIP fields of newer firmware): battery,
    /// charge, temperature, fault flags.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub power: Option<PowerHealth>,
}

/// A base's power and faults as its firmware reports them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PowerHealth {
    pub battery_v: f64,
    /// Below the configured low-battery voltage (or state of charge): an operator event.
    pub low_battery: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub charge_state: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub state_of_charge_pct: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub temperature_c: Option<f64>,
    /// The firmware's fault flags word (0: none), where it sends one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fault_flags: Option<u16>,
}

impl PowerHealth {
    /// What an operator must hear of: a low battery, fault flags set.
    pub fn warning(&self) -> Option<String> {
        let mut parts = Vec::new();
        if self.low_battery {
            parts.push(format!("battery low ({:.1} V)", self.battery_v));
        }
        if let Some(f) = self.fault_flags.filter(|&f| f != 0) {
            parts.push(format!("fault flags {f:#06x}"));
        }
        (!parts.is_empty()).then(|| parts.join(", "))
    }
}

/// Frames of one device since it was attached.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct FrameCounts {
    pub received: u64,
    pub used: u64,
    /// Left out by design (a configured rate).
    pub skipped: u64,
    /// Lost: the processing was busy, the frame could not be placed, or it failed.
    pub dropped: u64,
}

impl DeviceHealth {
    pub fn up(device: impl Into<String>) -> Self {
        Self {
            device: device.into(),
            state: LinkState::Up,
            last_error: None,
            reconnect_attempts: 0,
            faults: 0,
            frames: None,
            power: None,
        }
    }
}

/// Every device of a robot. The robot is usable only when all are [`LinkState::Up`].
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DriverHealth {
    pub devices: Vec<DeviceHealth>,
}

impl DriverHealth {
    pub fn is_ok(&self) -> bool {
        self.devices.iter().all(|d| d.state == LinkState::Up)
    }

    /// The devices that are not up, for a pause reason ("laser: silent for 0.6 s").
    pub fn faults(&self) -> impl Iterator<Item = &DeviceHealth> {
        self.devices.iter().filter(|d| d.state != LinkState::Up)
    }
}
