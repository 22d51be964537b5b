//! The base thread: P2OS handshake, velocity commands with our own watchdog, PULSE
//! keep-alive, motor SIPs to odometry.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::Receiver;
use std::sync::Arc;

use super::config::BaseConfig;
use super::device::{run_device, DeviceContext, End, Event, HealthCell, Retry, Silence};
use super::link::Link;
use super::p2os::sip_extras::charge_state_name;
use super::p2os::{BaseModel, Command, Decoder, MotorSip, OdometryTracker, SyncReply};
use crate::health::{LinkState, PowerHealth};
use crate::types::VelocityCommand;

/// What the driver sends the base thread.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BaseCommand {
    /// Already clamped to the limits.
    Velocity(VelocityCommand),
    Stop,
}

/// What the base thread receives: commands through a bounded channel, and a flag for the
/// one command that must never be lost, a `Stop` that found the channel full.
#[derive(Debug)]
pub struct BaseInbox {
    pub commands: Receiver<BaseCommand>,
    pub stop_overflow: Arc<AtomicBool>,
}

impl BaseInbox {
    /// The commands that arrived, oldest first, the overflowed `Stop` last (it was sent
    /// when the channel was full, so after everything in it).
    fn drain(&self) -> impl Iterator<Item = BaseCommand> + '_ {
        let stop = || {
            self.stop_overflow
                .swap(false, Ordering::Relaxed)
                .then_some(BaseCommand::Stop)
        };
        self.commands
            .try_iter()
            .chain(std::iter::from_fn(stop).take(1))
    }
}

/// Time between velocity commands while connected (P2OS reads them at 10 Hz).
const COMMAND_PERIOD_S: f64 = 0.1;

struct Base<'a> {
    ctx: &'a DeviceContext,
    config: &'a BaseConfig,
    inbox: &'a BaseInbox,
    /// The other devices: while any is down the base is held stopped.
    others: &'a [Arc<HealthCell>],
    command_timeout_s: f64,
    target: VelocityCommand,
    target_at_s: f64,
    odometry: OdometryTracker,
    /// A SIP cut inside its optional fields was noted (once a driver run).
    noted_cut: bool,
}

pub fn run(
    ctx: DeviceContext,
    config: BaseConfig,
    inbox: BaseInbox,
    others: Vec<Arc<HealthCell>>,
    command_timeout_s: f64,
) {
    let mut base = Base {
        ctx: &ctx,
        config: &config,
        inbox: &inbox,
        others: &others,
        command_timeout_s,
        target: VelocityCommand::STOP,
        target_at_s: f64::NEG_INFINITY,
        odometry: OdometryTracker::new(config.model.factors()),
        noted_cut: false,
    };
    let idle_health = ctx.health.clone();
    let idle_inbox = &inbox;
    run_device(
        &ctx,
        &config.link,
        |link, retry| base.session(link, retry),
        || {
            // Link down: nothing reaches the robot. Its own watchdog stops it about 2 s after
            // our last packet; say so rather than pretend a stop was sent.
            for c in idle_inbox.drain() {
                if c == BaseCommand::Stop {
                    idle_health.note(format!(
                        "base {}: link down, stop not sent (P2OS stops on its own watchdog)",
                        config.link
                    ));
                }
            }
        },
    );
}

