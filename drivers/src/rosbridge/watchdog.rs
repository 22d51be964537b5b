//! What goes out on `cmd_vel`, and when. ROS base controllers expect a steady stream of
//! Twists and stop on their own only if they have a timeout configured (many do not), so we
//! keep our own watchdog: the last command is repeated every `period_s`, and a zero Twist
//! goes out once no command came for `timeout_s`. After that zero we go quiet, leaving the
//! topic to other sources (a joystick through twist_mux).

use crate::types::VelocityCommand;

/// A command from the engine, already clamped ([`VelocityCommand::clamped`]), with the driver
/// time it was sent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BaseCommand {
    Velocity(VelocityCommand),
    Stop,
}

#[derive(Debug, Clone)]
pub struct Watchdog {
    timeout_s: f64,
    period_s: f64,
    /// The command being repeated and when it was sent; `None` once stopped or timed out.
    active: Option<(VelocityCommand, f64)>,
    last_published: Option<(VelocityCommand, f64)>,
    /// Times the watchdog stopped the base because commands stopped coming.
    pub timeouts: u64,
}

impl Watchdog {
    pub fn new(timeout_s: f64, period_s: f64) -> Self {
        Self {
            timeout_s,
            period_s,
            active: None,
            last_published: None,
            timeouts: 0,
        }
    }

    /// Takes a command sent at `sent_s`; returns a Twist to publish now, if one is due.
    pub fn command(&mut self, command: BaseCommand, sent_s: f64) -> Option<VelocityCommand> {
        match command {
            BaseCommand::Stop => {
                self.active = None;
                Some(self.published(VelocityCommand::STOP, sent_s))
            }
            BaseCommand::Velocity(v) => {
                self.active = Some((v, sent_s));
                // A change goes out at once; a repeat of the same waits for the period.
                let changed = self.last_published.is_none_or(|(last, _)| last != v);
                changed.then(|| self.published(v, sent_s))
            }
        }
    }

    /// Returns a Twist to publish at `now_s`, if one is due.
    pub fn tick(&mut self, now_s: f64) -> Option<VelocityCommand> {
        let (v, sent_s) = self.active?;
        if now_s - sent_s > self.timeout_s {
            self.active = None;
            self.timeouts += 1;
            return Some(self.published(VelocityCommand::STOP, now_s));
        }
        let due = self
            .last_published
            .is_none_or(|(_, at_s)| now_s - at_s >= self.period_s);
        due.then(|| self.published(v, now_s))
    }

    /// After a (re)connection the base may have missed commands, a stop above all: the
    /// current command goes out at once, a zero Twist when there is none (or it is too old).
    pub fn connection_restarted(&mut self, now_s: f64) -> VelocityCommand {
        if self
            .active
            .is_some_and(|(_, sent_s)| now_s - sent_s > self.timeout_s)
        {
            self.active = None;
            self.timeouts += 1;
        }
        let v = self.active.map_or(VelocityCommand::STOP, |(v, _)| v);
        self.published(v, now_s)
    }

    fn published(&mut self, v: VelocityCommand, at_s: f64) -> VelocityCommand {
        self.last_published = Some((v, at_s));
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vel(linear_m_s: f64) -> VelocityCommand {
        VelocityCommand {
            linear_m_s,
            angular_rad_s: 0.0,
        }
    }

    #[test]
    fn repeats_then_times_out_once() {
        let mut w = Watchdog::new(0.5, 0.1);
        assert_eq!(
            w.command(BaseCommand::Velocity(vel(0.2)), 0.0),
            Some(vel(0.2))
        );
        assert_eq!(w.command(BaseCommand::Velocity(vel(0.2)), 0.05), None);
        assert_eq!(w.tick(0.06), None);
        assert_eq!(w.tick(0.1), Some(vel(0.2)));
        assert_eq!(w.tick(0.15), None);
        assert_eq!(w.tick(0.2), Some(vel(0.2)));
        // Last command at 0.05: the timeout falls at 0.55.
        assert_eq!(w.tick(0.54), Some(vel(0.2)));
        assert_eq!(w.tick(0.56), Some(VelocityCommand::STOP));
        assert_eq!(w.timeouts, 1);
        assert_eq!(w.tick(0.7), None);
        assert_eq!(w.tick(5.0), None);
    }

    #[test]
    fn stop_goes_out_at_once_and_ends_repeats() {
        let mut w = Watchdog::new(0.5, 0.1);
        w.command(BaseCommand::Velocity(vel(0.3)), 0.0);
        assert_eq!(
            w.command(BaseCommand::Stop, 0.01),
            Some(VelocityCommand::STOP)
        );
        assert_eq!(w.tick(0.3), None);
        assert_eq!(
            w.command(BaseCommand::Velocity(vel(0.1)), 0.31),
            Some(vel(0.1))
        );
        assert_eq!(w.connection_restarted(0.32), vel(0.1));
        assert_eq!(w.tick(0.33), None);
        // Stopped, or the command too old by now: a zero.
        assert_eq!(w.connection_restarted(2.0), VelocityCommand::STOP);
        assert_eq!(w.timeouts, 1);
        w.command(BaseCommand::Stop, 2.1);
        assert_eq!(w.connection_restarted(2.2), VelocityCommand::STOP);
    }
}
