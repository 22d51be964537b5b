//! The grab thread: opens the source, reads it as fast as it gives frames, hands the newest
//! (with its arrival time) to `poll`, and reopens it with backoff after an error.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use opencv::core::Mat;
use opencv::prelude::*;

use super::config::CameraBackoff;
use super::link::LinkCell;
use super::mailbox::Latest;
use super::source::OpenSource;
use super::stats::{bump, Counters};

/// An image and when it arrived.
pub(super) type Arrival = (Instant, Mat);

/// How often a backoff wait looks at the stop flag.
const STOP_POLL: Duration = Duration::from_millis(10);

#[derive(Debug)]
pub(super) struct GrabContext {
    pub width_px: u32,
    pub height_px: u32,
    pub backoff: CameraBackoff,
    pub link: Arc<LinkCell>,
    pub frames: Arc<Latest<Arrival>>,
    pub counters: Arc<Counters>,
    pub stop: Arc<AtomicBool>,
}

impl GrabContext {
    fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    fn sleep(&self, seconds: f64) {
        let until = Instant::now() + Duration::from_secs_f64(seconds);
        while !self.stopped() && Instant::now() < until {
            std::thread::sleep(STOP_POLL);
        }
    }

    fn right_size(&self, image: &Mat) -> bool {
        i64::from(image.cols()) == i64::from(self.width_px)
            && i64::from(image.rows()) == i64::from(self.height_px)
    }
}

/// Runs until `stop`; a `grab` that blocks delays that until it returns (the stream
/// timeout bounds it for URLs).
pub(super) fn run(ctx: &GrabContext, mut open: OpenSource) {
    let mut delay_s = ctx.backoff.initial_s;
    let mut opens = 0_u64;
    while !ctx.stopped() {
        let mut source = match open() {
            Ok(s) => s,
            Err(e) => {
                ctx.link.failed(e.to_string());
                ctx.sleep(delay_s);
                delay_s = (delay_s * 2.0).min(ctx.backoff.max_s);
                continue;
            }
        };
        opens += 1;
        if opens > 1 {
            bump(&ctx.counters.reopened);
        }
        ctx.link.opened(Instant::now());
        delay_s = ctx.backoff.initial_s;
        let error = loop {
            if ctx.stopped() {
                return;
            }
            match source.grab() {
                Ok(Some(image)) => {
                    let at = Instant::now();
                    bump(&ctx.counters.grabbed);
                    ctx.link.frame(at);
                    if !ctx.right_size(&image) {
                        bump(&ctx.counters.wrong_size);
                        tracing::debug!(
                            width_px = image.cols(),
                            height_px = image.rows(),
                            "camera frame of the wrong size skipped"
                        );
                    } else if ctx.frames.put((at, image)) {
                        bump(&ctx.counters.superseded);
                    }
                }
                Ok(None) => break format!("camera {}: the video ended", source.name()),
                Err(e) => break e.to_string(),
            }
        };
        tracing::warn!(%error, "camera lost; reopening");
        ctx.link.failed(error);
        ctx.sleep(delay_s);
    }
}
