//! The rosbridge v2 client: one std thread that owns the WebSocket (blocking tungstenite
//! with a short read timeout, so the crate needs no async runtime), subscribes, decodes,
//! runs the `cmd_vel` watchdog, pings a quiet link and reconnects with backoff. It talks to
//! the driver through a bounded channel (frames in), a [`Mailbox`] (commands out) and the
//! shared [`LinkReport`].

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{SyncSender, TrySendError};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::Duration;

use serde_json::Value;
use tungstenite::Message;

use super::clock::DriverClock;
use super::config::RosbridgeConfig;
use super::connection::{self, Socket};
use super::fragments::Reassembler;
use super::inbound::{Decoder, Inbound};
use super::link_report::LinkReport;
use super::messages;
use super::protocol::{parse_incoming, Incoming, Outgoing};
use super::watchdog::{BaseCommand, Watchdog};
use crate::types::VelocityCommand;

/// How long one read waits: the loop's tick, so commands go out within this.
const READ_TICK: Duration = Duration::from_millis(10);
/// Frames read per tick at most, so a flood cannot starve the watchdog.
const READS_PER_TICK: usize = 200;

/// The newest commands from the driver, already clamped, for the client thread to take. A
/// slot rather than a queue: only the newest command matters, and a client busy connecting
/// (seconds, at worst) can then neither block the driver nor make it fail.
#[derive(Debug, Default)]
pub struct Mailbox {
    /// With the driver time it was sent.
    pub base: Option<(BaseCommand, f64)>,
    /// A target pan angle for the head, sent on `pan_command_topic`.
    pub pan_rad: Option<f64>,
}

/// Locks a mutex; a poisoned one (a panic elsewhere, which we do not expect) still holds
/// usable data.
pub fn lock<T>(mutex: &Mutex<T>) -> MutexGuard<'_, T> {
    mutex.lock().unwrap_or_else(|e| e.into_inner())
}

/// What the thread needs; moved into it.
pub struct Context {
    pub config: RosbridgeConfig,
    pub clock: DriverClock,
    pub report: Arc<Mutex<LinkReport>>,
    pub inbound: SyncSender<Inbound>,
    pub mailbox: Arc<Mutex<Mailbox>>,
    pub stop: Arc<AtomicBool>,
}

/// The running client; dropping it ends the thread (publishing a last zero Twist).
#[derive(Debug)]
pub struct ClientThread {
    stop: Arc<AtomicBool>,
    handle: Option<JoinHandle<()>>,
}

impl ClientThread {
    pub fn spawn(context: Context) -> std::io::Result<Self> {
        let stop = context.stop.clone();
        let handle = std::thread::Builder::new()
            .name("rosbridge".into())
            .spawn(move || Client::new(context).run())?;
        Ok(Self {
            stop,
            handle: Some(handle),
        })
    }
}

impl Drop for ClientThread {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

enum Ended {
    Stopped,
    Failed(String),
}

struct Client {
    cx: Context,
    watchdog: Watchdog,
    decoder: Decoder,
    /// Messages the server cut into `fragment`s, being put back together (bounded).
    fragments: Reassembler,
    /// The head's last target, sent again on every connection.
    pan_target_rad: Option<f64>,
}

impl Client {
    fn new(cx: Context) -> Self {
        let c = &cx.config;
        Self {
            watchdog: Watchdog::new(c.command_timeout_s, c.command_period_s),
            decoder: Decoder::new(c),
            fragments: Reassembler::default(),
            pan_target_rad: None,
            cx,
        }
    }

    fn stopping(&self) -> bool {
        self.cx.stop.load(Ordering::Relaxed)
    }

    fn run(mut self) {
        // Connection attempts since the link was last up, the one under way included.
        let mut attempts: u32 = 0;
        let mut last_error = None;
        let timeout = Duration::from_secs_f64(self.cx.config.connect_timeout_s);
        while !self.stopping() {
            attempts = attempts.saturating_add(1);
            lock(&self.cx.report).connecting(attempts, last_error.take());
            match connection::open(&self.cx.config.url, timeout, READ_TICK) {
                Ok(mut ws) => {
                    attempts = 0;
                    lock(&self.cx.report).connected(self.cx.clock.now_s());
                    match self.session(&mut ws) {
                        Ended::Stopped => {
                            self.say_goodbye(&mut ws);
                            return;
                        }
                        Ended::Failed(e) => last_error = Some(format!("connection lost: {e}")),
                    }
                }
                Err(e) => last_error = Some(e),
            }
            if self.stopping() {
                return;
            }
            // After a drop the first retry waits `initial_s`, as after one failed attempt.
            let delay_s = self.cx.config.backoff.delay_s(attempts.max(1));
            tracing::warn!(url = %self.cx.config.url, delay_s, error = ?last_error, "rosbridge: reconnecting");
            lock(&self.cx.report).connecting(attempts, last_error.take());
            self.wait(delay_s);
        }
    }

