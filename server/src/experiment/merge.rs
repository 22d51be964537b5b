//! `mission-control experiment merge DIR... --out DIR`: the folders of an experiment's shards
//! combined into the files one unsharded run would have written. Each shard's `plan.json`
//! must describe the same plan, the shards must be distinct and all there, and each must hold
//! a result (`results/<stem>.json`) or an error (`errors/<stem>.txt`) for every task of its
//! slice and nothing else; the result JSONs are the source of truth for every figure.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use clap::Args;

use super::manifest::{self, Manifest};
use super::{
    file_safe, stem, write_run_files, Plan, Record, Run, Shard, ERRORS_DIR, RESULTS_DIR,
    TRAJECTORIES_DIR,
};
use crate::cli::UsageError;

/// Largest result JSON or trajectory read back, bytes (a long mission's is a few MB).
const MAX_FILE_BYTES: u64 = 256 << 20;

#[derive(Debug, Args, Clone)]
pub struct MergeArgs {
    /// The shards' output folders (each written by `experiment --shard K/N --out DIR`).
    #[arg(required = true, value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// The merged output folder (created if missing).
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(args: &MergeArgs) -> anyhow::Result<()> {
    // Merging into a shard's own folder would overwrite the plan.json it is read by.
    let out = std::fs::canonicalize(&args.out).ok();
    if let Some(dir) = args
        .dirs
        .iter()
        .find(|d| out.is_some() && std::fs::canonicalize(d).ok() == out)
    {
        return Err(UsageError(format!(
            "--out {}: is one of the shards' folders ({}); merge into a new folder",
            args.out.display(),
            dir.display()
        ))
        .into());
    }
    let (mut plan, runs) = read_shards(&args.dirs)?;
    plan.out = args.out.clone();
    for dir in [RESULTS_DIR, ERRORS_DIR, TRAJECTORIES_DIR] {
        let path = plan.out.join(dir);
        std::fs::create_dir_all(&path)
            .map_err(|e| UsageError(format!("--out: cannot create {}: {e}", path.display())))?;
    }
    for run in &runs {
        write_run_files(&plan.out, run)?;
    }
    let json = serde_json::to_string_pretty(&Manifest::of(&plan))?;
    std::fs::write(plan.out.join(manifest::FILE_NAME), json + "\n")?;
    super::finish(&plan, &runs)
}

/// The whole plan and every run of it, from the shards' folders.
pub fn read_shards(dirs: &[PathBuf]) -> Result<(Plan, Vec<Run>), UsageError> {
    let mut manifests: Vec<(PathBuf, Manifest, Shard)> = Vec::new();
    for dir in dirs {
        let manifest = Manifest::read(dir).map_err(UsageError)?;
        let label = dir.join(manifest::FILE_NAME).display().to_string();
        let shard = Shard::parse(&manifest.shard)
            .map_err(|e| UsageError(format!("{label}: shard: {e}")))?;
        if let Some((first_dir, first, first_shard)) = manifests.first() {
            let first_label = first_dir.join(manifest::FILE_NAME).display().to_string();
            if let Some(what) = manifest.difference(first) {
                return Err(UsageError(format!(
                    "{label}: not the same experiment as {first_label} (its {what} differ)"
                )));
            }
            if shard.count != first_shard.count {
                return Err(UsageError(format!(
                    "{label}: shard {shard}, but {first_label} is shard {first_shard}: the shards must split the plan the same way"
                )));
            }
        }
        if let Some((other, ..)) = manifests.iter().find(|(_, _, s)| *s == shard) {
            return Err(UsageError(format!(
                "{label}: shard {shard} again (also in {}): overlapping shards",
                other.join(manifest::FILE_NAME).display()
            )));
        }
        manifests.push((dir.clone(), manifest, shard));
    }
    let Some((first_dir, first, first_shard)) = manifests.first() else {
        return Err(UsageError(
            "experiment merge: give the shards' folders".into(),
        ));
    };
    let count = first_shard.count;
    let missing: Vec<String> = (1..=count)
        .filter(|k| !manifests.iter().any(|(_, _, s)| s.index == *k))
        .map(|k| format!("{k}/{count}"))
        .collect();
    if !missing.is_empty() {
        return Err(UsageError(format!(
            "experiment merge: shard {} missing (give every shard's folder)",
            missing.join(", ")
        )));
    }
    let label = first_dir.join(manifest::FILE_NAME).display().to_string();
    let plan = Plan::from_manifest(first, &label)?;
    let by_index: BTreeMap<usize, &Path> = manifests
        .iter()
        .map(|(dir, _, shard)| (shard.index, dir.as_path()))
        .collect();
    let mut runs = Vec::new();
    let mut expected: BTreeMap<usize, Vec<String>> = BTreeMap::new();
    for (i, task) in plan.tasks().iter().enumerate() {
        let shard = Shard::of_task(i, count);
        let dir = by_index.get(&shard.index).copied().unwrap_or(Path::new(""));
        let world = &plan.worlds[task.world].name;
        let strategy = plan.strategies[task.strategy].name();
        let planner = plan.planners[task.planner].name();
        let stem = stem(world, strategy, planner, task.seed);
        runs.push(read_run(dir, &stem, (world, strategy, planner, task.seed))?);
        expected.entry(shard.index).or_default().push(stem);
    }
    // Nothing else in the shards: a file of another slice means they overlap.
    for (index, dir) in &by_index {
        let stems = expected.get(index).map(Vec::as_slice).unwrap_or_default();
        for (sub, ext) in [(RESULTS_DIR, "json"), (ERRORS_DIR, "txt")] {
            for name in list(&dir.join(sub))? {
                let known = name
                    .strip_suffix(&format!(".{ext}"))
                    .is_some_and(|s| stems.iter().any(|t| t == s));
                if !known {
                    return Err(UsageError(format!(
                        "{}: not a task of shard {index}/{count} of this plan (overlapping or mixed-up shards)",
                        dir.join(sub).join(&name).display()
                    )));
                }
            }
        }
    }
    Ok((plan, runs))
}

/// A run's result or error from a shard's folder; errors name the file.
fn read_run(
    dir: &Path,
    stem: &str,
    (world, strategy, planner, seed): (&str, &str, &str, u64),
) -> Result<Run, UsageError> {
    let result_path = dir.join(RESULTS_DIR).join(format!("{stem}.json"));
    let error_path = dir.join(ERRORS_DIR).join(format!("{stem}.txt"));
    let read = |path: &Path| {
        drivers::input::read_text_bounded(path, MAX_FILE_BYTES)
            .map_err(|e| UsageError(format!("{}: {e}", path.display())))
    };
    let (result, json) = match (result_path.exists(), error_path.exists()) {
        (true, true) => {
            return Err(UsageError(format!(
                "{}: the run also has {}; which is it?",
                result_path.display(),
                error_path.display()
            )))
        }
        (true, false) => {
            let json = read(&result_path)?;
            let record = Record::parse(&json)
                .map_err(|e| UsageError(format!("{}: {e}", result_path.display())))?;
            let named = (
                record.world.as_str(),
                record.strategy.as_str(),
                record.planner.as_str(),
                record.seed,
            );
            if (file_safe(named.0), named.1, named.2, named.3)
                != (file_safe(world), strategy, planner, seed)
            {
                return Err(UsageError(format!(
                    "{}: holds {} {} {} seed {}, not the run its name says",
                    result_path.display(),
                    named.0,
                    named.1,
                    named.2,
                    named.3
                )));
            }
            (Ok(Box::new(record)), Some(json))
        }
        (false, true) => (Err(read(&error_path)?.trim_end().to_string()), None),
        (false, false) => {
            return Err(UsageError(format!(
                "{}: missing (and no {}): did that shard finish?",
                result_path.display(),
                error_path.display()
            )))
        }
    };
    let trajectory_path = dir.join(TRAJECTORIES_DIR).join(format!("{stem}.json"));
    let trajectory = if trajectory_path.exists() {
        let text = read(&trajectory_path)?;
        Some(serde_json::from_str(&text).map_err(|e| {
            UsageError(format!(
                "{}: not a trajectory: {e}",
                trajectory_path.display()
            ))
        })?)
    } else {
        None
    };
    let wall_time_s = result.as_ref().map_or(0.0, |r| r.wall_time_s);
    Ok(Run {
        world: world.to_string(),
        strategy: strategy.to_string(),
        planner: planner.to_string(),
        seed,
        result,
        json,
        wall_time_s,
        trajectory,
    })
}

/// File names in `dir`, sorted; none when it does not exist.
fn list(dir: &Path) -> Result<Vec<String>, UsageError> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(Vec::new());
    };
    let mut names = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| UsageError(format!("{}: {e}", dir.display())))?;
        names.push(entry.file_name().to_string_lossy().into_owned());
    }
    names.sort();
    Ok(names)
}
