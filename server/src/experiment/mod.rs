//! `mission-control experiment`: every (world, strategy, planner, seed) of a plan run headless in
//! parallel, and what they measured as files: each result JSON, a CSV of their figures, a
//! markdown summary and plots (docs/experiments.md).

pub mod csv;
pub mod curves;
pub mod manifest;
pub mod merge;
pub mod milestones;
pub mod plan;
pub mod plots;
pub mod pool;
pub mod record;
pub mod shard;
pub mod summary;
pub mod trajectory_plot;

use std::ops::ControlFlow;
use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use clap::{Args, Subcommand};

use crate::cli::UsageError;
use crate::runner::{self, MissionSpec};
pub use plan::{Plan, Task};
pub use record::Record;
pub use shard::Shard;

#[derive(Debug, Args, Clone)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct ExperimentArgs {
    #[command(subcommand)]
    pub command: Option<ExperimentCommand>,
    /// Comma-separated worlds: built-in names (see `worlds`), world JSON / map_server YAML
    /// files, or `@FILE`: the worlds listed in FILE, one per line (e.g.
    /// `@worlds/large/suite.txt`).
    #[arg(long, default_value = "pacom,office,house")]
    pub worlds: String,
    /// Comma-separated strategies: vision, frontier, combined, nearest-frontier, explore-lite.
    #[arg(
        long,
        default_value = "vision,frontier,combined,nearest-frontier,explore-lite"
    )]
    pub strategies: String,
    /// Comma-separated planners of the sampling strategies: paper, tour.
    #[arg(long, default_value = "tour")]
    pub planners: String,
    /// Seeds: inclusive ranges and single seeds, comma-separated (`1-10`, `1,4,7-9`).
    #[arg(long, default_value = "1-10")]
    pub seeds: String,
    /// Output folder (created if missing): results/, results.csv, summary.md, *.png.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Missions run at once (default: the number of cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Simulated seconds after which a mission stops with outcome `timeout`.
    #[arg(long, default_value_t = 3600.0, allow_negative_numbers = true)]
    pub max_sim_time: f64,
    /// Run only the K-th of N slices of the plan (1-based, e.g. `--shard 2/8`); combine the
    /// shards' folders with `experiment merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
}

#[derive(Debug, Subcommand, Clone)]
pub enum ExperimentCommand {
    /// Combine the folders of an experiment's shards (`--shard K/N`) into the files one
    /// unsharded run would have written.
    Merge(merge::MergeArgs),
}

/// One mission of the experiment and what came of it.
#[derive(Debug, Clone)]
pub struct Run {
    pub world: String,
    pub strategy: String,
    pub planner: String,
    pub seed: u64,
    /// The result's figures, read back from its JSON, or why the mission failed (`error` in
    /// the CSV).
    pub result: Result<Box<Record>, String>,
    /// The result JSON as written to `results/` (none for a failed mission).
    pub json: Option<String>,
    pub wall_time_s: f64,
    /// The robot's path (the engine's pose estimate, `[x, y]` in metres), kept for the first
    /// seed only: the trajectory figures show it.
    pub trajectory: Option<Vec<[f64; 2]>>,
}

impl Run {
    /// `<world>-<strategy>-<planner>-<seed>`, safe as a file name.
    pub fn file_stem(&self) -> String {
        stem(&self.world, &self.strategy, &self.planner, self.seed)
    }
}

/// `<world>-<strategy>-<planner>-<seed>`, safe as a file name.
pub fn stem(world: &str, strategy: &str, planner: &str, seed: u64) -> String {
    format!(
        "{}-{}-{}-{seed}",
        file_safe(world),
        file_safe(strategy),
        file_safe(planner)
    )
}

