//! `mission-control replay`: the engine rebuilt from a log's own configuration and robot,
//! fed the recorded frames in order; every command it returns is compared with the
//! recorded ones, frame by frame, and each decision's goal, then the figures and map
//! digests of the `mission_end` metadata. The first difference is reported.

use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::path::Path;

use drivers::{ActuatorCommand, RobotSpec, SensorFrame};
use engine::{Engine, EngineConfig, EngineEvent};
use serde::Serialize;

use super::channels;
use super::digest;
use super::messages::{CommandsMsg, DecisionMsg, WeightsMsg};
use super::operator_input::OperatorInputMsg;
use super::reader::{self, ChannelInfo, FileInfo, Limits, Visitor};
use super::RecordingError;

/// Where the replay first differs from the recording.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Divergence {
    /// The frame (its sequence number) after which the two differ.
    pub seq: u64,
    pub t_s: f64,
    pub what: String,
    pub recorded: String,
    pub replayed: String,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct ReplayReport {
    pub file: String,
    pub frames: u64,
    pub command_messages: u64,
    pub decisions: u64,
    /// Frames whose JSON did not decode (non-finite numbers recorded as null: frames the
    /// engine refuses); skipped.
    pub undecodable_frames: u64,
    /// Figures of `mission_end` compared (equal, unless `divergence` names one).
    pub figures_compared: usize,
    pub complete: bool,
    pub divergence: Option<Divergence>,
}

impl ReplayReport {
    pub fn identical(&self) -> bool {
        self.divergence.is_none()
    }
}

/// What the last frame made, until the recording's messages for it have been matched.
#[derive(Debug, Default)]
struct Pending {
    seq: u64,
    t_s: f64,
    commands: Vec<ActuatorCommand>,
    commands_matched: bool,
    decisions: Vec<DecisionMsg>,
    decisions_matched: usize,
}

struct Replayer<'a> {
    label: &'a str,
    mission: Option<BTreeMap<String, String>>,
    config: Option<Vec<u8>>,
    robot: Option<Vec<u8>>,
    /// The `zones.json` attachment, when the mission started with zones.
    zones: Option<Vec<u8>>,
    engine: Option<Engine>,
    error: Option<RecordingError>,
    pending: Option<Pending>,
    /// The operator's weight changes not yet in force (the next frame's at most, in a log
    /// as written).
    weights: Vec<WeightsMsg>,
    /// The operator's other changes not yet in force, likewise.
    inputs: Vec<OperatorInputMsg>,
    next_seq: u64,
    report: ReplayReport,
}

/// Weight changes waiting for their frame at most: more means a log not written by us.
const MAX_PENDING_WEIGHTS: usize = 64;

impl std::fmt::Debug for Replayer<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Replayer")
            .field("report", &self.report)
            .finish_non_exhaustive()
    }
}

fn text<T: Serialize>(v: &T) -> String {
    serde_json::to_string(v).unwrap_or_else(|e| format!("(unprintable: {e})"))
}

