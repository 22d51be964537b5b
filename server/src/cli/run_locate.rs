//! `run --known-map DIR` without `--start-pose`: the robot found on the saved map by matching
//! its first scan against it (`engine::localization::global`), or a usage error that says why
//! not (no place fits, or two do).

use std::path::Path;

use drivers::{RobotDriver, SensorFrame, SimConfig, Simulator};
use engine::localization::global::{locate, GlobalParams};

use super::UsageError;
use crate::runner::MissionSpec;
use crate::saved_state::SavedMission;

/// Where the mission's first scan puts the robot on `saved`'s map.
pub fn locate_on(
    saved: &SavedMission,
    spec: &MissionSpec,
    dir: &Path,
) -> Result<drivers::Pose2, UsageError> {
    let label = |e: String| UsageError(format!("--known-map {}: {e}", dir.display()));
    // The same simulator the mission starts (same world, same seed), so this first scan is
    // the mission's first scan.
    let config = SimConfig {
        seed: engine::seed::derive(spec.seed, engine::seed::SIMULATOR),
        ..spec.sim.clone()
    };
    let mut sim = Simulator::new(spec.world.clone(), config).map_err(|e| label(e.to_string()))?;
    let mut frames = Vec::new();
    sim.poll(&mut frames).map_err(|e| label(e.to_string()))?;
    let scan = frames
        .iter()
        .find_map(|f| match f {
            SensorFrame::Laser(s) => Some(s),
            _ => None,
        })
        .ok_or_else(|| label("the robot sent no scan to match".into()))?;
    let s = &saved.state.grid;
    let grid = engine::OccupancyGrid::from_layers(
        spec.engine.occupancy,
        s.geometry,
        s.log_odds.clone(),
        s.hit_sums.clone(),
        s.trodden.clone(),
    )
    .map_err(label)?;
    let found = locate(
        &grid,
        scan,
        &spec.engine.localization,
        &GlobalParams::default(),
    )
    .map_err(|e| label(format!("{e}: give --start-pose x,y,theta")))?;
    // The scan's robot pose is its odometry pose: the map pose of the robot is the match.
    eprintln!(
        "found on the known map at ({:.2}, {:.2}, {:.2}), {:.0} % of the scan on its walls",
        found.pose.x,
        found.pose.y,
        found.pose.theta,
        found.hit_fraction * 100.0
    );
    Ok(found.pose)
}
