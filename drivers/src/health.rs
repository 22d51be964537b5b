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
