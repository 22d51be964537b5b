//! `plan.json`, written into every experiment's folder: the plan it ran (worlds as loaded,
//! strategies, planners, seeds, the time limit) and its shard. `experiment merge` checks the
//! shards against each other with it and rebuilds the whole plan from it.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::plan::Plan;

pub const FILE_NAME: &str = "plan.json";

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// Built-in names, or world files as absolute paths.
    pub worlds: Vec<String>,
    pub strategies: Vec<String>,
    pub planners: Vec<String>,
    pub seeds: Vec<u64>,
    pub max_sim_time_s: f64,
    /// `K/N`; `1/1` for an unsharded run.
    pub shard: String,
    /// Tasks of the whole plan, and of this shard.
    pub plan_tasks: usize,
    pub shard_tasks: usize,
}

impl Manifest {
    pub fn of(plan: &Plan) -> Self {
        Self {
            worlds: plan.world_sources.clone(),
            strategies: plan
                .strategies
                .iter()
                .map(|s| s.name().to_string())
                .collect(),
            planners: plan.planners.iter().map(|p| p.name().to_string()).collect(),
            seeds: plan.seeds.clone(),
            max_sim_time_s: plan.max_sim_time_s,
            shard: plan.shard.to_string(),
            plan_tasks: plan.tasks().len(),
            shard_tasks: plan.shard_tasks().len(),
        }
    }

    /// Reads `dir/plan.json`; errors name the file.
    pub fn read(dir: &Path) -> Result<Self, String> {
        let path = dir.join(FILE_NAME);
        let text = drivers::input::read_text_bounded(&path, 16 << 20)
            .map_err(|e| format!("{}: {e} (is it an experiment's folder?)", path.display()))?;
        serde_json::from_str(&text)
            .map_err(|e| format!("{}: not an experiment plan: {e}", path.display()))
    }

    /// Which part of the plan differs from `other`'s, if any.
    pub fn difference(&self, other: &Self) -> Option<&'static str> {
        if self.worlds != other.worlds {
            Some("worlds")
        } else if self.strategies != other.strategies {
            Some("strategies")
        } else if self.planners != other.planners {
            Some("planners")
        } else if self.seeds != other.seeds {
            Some("seeds")
        } else if self.max_sim_time_s != other.max_sim_time_s {
            Some("max-sim-time")
        } else if self.plan_tasks != other.plan_tasks {
            Some("number of tasks")
        } else {
            None
        }
    }
}