impl Replayer<'_> {
    fn foreign(&mut self, why: String) -> ControlFlow<()> {
        self.error = Some(RecordingError::Foreign(self.label.to_string(), why));
        ControlFlow::Break(())
    }

    fn diverge(
        &mut self,
        seq: u64,
        t_s: f64,
        what: &str,
        recorded: String,
        replayed: String,
    ) -> ControlFlow<()> {
        self.report.divergence = Some(Divergence {
            seq,
            t_s,
            what: what.into(),
            recorded,
            replayed,
        });
        ControlFlow::Break(())
    }

    /// The engine, built on the first frame from the attachments before it.
    fn engine(&mut self) -> Result<&mut Engine, String> {
        if self.engine.is_none() {
            let mission = self
                .mission
                .as_ref()
                .ok_or("no `mission` metadata before the first frame")?;
            if mission.get("format").map(String::as_str) != Some(channels::LIBRARY) {
                return Err("its `mission` metadata is not mission-control's".into());
            }
            let version = mission.get("format_version").map_or("", String::as_str);
            if version != channels::FORMAT_VERSION {
                return Err(format!(
                    "format version {version:?}, this build reads {:?}",
                    channels::FORMAT_VERSION
                ));
            }
            let config: EngineConfig = serde_json::from_slice(
                self.config
                    .as_deref()
                    .ok_or("no engine_config.json attachment")?,
            )
            .map_err(|e| format!("engine_config.json: {e}"))?;
            let robot: RobotSpec = serde_json::from_slice(
                self.robot
                    .as_deref()
                    .ok_or("no robot_spec.json attachment")?,
            )
            .map_err(|e| format!("robot_spec.json: {e}"))?;
            let mut engine =
                Engine::new(config, robot).map_err(|e| format!("engine_config.json: {e}"))?;
            if let Some(data) = self.zones.as_deref() {
                engine
                    .set_zones(super::source::zones_of(data)?)
                    .map_err(|e| format!("zones.json: {e}"))?;
            }
            self.engine = Some(engine);
        }
        // Set just above.
        self.engine.as_mut().ok_or_else(|| "no engine".to_string())
    }

    /// Checks that the recording had everything the pending frame made.
    fn settle(&mut self) -> ControlFlow<()> {
        let Some(p) = self.pending.take() else {
            return ControlFlow::Continue(());
        };
        if !p.commands.is_empty() && !p.commands_matched {
            return self.diverge(p.seq, p.t_s, "commands", "none".into(), text(&p.commands));
        }
        if p.decisions_matched < p.decisions.len() {
            return self.diverge(
                p.seq,
                p.t_s,
                "decision",
                "none".into(),
                text(&p.decisions[p.decisions_matched]),
            );
        }
        ControlFlow::Continue(())
    }

    fn frame(&mut self, seq: u64, frame: Option<SensorFrame>) -> ControlFlow<()> {
        self.settle()?;
        if seq != self.next_seq {
            let what = format!(
                "frames {}..{} are missing from the recording (dropped by its writer)",
                self.next_seq, seq
            );
            return self.diverge(seq, 0.0, "frames", what, "-".into());
        }
        self.next_seq += 1;
        self.report.frames += 1;
        let Some(frame) = frame else {
            self.report.undecodable_frames += 1;
            return ControlFlow::Continue(());
        };
        if let Err(why) = self.engine() {
            return self.foreign(why);
        }
        let Some(engine) = self.engine.as_mut() else {
            // Built just above.
            return ControlFlow::Break(());
        };
        // The operator's weights, from the frame they first applied to, as on the server.
        if let Err(why) = set_due_weights(engine, &mut self.weights, seq) {
            return self.foreign(why);
        }
        if let Err(why) = apply_due_inputs(engine, &mut self.inputs, seq) {
            return self.foreign(why);
        }
        let pending_events = engine.pending_event_count();
        let commands = engine.handle(&frame);
        let decisions = engine
            .pending_events()
            .skip(pending_events)
            .filter_map(|e| match e {
                EngineEvent::Decided(d) => Some(DecisionMsg::new(seq, d)),
                _ => None,
            })
            .collect();
        // Events are drained as the runner and the server do; nothing else reads them.
        engine.drain_events().for_each(drop);
        self.pending = Some(Pending {
            seq,
            t_s: frame.stamp_s(),
            commands,
            commands_matched: false,
            decisions,
            decisions_matched: 0,
        });
        ControlFlow::Continue(())
    }

    fn commands(&mut self, recorded: CommandsMsg) -> ControlFlow<()> {
        self.report.command_messages += 1;
        let matched = match &mut self.pending {
            Some(p) if p.seq == recorded.seq && !p.commands_matched => {
                p.commands_matched = true;
                if p.commands == recorded.commands {
                    return ControlFlow::Continue(());
                }
                Some(text(&p.commands))
            }
            _ => None,
        };
        let replayed = matched.unwrap_or_else(|| "none".into());
        self.diverge(
            recorded.seq,
            recorded.t_s,
            "commands",
            text(&recorded.commands),
            replayed,
        )
    }

    fn decision(&mut self, recorded: DecisionMsg) -> ControlFlow<()> {
        self.report.decisions += 1;
        let replayed = match &mut self.pending {
            Some(p) if p.seq == recorded.seq && p.decisions_matched < p.decisions.len() => {
                let mine = p.decisions[p.decisions_matched].clone();
                p.decisions_matched += 1;
                if mine == recorded {
                    return ControlFlow::Continue(());
                }
                text(&mine)
            }
            _ => "none".into(),
        };
        let (seq, t_s) = (recorded.seq, recorded.t_s);
        self.diverge(seq, t_s, "decision", text(&recorded), replayed)
    }
}

/// Sets the weight changes due by frame `seq` (in the order recorded) and keeps the rest.
fn set_due_weights(
    engine: &mut Engine,
    weights: &mut Vec<WeightsMsg>,
    seq: u64,
) -> Result<(), String> {
    let due = weights.iter().take_while(|w| w.seq <= seq).count();
    for w in weights.drain(..due) {
        engine
            .set_weights(w.weights)
            .map_err(|e| format!("the weights of frame {}: {e}", w.seq))?;
    }
    Ok(())
}

