//! `mission-control replay FILE.mcap` (the engine over a mission log's frames, compared with
//! what it did) and `mission-control mcap-info FILE` (what a log holds, cut off or not).
//! Exit status: 0 identical (or readable), 1 diverging, 2 not a readable mission log.

use std::path::PathBuf;

use clap::Args;

use super::UsageError;
use crate::recording::channels;
use crate::recording::reader::{self, FileInfo, Limits};
use crate::recording::replay::{self, ReplayReport};

#[derive(Debug, Args, Clone)]
pub struct ReplayArgs {
    /// A mission log written by `run --mcap` or `serve --record`.
    pub file: PathBuf,
    /// Only say what the file holds (as `mcap-info`), without replaying it.
    #[arg(long)]
    pub check: bool,
    /// Replay a file that was cut off (a killed process) up to its last complete chunk.
    #[arg(long)]
    pub partial: bool,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args, Clone)]
pub struct McapInfoArgs {
    pub file: PathBuf,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn replay(args: &ReplayArgs) -> anyhow::Result<()> {
    if args.check {
        return info(&McapInfoArgs {
            file: args.file.clone(),
            json: args.json,
        });
    }
    let report = replay::replay(&args.file, &Limits::default(), args.partial)
        .map_err(|e| UsageError(e.to_string()))?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_replay(&report);
    }
    match &report.divergence {
        None => Ok(()),
        Some(d) => anyhow::bail!(
            "{}: the replay diverges at frame {} (t = {:.3} s): {}",
            report.file,
            d.seq,
            d.t_s,
            d.what
        ),
    }
}

fn print_replay(r: &ReplayReport) {
    println!(
        "{}: {} frames, {} command messages, {} decisions replayed{}; {} final figures compared",
        r.file,
        r.frames,
        r.command_messages,
        r.decisions,
        if r.complete { "" } else { " (file cut off)" },
        r.figures_compared
    );
    if r.undecodable_frames > 0 {
        println!(
            "{} frames did not decode and were skipped",
            r.undecodable_frames
        );
    }
    match &r.divergence {
        None => println!("identical: the same commands, decisions and final map"),
        Some(d) => {
            println!(
                "diverges at frame {} (t = {:.3} s): {}",
                d.seq, d.t_s, d.what
            );
            println!("  recorded: {}", d.recorded);
            println!("  replayed: {}", d.replayed);
        }
    }
}

pub fn info(args: &McapInfoArgs) -> anyhow::Result<()> {
    let info =
        reader::scan(&args.file, &Limits::default()).map_err(|e| UsageError(e.to_string()))?;
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&info_json(&args.file, &info))?
        );
    } else {
        print_info(&args.file, &info);
    }
    Ok(())
}

fn info_json(file: &std::path::Path, i: &FileInfo) -> serde_json::Value {
    let channels: Vec<_> = i
        .channels
        .iter()
        .map(|c| {
            serde_json::json!({
                "topic": c.topic,
                "schema": c.schema.as_ref().map(|s| &s.0),
                "schema_encoding": c.schema.as_ref().map(|s| &s.1),
                "message_encoding": c.message_encoding,
                "messages": c.messages,
            })
        })
        .collect();
    let frames: u64 = channels::all()
        .iter()
        .take(4)
        .filter_map(|d| i.channel(d.topic))
        .map(|c| c.messages)
        .sum();
    serde_json::json!({
        "file": file.display().to_string(),
        "bytes": i.bytes,
        "complete": i.complete,
        "stopped": i.stopped,
        "chunks": i.chunks,
        "messages": i.messages,
        "frames": frames,
        "duration_s": i.duration_s(),
        "start_s": i.start_ns.map(|t| t as f64 * 1e-9),
        "end_s": i.end_ns.map(|t| t as f64 * 1e-9),
        "channels": channels,
        "metadata": i.metadata.iter().map(|(n, m)| serde_json::json!({"name": n, "metadata": m})).collect::<Vec<_>>(),
        "attachments": i.attachments.iter().map(|(n, b)| serde_json::json!({"name": n, "bytes": b})).collect::<Vec<_>>(),
        "dropped": i.metadata(channels::META_END).and_then(|m| m.get("dropped")).and_then(|d| d.parse::<u64>().ok()),
    })
}

fn print_info(file: &std::path::Path, i: &FileInfo) {
    println!("file: {} ({} bytes)", file.display(), i.bytes);
    match &i.stopped {
        None if i.complete => println!("ended: cleanly (summary and footer present)"),
        None => println!("ended: without a footer"),
        Some(why) => println!("ended: cut off: {why}"),
    }
    println!("chunks read: {}", i.chunks);
    println!(
        "messages: {} over {:.3} s of mission time ({:.3} .. {:.3} s)",
        i.messages,
        i.duration_s(),
        i.start_ns.map_or(0.0, |t| t as f64 * 1e-9),
        i.end_ns.map_or(0.0, |t| t as f64 * 1e-9)
    );
    for c in &i.channels {
        let (name, encoding) = c
            .schema
            .as_ref()
            .map_or(("(no schema)", ""), |(n, e)| (n.as_str(), e.as_str()));
        println!(
            "  {:24} {:8} {} ({encoding}, {})",
            c.topic, c.messages, name, c.message_encoding
        );
    }
    for (name, bytes) in &i.attachments {
        println!("attachment: {name} ({bytes} bytes)");
    }
    for (name, m) in &i.metadata {
        let fields: Vec<String> = m.iter().map(|(k, v)| format!("{k}={v}")).collect();
        println!("metadata {name}: {}", fields.join(", "));
    }
}
