//! The mission thread's safety duties, each turn: the emergency stop's latch (stop first,
//! then the bookkeeping; repeated while engaged), the real robot's health (a fault holds
//! the mission, recovery releases it), and an idle robot's frames.

use std::time::Instant;

use drivers::ActuatorCommand;

use super::super::messages::EventKind;
use super::{MissionThread, ESTOP_REPEAT};

impl MissionThread {
    /// Best effort: a driver that cannot send now is down, and holds its base stopped itself.
    pub(super) fn stop_robot(&mut self) {
        let sent = self
            .driver()
            .is_some_and(|d| d.send(&ActuatorCommand::Stop).is_ok());
        // Without a robot (no mission, simulator) nothing can move: delivered.
        if sent || self.robot.is_none() {
            self.estop_latch.mark_delivered();
        }
    }

    /// Without a mission, the robot's frames are dropped; a poll error is logged once
    /// until it changes (the loop turns 100 times a second).
    pub(super) fn drain_idle(&mut self) {
        let Some(slot) = self.robot.as_mut() else {
            return;
        };
        let Some(d) = slot.idle.as_mut() else {
            return;
        };
        let mut frames = Vec::new();
        match d.poll(&mut frames) {
            Ok(()) => slot.last_error = None,
            Err(e) => {
                let message = e.to_string();
                if slot.last_error.as_deref() != Some(message.as_str()) {
                    tracing::warn!("robot {}: {message}", slot.name);
                    slot.last_error = Some(message);
                }
            }
        }
    }

    /// Engages the emergency stop the moment its latch is set, and keeps the robot stopped.
    pub(super) fn check_estop(&mut self) {
        if self.estop_latch.is_engaged() && self.last_estop_stop.is_none() {
            // The robot first; the bookkeeping and the publication after.
            self.stop_robot();
            self.last_estop_stop = Some(Instant::now());
            if let Some(m) = &mut self.mission {
                m.hold.engage_estop(&mut m.drive);
            }
            self.event(
                EventKind::EstopEngaged,
                "emergency stop: the robot is stopped and held until released".into(),
            );
            self.publish(true);
        }
        if self
            .last_estop_stop
            .is_some_and(|at| at.elapsed() >= ESTOP_REPEAT)
        {
            self.stop_robot();
            self.last_estop_stop = Some(Instant::now());
        }
    }

    /// Reads the real robot's health: a fault holds the mission (robot stopped), recovery
    /// releases it where it was.
    pub(super) fn supervise_robot(&mut self) {
        if self.robot.is_none() {
            return;
        }
        let Some(health) = self.driver().map(|d| d.health()) else {
            return;
        };
        let ok = health.is_ok();
        let reason = fault_reason(&health);
        let warnings = new_warnings(&self.robot_status.devices, &health.devices);
        self.robot_status.ok = ok;
        self.robot_status.devices = health.devices;
        for w in warnings {
            self.event(EventKind::RobotWarning, w);
        }
        let Some(m) = self
            .mission
            .as_mut()
            .filter(|m| m.hold.is_active() && m.is_real())
        else {
            return;
        };
        let event = if !ok {
            let message = format!("robot stopped, waiting for it: {reason}");
            m.hold
                .set_fault(reason, &mut m.drive)
                .then_some((EventKind::RobotFault, message))
        } else if m.hold.clear_fault(&mut m.drive) {
            let message = if m.hold.is_held() {
                "every link is up again"
            } else {
                "every link is up again: the mission goes on"
            };
            Some((EventKind::RobotRecovered, message.to_string()))
        } else {
            None
        };
        if let Some((kind, message)) = event {
            self.event(kind, message);
            self.publish(true);
        }
    }
}

/// Warnings a device reports now that it did not before (a battery gone low, fault flags
/// set): `base: battery low (11.3 V)`.
pub(super) fn new_warnings(
    before: &[drivers::DeviceHealth],
    now: &[drivers::DeviceHealth],
) -> Vec<String> {
    let warning = |d: &drivers::DeviceHealth| d.power.as_ref().and_then(|p| p.warning());
    let key = |d: &drivers::DeviceHealth| {
        d.power
            .as_ref()
            .map(|p| (p.low_battery, p.fault_flags.unwrap_or(0)))
    };
    now.iter()
        .filter_map(|d| {
            let w = warning(d)?;
            let old = before.iter().find(|b| b.device == d.device);
            (old.and_then(key) != key(d)).then(|| format!("{}: {w}", d.device))
        })
        .collect()
}

/// The devices that are not up, for the operator: `laser: silent (no scan for 0.6 s)`.
pub(super) fn fault_reason(health: &drivers::DriverHealth) -> String {
    let parts: Vec<String> = health
        .faults()
        .map(|d| {
            let state = match d.state {
                drivers::LinkState::Up => "up",
                drivers::LinkState::Connecting => "connecting",
                drivers::LinkState::Silent => "silent",
            };
            match &d.last_error {
                Some(e) => format!("{}: {state} ({e})", d.device),
                None => format!("{}: {state}", d.device),
            }
        })
        .collect();
    if parts.is_empty() {
        "no device reported".into()
    } else {
        parts.join("; ")
    }
}

#[cfg(test)]
mod tests {
    use super::new_warnings;
    use drivers::{DeviceHealth, PowerHealth};

    fn base(battery_v: f64, fault_flags: u16) -> DeviceHealth {
        DeviceHealth {
            power: Some(PowerHealth {
                battery_v,
                low_battery: battery_v < 11.5,
                charge_state: None,
                state_of_charge_pct: None,
                temperature_c: None,
                fault_flags: Some(fault_flags),
            }),
            ..DeviceHealth::up("base")
        }
    }

    /// A low battery is an operator event, once, when it goes low (not with every SIP).
    #[test]
    fn a_battery_going_low_is_one_warning_event() {
        assert!(new_warnings(&[], &[base(12.5, 0)]).is_empty());
        assert_eq!(
            new_warnings(&[base(12.5, 0)], &[base(11.3, 0)]),
            ["base: battery low (11.3 V)"]
        );
        assert!(new_warnings(&[base(11.3, 0)], &[base(11.2, 0)]).is_empty());
        assert_eq!(
            new_warnings(&[base(11.2, 0)], &[base(11.2, 0x10)]),
            ["base: battery low (11.2 V), fault flags 0x0010"]
        );
        assert!(new_warnings(&[base(11.2, 0x10)], &[base(12.6, 0)]).is_empty());
    }
}