/// Applies the operator's changes due by frame `seq` (in the order recorded), keeps the rest.
fn apply_due_inputs(
    engine: &mut Engine,
    inputs: &mut Vec<OperatorInputMsg>,
    seq: u64,
) -> Result<(), String> {
    let due = inputs.iter().take_while(|i| i.seq <= seq).count();
    for i in inputs.drain(..due) {
        i.input
            .apply(engine)
            .map_err(|e| format!("the operator's change at frame {}: {e}", i.seq))?;
    }
    Ok(())
}

impl Visitor for Replayer<'_> {
    fn message(
        &mut self,
        channel: &ChannelInfo,
        _log_time_ns: u64,
        data: &[u8],
    ) -> ControlFlow<()> {
        if let Some(kind) = channels::frame_kind(&channel.topic) {
            return match kind.decode(data) {
                Ok((seq, frame)) => self.frame(seq, Some(frame)),
                Err(e) => {
                    #[derive(serde::Deserialize)]
                    struct SeqOnly {
                        seq: u64,
                    }
                    match serde_json::from_slice::<SeqOnly>(data) {
                        Ok(s) => self.frame(s.seq, None),
                        Err(_) => self.foreign(format!(
                            "a message on {} is not a frame: {e}",
                            channel.topic
                        )),
                    }
                }
            };
        }
        match channel.topic.as_str() {
            channels::COMMANDS => match serde_json::from_slice::<CommandsMsg>(data) {
                Ok(c) => self.commands(c),
                Err(e) => self.foreign(format!(
                    "a message on {} does not decode: {e}",
                    channel.topic
                )),
            },
            channels::WEIGHTS => match serde_json::from_slice::<WeightsMsg>(data) {
                Ok(_) if self.weights.len() >= MAX_PENDING_WEIGHTS => self.foreign(format!(
                    "more than {MAX_PENDING_WEIGHTS} weight changes wait for their frame"
                )),
                Ok(w) => {
                    self.weights.push(w);
                    ControlFlow::Continue(())
                }
                Err(e) => self.foreign(format!(
                    "a message on {} does not decode: {e}",
                    channel.topic
                )),
            },
            channels::OPERATOR => match serde_json::from_slice::<OperatorInputMsg>(data) {
                Ok(_) if self.inputs.len() >= MAX_PENDING_WEIGHTS => self.foreign(format!(
                    "more than {MAX_PENDING_WEIGHTS} operator changes wait for their frame"
                )),
                Ok(i) => {
                    self.inputs.push(i);
                    ControlFlow::Continue(())
                }
                Err(e) => self.foreign(format!(
                    "a message on {} does not decode: {e}",
                    channel.topic
                )),
            },
            channels::DECISIONS => match serde_json::from_slice::<DecisionMsg>(data) {
                Ok(d) => self.decision(d),
                Err(e) => self.foreign(format!(
                    "a message on {} does not decode: {e}",
                    channel.topic
                )),
            },
            // Other channels (the live view's) are for people, not for the engine.
            _ => ControlFlow::Continue(()),
        }
    }

    fn attachment(&mut self, name: &str, data: &[u8]) {
        match name {
            channels::ATTACH_ENGINE_CONFIG => self.config = Some(data.to_vec()),
            channels::ATTACH_ROBOT_SPEC => self.robot = Some(data.to_vec()),
            channels::ATTACH_ZONES => self.zones = Some(data.to_vec()),
            _ => {}
        }
    }

    fn metadata(&mut self, name: &str, metadata: &BTreeMap<String, String>) {
        if name == channels::META_MISSION && self.mission.is_none() {
            self.mission = Some(metadata.clone());
        }
    }
}

