//! The laser thread: SOPAS login, continuous scan output, telegrams to validated scans
//! stamped on the driver's clock.

use super::config::LaserConfig;
use super::device::{run_device, DeviceContext, End, Event, Retry, Silence};
use super::link::Link;
use super::sick::messages::{AUTHORISED_CLIENT, AUTHORISED_CLIENT_PASSWORD};
use super::sick::{Decoder, Reply, Request, ScanTelegram};
use crate::health::LinkState;

/// Maps the scanner's microsecond clock onto ours: the smallest arrival-minus-device-time
/// seen is the transmission delay with no queueing, so `device + offset` is when the scan
/// was taken, free of the jitter of its arrival.
#[derive(Debug, Default)]
struct DeviceTime {
    offset_s: Option<f64>,
    last_device_s: f64,
}

impl DeviceTime {
    fn stamp(&mut self, device_us: u32, arrival_s: f64) -> f64 {
        let device_s = f64::from(device_us) * 1e-6;
        // The counter wrapped (after 71 min) or the scanner restarted: start again.
        if device_s < self.last_device_s {
            self.offset_s = None;
        }
        self.last_device_s = device_s;
        let offset = arrival_s - device_s;
        let best = self.offset_s.map_or(offset, |o| o.min(offset));
        self.offset_s = Some(best);
        // A clock that drifts slower than ours would push stamps into the past for ever;
        // never stamp more than 0.2 s before arrival.
        (device_s + best).clamp(arrival_s - 0.2, arrival_s)
    }
}

pub fn run(ctx: DeviceContext, config: LaserConfig) {
    run_device(
        &ctx,
        &config.link,
        |link, retry| session(&ctx, &config, link, retry),
        || {},
    );
}

fn send(link: &mut Link, config: &LaserConfig, r: Request) -> Result<(), End> {
    link.write_all(&r.encode(config.dialect))
        .map_err(|e| End::Fault(e.to_string()))
}

fn session(ctx: &DeviceContext, config: &LaserConfig, link: &mut Link, retry: &mut Retry) -> End {
    let login = Request::Login {
        level: AUTHORISED_CLIENT,
        password: AUTHORISED_CLIENT_PASSWORD,
    };
    if let Err(end) =
        send(link, config, login).and_then(|()| send(link, config, Request::ScanStream(true)))
    {
        return end;
    }
    let mut scanner = Scanner {
        ctx,
        config,
        decoder: Decoder::new(config.dialect),
        time: DeviceTime::default(),
        streaming: false,
        last_status: 0,
    };
    let result = scanner.read_loop(link, retry);
    if matches!(result, End::Stopped) {
        let _ = send(link, config, Request::ScanStream(false));
    }
    result
}

struct Scanner<'a> {
    ctx: &'a DeviceContext,
    config: &'a LaserConfig,
    decoder: Decoder,
    time: DeviceTime,
    streaming: bool,
    /// The device status of the last scan, to note a change once.
    last_status: u16,
}

impl Scanner<'_> {
    fn read_loop(&mut self, link: &mut Link, retry: &mut Retry) -> End {
        let clock = self.ctx.clock;
        let start_s = clock.now_s();
        let mut silence = Silence {
            last_data_s: start_s,
            timeout_s: self.config.silent_timeout_s,
        };
        let mut faults_seen = 0;
        let mut buf = [0u8; 4096];
        while !self.ctx.stopping() {
            let n = match link.read(&mut buf) {
                Ok(n) => n,
                Err(e) => return End::Fault(e.to_string()),
            };
            self.decoder.push(&buf[..n]);
            while let Some(t) = self.decoder.next_telegram() {
                if let Err(end) = self.telegram(&t, &mut silence, retry) {
                    return end;
                }
            }
            if self.decoder.faults() > faults_seen {
                faults_seen = self.decoder.faults();
                self.ctx.health.note(format!(
                    "laser {}: corrupt telegrams skipped ({faults_seen} so far)",
                    self.config.link
                ));
            }
            let now_s = clock.now_s();
            let quiet_s = silence.silent_for_s(now_s);
            if !self.streaming && now_s - start_s > self.ctx.backoff.handshake_timeout_s {
                return End::Fault("no answer to sEN LMDscandata 1 (handshake)".into());
            }
            if quiet_s > silence.timeout_s * Silence::RECONNECT_FACTOR {
                return End::Fault(format!("no valid scan for {quiet_s:.1} s, reconnecting"));
            }
            if quiet_s > silence.timeout_s && self.ctx.health.state() == LinkState::Up {
                self.ctx.health.fault(
                    LinkState::Silent,
                    format!(
                        "laser {}: no valid scan for {quiet_s:.1} s",
                        self.config.link
                    ),
                );
            }
        }
        End::Stopped
    }

    fn telegram(&mut self, t: &[u8], silence: &mut Silence, retry: &mut Retry) -> Result<(), End> {
        let link = &self.config.link;
        match Reply::decode(self.config.dialect, t) {
            Ok(Reply::Login { granted: false }) => Err(End::Fault("SetAccessMode refused".into())),
            Ok(Reply::ScanStream { enabled: true }) => {
                self.streaming = true;
                retry.reset();
                Ok(())
            }
            Ok(Reply::Scan { telegram, .. }) => {
                self.scan(&telegram, silence);
                Ok(())
            }
            Ok(reply @ Reply::Error { .. }) => {
                let e = reply.error().map(|e| e.to_string()).unwrap_or_default();
                if self.streaming {
                    self.ctx.health.note(format!("laser {link}: {e}"));
                    Ok(())
                } else {
                    Err(End::Fault(e))
                }
            }
            Ok(_) => Ok(()),
            Err(e) => {
                self.ctx.health.note(format!("laser {link}: {e}"));
                Ok(())
            }
        }
    }

    fn scan(&mut self, telegram: &ScanTelegram, silence: &mut Silence) {
        let link = &self.config.link;
        let arrival_s = self.ctx.clock.now_s();
        match telegram.to_scan(
            self.config.model,
            self.config.laser_in_robot,
            self.config.expected_beams,
        ) {
            Ok(mut scan) => {
                // Noted when it changes, not with every scan of a scanner that always says so.
                if telegram.device_status != self.last_status {
                    self.last_status = telegram.device_status;
                    if let Some((_, meaning)) = telegram.status_problem() {
                        self.ctx.health.note(format!("laser {link}: {meaning}"));
                    }
                }
                scan.stamp_s = self.time.stamp(telegram.time_since_start_us, arrival_s);
                silence.last_data_s = arrival_s;
                if self.ctx.health.state() != LinkState::Up {
                    self.ctx.health.set_up();
                }
                self.ctx.emit(Event::Scan(scan));
            }
            Err(e) => self.ctx.health.note(format!("laser {link}: {e}")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::DeviceTime;

    #[test]
    fn device_time_takes_the_smallest_delay_and_restarts_on_a_reset() {
        let mut t = DeviceTime::default();
        assert_eq!(t.stamp(1_000_000, 10.05), 10.05);
        // Arrived late (queued): stamped at device time plus the best offset.
        assert!((t.stamp(1_100_000, 10.25) - 10.15).abs() < 1e-9);
        assert!((t.stamp(1_200_000, 10.21) - 10.21).abs() < 1e-9);
        assert!((t.stamp(1_300_000, 10.35) - 10.31).abs() < 1e-9);
        // Scanner restarted: its clock went back.
        assert!((t.stamp(5_000, 11.0) - 11.0).abs() < 1e-9);
    }
}