    /// Sleeps `delay_s` in ticks, still taking commands (the watchdog must know of a stop
    /// sent while the link was down).
    fn wait(&mut self, delay_s: f64) {
        let until_s = self.cx.clock.now_s() + delay_s;
        while !self.stopping() && self.cx.clock.now_s() < until_s {
            std::thread::sleep(READ_TICK);
            let (base, pan) = self.take_mail();
            if let Some((b, sent_s)) = base {
                self.watchdog.command(b, sent_s);
            }
            self.pan_target_rad = pan.or(self.pan_target_rad);
        }
    }

    /// Subscribes and advertises (again, on every connection).
    fn hello(&mut self, ws: &mut Socket) -> Result<(), String> {
        let c = &self.cx.config;
        let throttle_rate = (c.throttle_rate_ms > 0).then_some(c.throttle_rate_ms);
        let queue_length = (c.queue_length > 0).then_some(c.queue_length);
        for s in &self.decoder.subscriptions {
            let op = Outgoing::Subscribe {
                id: &s.topic,
                topic: &s.topic,
                msg_type: s.msg_type,
                throttle_rate,
                queue_length,
            };
            connection::send(ws, &op)?;
        }
        let mut publishers = vec![(c.cmd_vel_topic.as_str(), messages::TWIST)];
        if let Some(t) = &c.pan_command_topic {
            publishers.push((t, messages::FLOAT64));
        }
        for (topic, msg_type) in publishers {
            let op = Outgoing::Advertise {
                id: topic,
                topic,
                msg_type,
            };
            connection::send(ws, &op)?;
        }
        let v = self.watchdog.connection_restarted(self.cx.clock.now_s());
        self.publish_twist(ws, v)?;
        match self.pan_target_rad {
            Some(pan_rad) => self.publish_pan(ws, pan_rad),
            None => Ok(()),
        }
    }

    fn session(&mut self, ws: &mut Socket) -> Ended {
        if let Err(e) = self.hello(ws) {
            return Ended::Failed(e);
        }
        // A link can die without a FIN (a Wi-Fi drop): nothing received for `link_timeout_s`,
        // not even a pong to our pings, and we reconnect.
        let link_timeout_s = self.cx.config.link_timeout_s;
        let mut last_rx_s = self.cx.clock.now_s();
        let mut last_ping_s = last_rx_s;
        loop {
            if self.stopping() {
                return Ended::Stopped;
            }
            match self.read_some(ws) {
                Ok(true) => last_rx_s = self.cx.clock.now_s(),
                Ok(false) => {}
                Err(e) => return Ended::Failed(e),
            }
            let now_s = self.cx.clock.now_s();
            let quiet_s = now_s - last_rx_s;
            if quiet_s > link_timeout_s {
                let e = format!("nothing received (not even a pong) for {quiet_s:.1} s");
                return Ended::Failed(e);
            }
            if quiet_s > link_timeout_s / 3.0 && now_s - last_ping_s > link_timeout_s / 3.0 {
                last_ping_s = now_s;
                if let Err(e) = ws.send(Message::Ping(Default::default())) {
                    return Ended::Failed(format!("ping: {e}"));
                }
            }
            if let Err(e) = self.take_commands(ws) {
                return Ended::Failed(e);
            }
            let now_s = self.cx.clock.now_s();
            let expired = self.fragments.expire(now_s);
            let mut report = lock(&self.cx.report);
            for e in expired {
                report.fragment_dropped(&e.to_string());
            }
            report.tick(now_s);
        }
    }

    fn take_mail(&self) -> (Option<(BaseCommand, f64)>, Option<f64>) {
        let mut mail = lock(&self.cx.mailbox);
        (mail.base.take(), mail.pan_rad.take())
    }

    /// Publishes what the commands and the watchdog call for.
    fn take_commands(&mut self, ws: &mut Socket) -> Result<(), String> {
        let (base, pan) = self.take_mail();
        let now_s = self.cx.clock.now_s();
        // A command goes out at once (a stop above all); else the watchdog's repeat or zero.
        let command = base.and_then(|(b, sent_s)| self.watchdog.command(b, sent_s));
        if let Some(v) = command.or_else(|| self.watchdog.tick(now_s)) {
            self.publish_twist(ws, v)?;
        }
        if let Some(pan_rad) = pan {
            self.pan_target_rad = Some(pan_rad);
            self.publish_pan(ws, pan_rad)?;
        }
        Ok(())
    }