/// Replays `path`. `Err` for a file that is not a readable mission log (or is cut off,
/// unless `partial`); `Ok` with or without a divergence otherwise.
pub fn replay(path: &Path, limits: &Limits, partial: bool) -> Result<ReplayReport, RecordingError> {
    let label = path.display().to_string();
    let mut r = Replayer {
        label: &label,
        mission: None,
        config: None,
        robot: None,
        zones: None,
        engine: None,
        error: None,
        pending: None,
        weights: Vec::new(),
        inputs: Vec::new(),
        next_seq: 0,
        report: ReplayReport {
            file: label.clone(),
            ..ReplayReport::default()
        },
    };
    let info = reader::read(path, limits, &mut r)?;
    if let Some(e) = r.error.take() {
        return Err(e);
    }
    check_ours(&label, &info)?;
    if let Some(why) = &info.stopped {
        if !partial && r.report.divergence.is_none() {
            return Err(RecordingError::NotMcap(
                label.clone(),
                format!(
                    "{why}; {} chunks read (see mcap-info; replay --partial replays them)",
                    info.chunks
                ),
            ));
        }
    }
    r.report.complete = info.complete;
    if r.report.divergence.is_some() {
        return Ok(r.report);
    }
    if info.stopped.is_some() {
        // Cut off (`--partial`): the last frame's commands may be in the chunk that was
        // lost, and there is no `mission_end` to compare with.
        return Ok(r.report);
    }
    if r.settle().is_break() {
        return Ok(r.report);
    }
    if r.engine.is_none() {
        return Err(RecordingError::Foreign(label, "it holds no frames".into()));
    }
    // Changes made after the last frame (a paused or ended mission's map corrected) are in
    // the final figures: applied before they are compared.
    if let Some(engine) = r.engine.as_mut() {
        let applied = set_due_weights(engine, &mut r.weights, u64::MAX)
            .and_then(|()| apply_due_inputs(engine, &mut r.inputs, u64::MAX));
        if let Err(why) = applied {
            return Err(RecordingError::Foreign(label, why));
        }
    }
    if let (Some(end), Some(engine)) = (info.metadata(channels::META_END), &r.engine) {
        let mine = digest::engine_figures(engine);
        for (key, recorded) in end.iter().filter(|(k, _)| k.starts_with("engine.")) {
            r.report.figures_compared += 1;
            let replayed = mine.get(key).cloned().unwrap_or_else(|| "none".into());
            if &replayed != recorded {
                let (seq, t_s) = (r.next_seq.saturating_sub(1), 0.0);
                r.report.divergence = Some(Divergence {
                    seq,
                    t_s,
                    what: format!("final {key}"),
                    recorded: recorded.clone(),
                    replayed,
                });
                break;
            }
        }
    }
    Ok(r.report)
}

/// A file without the `mission` metadata or any frame channel is somebody else's MCAP.
fn check_ours(label: &str, info: &FileInfo) -> Result<(), RecordingError> {
    let mission = info.metadata(channels::META_MISSION);
    if mission.and_then(|m| m.get("format")).map(String::as_str) != Some(channels::LIBRARY) {
        return Err(RecordingError::Foreign(
            label.into(),
            "no `mission` metadata of format mission-control (an MCAP file from another tool?)"
                .into(),
        ));
    }
    for topic in [channels::ODOMETRY, channels::LASER] {
        if info.channel(topic).is_none() {
            return Err(RecordingError::Foreign(
                label.into(),
                format!("no {topic} channel"),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::runner::{MissionSpec, Stepper};
    use rand::{Rng, SeedableRng};

    /// A short pacom mission's log: 300 simulator steps.
    fn short_log(path: &Path) {
        let world = drivers::World::builtin("pacom").unwrap().unwrap();
        let spec = MissionSpec::new(world, engine::Strategy::Combined, 2);
        let mut stepper = Stepper::new(&spec).unwrap();
        stepper.recorder = Some(crate::recording::start_run(path, &spec, &stepper).unwrap());
        for _ in 0..300 {
            stepper.step().unwrap();
            stepper.engine.drain_events().for_each(drop);
        }
        let recorder = stepper.recorder.take().unwrap();
        recorder
            .finish(digest::engine_figures(&stepper.engine), Vec::new())
            .unwrap();
    }

    #[test]
    fn a_short_log_replays_and_mutated_ones_never_panic() {
        let dir = std::env::temp_dir().join(format!("mcap-replay-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("short.mcap");
        short_log(&path);
        let report = replay(&path, &Limits::default(), false).unwrap();
        assert!(report.identical(), "{report:?}");
        assert!(
            report.frames > 500 && report.command_messages > 100,
            "{report:?}"
        );
        assert!(report.figures_compared >= 9);

        let good = std::fs::read(&path).unwrap();
        let bad = dir.join("mutated.mcap");
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
        let (mut errors, mut diverged) = (0, 0);
        for _ in 0..60 {
            let mut bytes = good.clone();
            for _ in 0..rng.random_range(1..8) {
                let at = rng.random_range(0..bytes.len());
                bytes[at] = rng.random();
            }
            if rng.random_bool(0.3) {
                bytes.truncate(rng.random_range(0..bytes.len()));
            }
            std::fs::write(&bad, &bytes).unwrap();
            match replay(&bad, &Limits::default(), rng.random_bool(0.5)) {
                Ok(r) if !r.identical() => diverged += 1,
                Ok(_) => {}
                Err(e) => {
                    assert!(e.to_string().contains("mutated.mcap"), "{e}");
                    errors += 1;
                }
            }
        }
        // Most mutations break a CRC or a record: an error naming the file.
        assert!(errors > 30, "{errors} errors, {diverged} divergences");
        std::fs::remove_dir_all(&dir).ok();
    }
}
