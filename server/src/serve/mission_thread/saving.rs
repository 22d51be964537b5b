//! Saving the served mission ("Continue tomorrow", docs/saved-state.md): every
//! [`SAVE_PERIOD_S`] of mission time (at most once per [`MIN_SAVE_INTERVAL`] of wall time, so
//! that a mission at full speed does not save continuously), at every pause and stop, when it
//! finishes and at shutdown, into its own folder of the state directory. The thread only
//! copies the engine's state (milliseconds) and hands it to the writer thread without
//! waiting; when the writer is still busy with earlier saves, this one is skipped and counted.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use drivers::SimResume;

use super::super::drive::Drive;
use super::super::served::Mission;
use super::MissionThread;
use crate::saved_state::writer::{SaveJob, StateWriter};
use crate::saved_state::SavedMission;

/// Mission time between periodic saves.
pub const SAVE_PERIOD_S: f64 = 30.0;
/// Wall time between periodic saves at least.
pub const MIN_SAVE_INTERVAL: Duration = Duration::from_secs(1);

/// The state directory and its writer thread.
#[derive(Debug)]
pub struct Saver {
    pub dir: PathBuf,
    pub writer: StateWriter,
}

/// One mission's saving.
#[derive(Debug, Default)]
pub struct MissionSaving {
    /// Its folder in the state directory.
    pub name: Option<String>,
    /// Mission time of the next periodic save.
    pub next_s: f64,
    pub last: Option<Instant>,
    /// Saved once it was over (finished, failed or stopped): nothing changes after.
    pub saved_over: bool,
}

impl MissionThread {
    /// Saves every mission from now on under `dir` (`None`: not saved).
    pub fn save_into(&mut self, dir: Option<PathBuf>) -> std::io::Result<()> {
        self.saver = match dir {
            Some(dir) => {
                std::fs::create_dir_all(&dir)?;
                Some(Saver {
                    dir,
                    writer: StateWriter::spawn()?,
                })
            }
            None => None,
        };
        Ok(())
    }

    /// The writer's counts, for the API.
    pub fn save_counts(&self) -> Option<std::sync::Arc<crate::saved_state::writer::WriterCounts>> {
        self.saver.as_ref().map(|s| s.writer.counts.clone())
    }

    /// The folder a mission starting now saves into: the one it continues, or its own.
    pub(super) fn start_saving(&mut self) {
        let Some(m) = &mut self.mission else {
            return;
        };
        let name = m.setup.continues.clone().unwrap_or_else(|| {
            crate::saved_state::listing::folder_name(std::time::SystemTime::now(), m.id, &m.label)
        });
        m.saving = MissionSaving {
            name: Some(name),
            next_s: m.drive.time_s() + SAVE_PERIOD_S,
            last: Some(Instant::now()),
            saved_over: false,
        };
    }

    /// A periodic save when due; the last one when the mission is over.
    pub(super) fn save_if_due(&mut self) {
        let Some(m) = &self.mission else {
            return;
        };
        if !m.hold.is_active() {
            if !m.saving.saved_over {
                self.save_now("over");
            }
            return;
        }
        let due = m.hold.is_running()
            && m.drive.time_s() >= m.saving.next_s
            && m.saving
                .last
                .is_none_or(|t| t.elapsed() >= MIN_SAVE_INTERVAL);
        if due {
            self.save_now("periodic");
        }
    }

    /// Saves the mission now (`reason`: periodic, paused, stopped, over, shutdown).
    pub(super) fn save_now(&mut self, reason: &str) {
        let (Some(saver), Some(m)) = (&self.saver, &mut self.mission) else {
            return;
        };
        let Some(name) = m.saving.name.clone() else {
            return;
        };
        if matches!(m.drive, Drive::Replay(_)) {
            return;
        }
        m.saving.next_s = m.drive.time_s() + SAVE_PERIOD_S;
        m.saving.last = Some(Instant::now());
        if !m.hold.is_active() {
            m.saving.saved_over = true;
        }
        if saver.writer.busy() {
            saver.writer.count_dropped();
            tracing::warn!(
                "mission {} not saved ({reason}): the writer is behind",
                m.id
            );
            return;
        }
        let job = SaveJob {
            dir: saver.dir.join(name),
            saved: saved(m, reason),
        };
        saver.writer.offer(job);
    }
}

/// The mission as a saved state.
fn saved(m: &Mission, reason: &str) -> SavedMission {
    let spec = &m.setup.spec;
    let sim = match &m.drive {
        Drive::Sim(s) => Some((
            spec.sim.clone(),
            SimResume {
                pose: s.sim.true_pose(),
                steps: s.sim.steps(),
                distance_m: s.sim.distance_travelled_m(),
                collisions: s.sim.collisions(),
            },
        )),
        _ => None,
    };
    SavedMission {
        state: m.engine.mission_state(),
        world: match &m.drive {
            Drive::Sim(_) => spec.world.name.clone(),
            _ => m.label.clone(),
        },
        strategy: spec.strategy_name.clone(),
        seed: spec.seed,
        engine_config: m.engine.config().clone(),
        sim,
        reason: reason.to_string(),
    }
}