/// `name` with every character but ASCII letters, digits, `-`, `_` and `.` made `_`.
pub fn file_safe(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The folders of an experiment's output that hold one file per run.
pub const RESULTS_DIR: &str = "results";
pub const ERRORS_DIR: &str = "errors";
pub const TRAJECTORIES_DIR: &str = "trajectories";

pub fn run(args: &ExperimentArgs) -> anyhow::Result<()> {
    if let Some(ExperimentCommand::Merge(merge_args)) = &args.command {
        return merge::run(merge_args);
    }
    let plan = Plan::from_args(args)?;
    for dir in [RESULTS_DIR, ERRORS_DIR, TRAJECTORIES_DIR] {
        let path = plan.out.join(dir);
        std::fs::create_dir_all(&path)
            .map_err(|e| UsageError(format!("--out: cannot create {}: {e}", path.display())))?;
    }
    let json = serde_json::to_string_pretty(&manifest::Manifest::of(&plan))
        .context("serialising the plan")?;
    write(&plan.out.join(manifest::FILE_NAME), &(json + "\n"))?;
    let runs = run_all(&plan)?;
    finish(&plan, &runs)
}

/// Writes the CSV, the summary and the plots of `runs`, and reports failures.
pub fn finish(plan: &Plan, runs: &[Run]) -> anyhow::Result<()> {
    let failed = runs.iter().filter(|r| r.result.is_err()).count();
    write(&plan.out.join("results.csv"), &csv::render(runs))?;
    write(&plan.out.join("summary.md"), &summary::render(plan, runs))?;
    plots::write_all(plan, runs, &plan.out)?;
    eprintln!(
        "{} runs, {failed} failed: {}",
        runs.len(),
        plan.out.display()
    );
    if failed > 0 {
        anyhow::bail!(
            "{failed} of {} runs failed (outcome `error` in results.csv)",
            runs.len()
        );
    }
    Ok(())
}

/// Writes a run's own files: its result JSON (or, failed, its error message) and its path.
pub fn write_run_files(out: &Path, run: &Run) -> anyhow::Result<()> {
    let stem = run.file_stem();
    match (&run.result, &run.json) {
        (Ok(_), Some(json)) => write(&out.join(RESULTS_DIR).join(format!("{stem}.json")), json)?,
        (Err(message), _) => write(
            &out.join(ERRORS_DIR).join(format!("{stem}.txt")),
            &format!("{message}\n"),
        )?,
        (Ok(_), None) => anyhow::bail!("internal error: {stem} has a result but no JSON"),
    }
    if let Some(path) = &run.trajectory {
        let json = serde_json::to_string(path).context("serialising a trajectory")?;
        write(
            &out.join(TRAJECTORIES_DIR).join(format!("{stem}.json")),
            &(json + "\n"),
        )?;
    }
    Ok(())
}

/// Runs every task of the plan's shard, writes each run's files as it comes and reports
/// progress on stderr. Returns the runs in the plan's order.
fn run_all(plan: &Plan) -> anyhow::Result<Vec<Run>> {
    let tasks = plan.shard_tasks();
    let n = tasks.len();
    let start = Instant::now();
    let mut runs: Vec<Option<Run>> = vec![None; n];
    let mut finished = 0;
    let mut write_error = None;
    pool::run(
        &tasks,
        plan.jobs,
        |task| run_one(plan, task),
        |i, run| {
            finished += 1;
            eprintln!(
                "{}",
                progress_line(finished, n, &run, start.elapsed().as_secs_f64())
            );
            if let Err(e) = write_run_files(&plan.out, &run) {
                write_error.get_or_insert(e);
                return ControlFlow::Break(());
            }
            runs[i] = Some(run);
            ControlFlow::Continue(())
        },
    );
    if let Some(e) = write_error {
        return Err(e);
    }
    runs.into_iter()
        .collect::<Option<Vec<Run>>>()
        .context("internal error: a run was not reported")
}

fn run_one(plan: &Plan, task: &Task) -> Run {
    let world = &plan.worlds[task.world];
    let strategy = plan.strategies[task.strategy];
    let planner = plan.planners[task.planner];
    let mut spec = MissionSpec::new(world.clone(), strategy, task.seed);
    spec.max_sim_time_s = plan.max_sim_time_s;
    spec.engine.planner = planner;
    let keep_trajectory = plan.seeds.first() == Some(&task.seed);
    let mut trajectory: Vec<[f64; 2]> = Vec::new();
    let start = Instant::now();
    let observe = |_: &drivers::Simulator, engine: &engine::Engine| {
        // The engine's trajectory only grows: copy what is new since the last step.
        let points = engine.trajectory();
        if keep_trajectory && points.len() > trajectory.len() {
            let new = &points[trajectory.len()..];
            trajectory.extend(new.iter().map(|p| [p.x, p.y]));
        }
    };
    // A panic is a bug, but one mission's must not lose the others' results.
    let outcome =
        match std::panic::catch_unwind(AssertUnwindSafe(|| runner::run_observed(&spec, observe))) {
            Ok(Ok(result)) => serde_json::to_string_pretty(&result)
                .map_err(|e| format!("serialising the result: {e}")),
            Ok(Err(e)) => Err(e.to_string()),
            Err(panic) => Err(format!("panicked: {}", panic_message(panic.as_ref()))),
        };
    // The figures are read back from the JSON text, as `experiment merge` reads them.
    let (result, json) = match outcome {
        Ok(text) => {
            let json = text + "\n";
            (Record::parse(&json).map(Box::new), Some(json))
        }
        Err(e) => (Err(e), None),
    };
    Run {
        world: world.name.clone(),
        strategy: strategy.name().to_string(),
        planner: planner.name().to_string(),
        seed: task.seed,
        json: json.filter(|_| result.is_ok()),
        result,
        wall_time_s: start.elapsed().as_secs_f64(),
        trajectory: keep_trajectory.then_some(trajectory),
    }
}

fn panic_message(panic: &(dyn std::any::Any + Send)) -> &str {
    panic
        .downcast_ref::<&str>()
        .copied()
        .or_else(|| panic.downcast_ref::<String>().map(String::as_str))
        .unwrap_or("")
}

/// `[k/n] world strategy planner seed: outcome (wall s) — elapsed Ns, ~Ms left`.
pub fn progress_line(k: usize, n: usize, run: &Run, elapsed_s: f64) -> String {
    let outcome = match &run.result {
        Ok(r) => r.outcome.name().to_string(),
        Err(e) => format!("error: {e}"),
    };
    let left_s = elapsed_s / k.max(1) as f64 * n.saturating_sub(k) as f64;
    format!(
        "[{k}/{n}] {} {} {} {}: {outcome} ({:.2} s wall) — elapsed {elapsed_s:.0} s, ~{left_s:.0} s left",
        run.world, run.strategy, run.planner, run.seed, run.wall_time_s
    )
}

fn write(path: &Path, text: &str) -> anyhow::Result<()> {
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use engine::Strategy;

    #[test]
    fn a_failed_mission_is_an_error_run_with_its_message() {
        let plan = Plan {
            worlds: vec![drivers::World::resolve("pacom", None).expect("built-in")],
            world_sources: vec!["pacom".into()],
            strategies: vec![Strategy::Vision],
            planners: vec![engine::Planner::Paper],
            seeds: vec![3],
            out: PathBuf::new(),
            jobs: 1,
            // Checked by the flags, so only a plan made in code can fail this way.
            max_sim_time_s: -1.0,
            shard: Shard::WHOLE,
        };
        let run = run_one(&plan, &plan.tasks()[0]);
        let message = run.result.as_ref().expect_err("fails");
        assert!(message.contains("max-sim-time"), "{message}");
        assert_eq!(run.file_stem(), "pacom-vision-paper-3");
        let line = progress_line(1, 3, &run, 2.0);
        assert!(
            line.starts_with("[1/3] pacom vision paper 3: error: "),
            "{line}"
        );
        assert!(line.ends_with("— elapsed 2 s, ~4 s left"), "{line}");
    }

    #[test]
    fn names_are_made_safe_for_files() {
        assert_eq!(file_safe("nearest-frontier"), "nearest-frontier");
        assert_eq!(file_safe("my map/v1.2é"), "my_map_v1.2_");
    }
}