impl Base<'_> {
    fn drain_commands(&mut self, now_s: f64) {
        for c in self.inbox.drain() {
            self.target = match c {
                BaseCommand::Velocity(v) => v,
                BaseCommand::Stop => VelocityCommand::STOP,
            };
            self.target_at_s = now_s;
        }
    }

    /// The velocity to send now: zero when commands stopped coming, or any device (this base
    /// too: silent means no odometry) is not up.
    fn effective(&self, now_s: f64) -> VelocityCommand {
        let fresh = now_s - self.target_at_s <= self.command_timeout_s;
        let all_up = self.ctx.health.state() == LinkState::Up
            && self.others.iter().all(|h| h.state() == LinkState::Up);
        if fresh && all_up {
            self.target
        } else {
            VelocityCommand::STOP
        }
    }

    /// Battery, charge, temperature and fault flags into the base's health; a SIP whose
    /// optional fields were cut short is noted once (the fields before the cut are used).
    fn report_power(&mut self, sip: &MotorSip) {
        let x = &sip.extras;
        if let Some(field) = x.cut.filter(|_| !self.noted_cut) {
            self.noted_cut = true;
            self.ctx.health.note(format!(
                "base {}: SIP ends inside its {field} field; the fields before it are used",
                self.config.link
            ));
        }
        // The two-byte battery of newer firmware, else the SIP's own byte; both 0.1 V.
        let battery_v = f64::from(x.battery_dv.unwrap_or(u16::from(sip.battery_dv))) / 10.0;
        self.ctx.health.set_power(PowerHealth {
            battery_v,
            low_battery: battery_v < self.config.low_battery_v,
            charge_state: x.charge_state.map(|c| charge_state_name(c).to_string()),
            // ARIA takes a state of charge only once it is above 0.
            state_of_charge_pct: x.state_of_charge_pct.filter(|&p| p > 0).map(f64::from),
            temperature_c: x.temperature_c.map(f64::from),
            fault_flags: x.fault_flags,
        });
    }

    fn send(link: &mut Link, c: Command) -> Result<(), End> {
        link.write_all(&c.encode())
            .map_err(|e| End::Fault(e.to_string()))
    }

    fn send_velocity(link: &mut Link, v: VelocityCommand) -> Result<(), End> {
        // Within i16 after clamping to the limits; saturate anyway.
        let mm_s = (v.linear_m_s * 1000.0).round().clamp(-32767.0, 32767.0) as i16;
        let deg_s = v
            .angular_rad_s
            .to_degrees()
            .round()
            .clamp(-32767.0, 32767.0) as i16;
        Self::send(link, Command::Vel { mm_s })?;
        Self::send(link, Command::Rvel { deg_s })
    }

    /// Reads until `want` accepts a packet or the handshake time is up.
    fn expect<T>(
        &mut self,
        link: &mut Link,
        decoder: &mut Decoder,
        what: &str,
        mut want: impl FnMut(&[u8]) -> Option<T>,
    ) -> Result<T, End> {
        let deadline = self.ctx.clock.now_s() + self.ctx.backoff.handshake_timeout_s;
        let mut buf = [0u8; 512];
        while self.ctx.clock.now_s() < deadline {
            if self.ctx.stopping() {
                return Err(End::Stopped);
            }
            self.drain_commands(self.ctx.clock.now_s());
            let n = link.read(&mut buf).map_err(|e| End::Fault(e.to_string()))?;
            decoder.push(&buf[..n]);
            while let Some(p) = decoder.next_packet() {
                if let Some(t) = want(&p) {
                    return Ok(t);
                }
            }
        }
        Err(End::Fault(format!("no reply to {what} (handshake)")))
    }

    fn handshake(&mut self, link: &mut Link, decoder: &mut Decoder) -> Result<(), End> {
        // A robot left open by an earlier client sends SIPs instead of echoing; CLOSE first.
        Self::send(link, Command::Close)?;
        for (cmd, code) in [(Command::Sync0, 0u8), (Command::Sync1, 1)] {
            Self::send(link, cmd)?;
            self.expect(link, decoder, &format!("{cmd:?}"), |p| {
                (p == [code]).then_some(())
            })?;
        }
        Self::send(link, Command::Sync2)?;
        let reply = self.expect(link, decoder, "Sync2", SyncReply::parse)?;
        if BaseModel::from_subtype(&reply.subtype) != Some(self.config.model) {
            self.ctx.health.note(format!(
                "base {}: robot says it is {:?} {:?}, configured as {}; using the configured units",
                self.config.link,
                reply.name,
                reply.subtype,
                self.config.model.subtype()
            ));
        }
        Self::send(link, Command::Open)?;
        Self::send(link, Command::Pulse)?;
        Self::send(link, Command::Enable(true))?;
        Self::send_velocity(link, VelocityCommand::STOP)
    }

    fn session(&mut self, link: &mut Link, retry: &mut Retry) -> End {
        let mut decoder = Decoder::default();
        if let Err(end) = self.handshake(link, &mut decoder) {
            return end;
        }
        retry.reset();
        self.odometry.reconnect();
        match self.connected(link, &mut decoder) {
            Ok(()) => {
                // Stopping: leave the robot stopped with motors off and the connection closed.
                let _ = Self::send_velocity(link, VelocityCommand::STOP);
                let _ = Self::send(link, Command::Enable(false));
                let _ = Self::send(link, Command::Close);
                End::Stopped
            }
            Err(end) => end,
        }
    }

    fn connected(&mut self, link: &mut Link, decoder: &mut Decoder) -> Result<(), End> {
        let clock = self.ctx.clock;
        let mut silence = Silence {
            last_data_s: clock.now_s(),
            timeout_s: self.config.silent_timeout_s,
        };
        let mut sent = VelocityCommand::STOP;
        let mut next_command_s = 0.0;
        let mut next_pulse_s = 0.0;
        let mut faults_seen = decoder.faults();
        let mut buf = [0u8; 1024];
        while !self.ctx.stopping() {
            let now_s = clock.now_s();
            self.drain_commands(now_s);
            let v = self.effective(now_s);
            if v != sent || now_s >= next_command_s {
                Self::send_velocity(link, v)?;
                sent = v;
                next_command_s = now_s + COMMAND_PERIOD_S;
            }
            if now_s >= next_pulse_s {
                Self::send(link, Command::Pulse)?;
                next_pulse_s = now_s + self.config.pulse_period_s;
            }
            let n = link.read(&mut buf).map_err(|e| End::Fault(e.to_string()))?;
            decoder.push(&buf[..n]);
            while let Some(p) = decoder.next_packet() {
                match MotorSip::parse(&p) {
                    Ok(Some(sip)) => {
                        let stamp_s = clock.now_s();
                        silence.last_data_s = stamp_s;
                        if self.ctx.health.state() != LinkState::Up {
                            self.ctx.health.set_up();
                        }
                        self.report_power(&sip);
                        self.ctx
                            .emit(Event::Odometry(self.odometry.update(&sip, stamp_s)));
                    }
                    Ok(None) => {}
                    Err(e) => self
                        .ctx
                        .health
                        .note(format!("base {}: {e}", self.config.link)),
                }
            }
            if decoder.faults() > faults_seen {
                faults_seen = decoder.faults();
                self.ctx.health.note(format!(
                    "base {}: corrupt packets skipped ({faults_seen} so far)",
                    self.config.link
                ));
            }
            let quiet_s = silence.silent_for_s(clock.now_s());
            if quiet_s > silence.timeout_s * Silence::RECONNECT_FACTOR {
                return Err(End::Fault(format!(
                    "no SIP for {quiet_s:.1} s, reconnecting"
                )));
            }
            if quiet_s > silence.timeout_s && self.ctx.health.state() == LinkState::Up {
                self.ctx.health.fault(
                    LinkState::Silent,
                    format!("base {}: no SIP for {quiet_s:.1} s", self.config.link),
                );
            }
        }
        Ok(())
    }
}