    fn publish_twist(&self, ws: &mut Socket, v: VelocityCommand) -> Result<(), String> {
        let op = Outgoing::Publish {
            id: None,
            topic: &self.cx.config.cmd_vel_topic,
            msg: messages::encode_twist(v),
        };
        connection::send(ws, &op)
    }

    fn publish_pan(&self, ws: &mut Socket, pan_rad: f64) -> Result<(), String> {
        let Some(topic) = &self.cx.config.pan_command_topic else {
            return Ok(());
        };
        let op = Outgoing::Publish {
            id: None,
            topic,
            msg: messages::encode_float64(pan_rad),
        };
        connection::send(ws, &op)
    }

    /// Reads what has arrived (waiting one tick for the first frame); whether anything did.
    fn read_some(&mut self, ws: &mut Socket) -> Result<bool, String> {
        let mut any = false;
        for _ in 0..READS_PER_TICK {
            let message = ws.read();
            any |= message.is_ok();
            match message {
                Ok(Message::Text(text)) => self.on_text(text.as_str()),
                Ok(Message::Close(frame)) => {
                    return Err(format!("closed by the server ({frame:?})"));
                }
                // A server in BSON mode (`bson_only_mode`) or a CBOR subscription sends
                // binary frames; we ask for neither and cannot read them: refused, counted
                // and named in health rather than dropped unseen.
                Ok(Message::Binary(bytes)) => {
                    tracing::warn!(url = %self.cx.config.url, len = bytes.len(), "rosbridge: binary frame refused");
                    lock(&self.cx.report).binary_frame(bytes.len());
                }
                // Pings are answered by tungstenite.
                Ok(_) => {}
                Err(e) if connection::is_timeout(&e) => return Ok(any),
                Err(e) => return Err(e.to_string()),
            }
        }
        Ok(any)
    }

    fn on_text(&mut self, text: &str) {
        self.on_operation(text, true);
    }

    /// One operation; `whole` is false for the text of reassembled fragments, which may not
    /// be a fragment again.
    fn on_operation(&mut self, text: &str, whole: bool) {
        let arrival_s = self.cx.clock.now_s();
        match parse_incoming(text) {
            Ok(Incoming::Fragment(_)) if !whole => {
                lock(&self.cx.report).fragment_dropped("a fragment inside a fragment");
            }
            Ok(Incoming::Fragment(f)) => match self.fragments.push(f, arrival_s) {
                Ok(Some(message)) => self.on_operation(&message, false),
                Ok(None) => {}
                Err(e) => {
                    tracing::warn!(url = %self.cx.config.url, error = %e, "rosbridge: fragments dropped");
                    lock(&self.cx.report).fragment_dropped(&e.to_string());
                }
            },
            Err(e) => {
                tracing::warn!(url = %self.cx.config.url, error = %e, "rosbridge: bad frame");
                lock(&self.cx.report).protocol_error(&e.to_string());
            }
            Ok(Incoming::Status { level, msg, id }) => {
                tracing::warn!(url = %self.cx.config.url, %level, %msg, ?id, "rosbridge status");
                lock(&self.cx.report).server_status(&level, &msg, id.as_deref());
            }
            Ok(Incoming::Publish { topic, msg }) => self.on_publish(&topic, &msg, arrival_s),
            Ok(Incoming::Other { op }) => tracing::debug!(%op, "rosbridge: op ignored"),
        }
    }

    fn on_publish(&mut self, topic: &str, msg: &Value, arrival_s: f64) {
        let Some((kind, decoded)) = self.decoder.decode(topic, msg, arrival_s) else {
            return;
        };
        let mut report = lock(&self.cx.report);
        match decoded {
            Err(e) => {
                if report.decode_error(kind, &e.to_string()) {
                    tracing::warn!(topic, error = %e, "rosbridge: message dropped");
                } else {
                    tracing::debug!(topic, error = %e, "rosbridge: message dropped");
                }
            }
            Ok(None) => {}
            Ok(Some(frame)) => {
                report.message(kind, arrival_s);
                if let Err(TrySendError::Full(_)) = self.cx.inbound.try_send(frame) {
                    report.dropped_frame();
                }
            }
        }
    }

    /// A clean end: stop the base, then leave the server as we found it.
    fn say_goodbye(&self, ws: &mut Socket) {
        let _ = self.publish_twist(ws, VelocityCommand::STOP);
        let c = &self.cx.config;
        for s in &self.decoder.subscriptions {
            let op = Outgoing::Unsubscribe {
                id: &s.topic,
                topic: &s.topic,
            };
            let _ = connection::send(ws, &op);
        }
        let publishers = std::iter::once(&c.cmd_vel_topic).chain(&c.pan_command_topic);
        for topic in publishers {
            let _ = connection::send(ws, &Outgoing::Unadvertise { id: topic, topic });
        }
        let _ = ws.close(None);
        let _ = ws.flush();
    }
}
