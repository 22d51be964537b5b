//! `mission-control recognise`: the OpenCV recogniser on a real camera, a stream or a video
//! file, one JSON line of detections per frame on stdout.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use drivers::vision::opencv::prelude::*;
use drivers::vision::{CameraSource, Intrinsics, ObjectLibrary, Recogniser};
use serde::Serialize;

use super::UsageError;

#[derive(Debug, Args, Clone)]
pub struct RecogniseArgs {
    /// A V4L2 device (`0`, `/dev/video0`), an `rtsp://` or `http://` stream, or a video file.
    #[arg(long)]
    pub source: String,
    /// Object library folder (docs/object-library.md); default: the built-in library.
    #[arg(long)]
    pub object_library: Option<PathBuf>,
    /// The camera's horizontal field of view, degrees (for the focal length).
    #[arg(long, default_value_t = 50.0)]
    pub hfov_deg: f64,
    /// Stop after this many frames (default: until the source ends).
    #[arg(long)]
    pub max_frames: Option<u64>,
}

/// One frame's line (crops left out: they are for the semantic map, not a log).
#[derive(Debug, Serialize)]
struct FrameLine {
    frame: u64,
    detections: Vec<DetectionLine>,
}

#[derive(Debug, Serialize)]
struct DetectionLine {
    label: String,
    bearing_rad: f64,
    range_m: f64,
    confidence: f64,
}

pub fn run(args: &RecogniseArgs) -> anyhow::Result<()> {
    if !(args.hfov_deg > 0.0 && args.hfov_deg < 180.0) {
        return Err(UsageError(format!(
            "--hfov-deg: must be in (0, 180), got {}",
            args.hfov_deg
        ))
        .into());
    }
    let library = match &args.object_library {
        Some(dir) => {
            ObjectLibrary::load(dir).map_err(|e| UsageError(format!("--object-library: {e}")))?
        }
        None => ObjectLibrary::builtin().context("built-in object library")?,
    };
    let mut source =
        CameraSource::open(&args.source).map_err(|e| UsageError(format!("--source: {e}")))?;
    let mut recogniser: Option<Recogniser> = None;
    let mut library = Some(library);
    let mut out = std::io::stdout().lock();
    let mut frame_no = 0;
    while args.max_frames.is_none_or(|m| frame_no < m) {
        let Some(frame) = source.read()? else { break };
        frame_no += 1;
        // The intrinsics follow the first frame's size, whatever the camera delivers.
        if recogniser.is_none() {
            let (w, h) = (
                u32::try_from(frame.cols()).unwrap_or(0),
                u32::try_from(frame.rows()).unwrap_or(0),
            );
            let intrinsics = Intrinsics::from_hfov(w, h, args.hfov_deg.to_radians())?;
            let lib = library.take().context("library already used")?;
            recogniser = Some(Recogniser::new(lib, intrinsics)?);
        }
        let Some(rec) = recogniser.as_mut() else {
            break;
        };
        match rec.recognise(&frame) {
            Ok(found) => {
                let line = FrameLine {
                    frame: frame_no,
                    detections: found
                        .into_iter()
                        .map(|r| DetectionLine {
                            label: r.detection.label,
                            bearing_rad: r.detection.bearing_rad,
                            range_m: r.detection.range_m,
                            confidence: r.detection.confidence,
                        })
                        .collect(),
                };
                writeln!(out, "{}", serde_json::to_string(&line)?)?;
            }
            Err(e) => {
                let skipped = rec.stats().skipped_frames;
                eprintln!("warning: frame {frame_no} skipped ({skipped} so far): {e}");
            }
        }
    }
    let stats = recogniser.map(|r| r.stats()).unwrap_or_default();
    eprintln!(
        "{}: {} frames, {} skipped, {} detections",
        source.name(),
        stats.frames,
        stats.skipped_frames,
        stats.detections
    );
    Ok(())
}
