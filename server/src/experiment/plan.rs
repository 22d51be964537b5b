//! What an experiment runs, from its flags, every flag checked before anything runs.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use drivers::World;

use super::manifest::Manifest;
use super::shard::Shard;
use super::ExperimentArgs;
use crate::cli::UsageError;
use engine::{Planner, Strategy};

/// Largest world list file (`--worlds @FILE`), bytes.
const MAX_LIST_FILE_BYTES: u64 = 1 << 20;

/// The strategies an experiment may compare: the paper's presets and the classical baselines.
pub const STRATEGY_NAMES: [&str; 5] = [
    "vision",
    "frontier",
    "combined",
    "nearest-frontier",
    "explore-lite",
];

/// At most this many runs in one experiment (a typo like `1-100000` is an error, not a week).
pub const MAX_RUNS: usize = 100_000;

#[derive(Debug, Clone)]
pub struct Plan {
    /// In the order given; names unique (they name the output files).
    pub worlds: Vec<World>,
    /// Where each world came from: its built-in name or its file's absolute path.
    pub world_sources: Vec<String>,
    pub strategies: Vec<Strategy>,
    pub planners: Vec<Planner>,
    pub seeds: Vec<u64>,
    pub out: PathBuf,
    pub jobs: usize,
    pub max_sim_time_s: f64,
    /// The slice of the tasks this run does ([`Shard::WHOLE`]: all of them).
    pub shard: Shard,
}

/// One mission of the experiment, by index into the plan's lists.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Task {
    pub world: usize,
    pub strategy: usize,
    pub planner: usize,
    pub seed: u64,
}

impl Plan {
    pub fn from_args(args: &ExperimentArgs) -> Result<Self, UsageError> {
        let strategies = list("--strategies", &args.strategies)?
            .into_iter()
            .map(parse_strategy)
            .collect::<Result<Vec<_>, _>>()?;
        let planners = list("--planners", &args.planners)?
            .into_iter()
            .map(|p| crate::cli::parse_planner("--planners", p))
            .collect::<Result<Vec<_>, _>>()?;
        let seeds = parse_seeds(&args.seeds).map_err(|e| UsageError(format!("--seeds: {e}")))?;
        let jobs = match args.jobs {
            Some(0) => return Err(UsageError("--jobs: must be at least 1".into())),
            Some(n) => n,
            None => std::thread::available_parallelism().map_or(1, usize::from),
        };
        let shard = match &args.shard {
            Some(text) => Shard::parse(text).map_err(|e| UsageError(format!("--shard: {e}")))?,
            None => Shard::WHOLE,
        };
        let out = args
            .out
            .clone()
            .ok_or_else(|| UsageError("--out: the output folder is required".into()))?;
        let sources = world_items(&args.worlds)?;
        let mut plan = Self::build(
            &sources,
            "--worlds",
            strategies,
            planners,
            seeds,
            args.max_sim_time,
        )?;
        plan.out = out;
        plan.jobs = jobs;
        plan.shard = shard;
        Ok(plan)
    }

    /// The whole plan a shard's `plan.json` describes (worlds loaded again); `label` names the
    /// file in errors.
    pub fn from_manifest(manifest: &Manifest, label: &str) -> Result<Self, UsageError> {
        let strategies = manifest
            .strategies
            .iter()
            .map(|s| parse_strategy(s))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| UsageError(format!("{label}: {}", e.0)))?;
        let planners = manifest
            .planners
            .iter()
            .map(|p| crate::cli::parse_planner("planners", p))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| UsageError(format!("{label}: {}", e.0)))?;
        Self::build(
            &manifest.worlds,
            label,
            strategies,
            planners,
            manifest.seeds.clone(),
            manifest.max_sim_time_s,
        )
    }

    fn build(
        sources: &[String],
        label: &str,
        strategies: Vec<Strategy>,
        planners: Vec<Planner>,
        seeds: Vec<u64>,
        max_sim_time_s: f64,
    ) -> Result<Self, UsageError> {
        if !(max_sim_time_s.is_finite() && max_sim_time_s > 0.0) {
            return Err(UsageError(format!(
                "--max-sim-time: must be a positive number of seconds, got {max_sim_time_s}"
            )));
        }
        let mut worlds = Vec::new();
        let mut world_sources = Vec::new();
        for name in sources {
            let world =
                World::resolve(name, None).map_err(|e| UsageError(format!("{label}: {e}")))?;
            if worlds.iter().any(|w: &World| w.name == world.name) {
                return Err(UsageError(format!(
                    "{label}: two worlds named {:?} (their names name the output files)",
                    world.name
                )));
            }
            // A file by its absolute path, so that `experiment merge` finds it from anywhere.
            let source = if World::builtin_names().contains(&name.as_str()) {
                name.clone()
            } else {
                std::fs::canonicalize(name)
                    .map_or_else(|_| name.clone(), |p| p.display().to_string())
            };
            worlds.push(world);
            world_sources.push(source);
        }
        let runs = worlds.len() * strategies.len() * planners.len() * seeds.len();
        if runs > MAX_RUNS {
            return Err(UsageError(format!(
                "--seeds: {runs} runs in all, more than {MAX_RUNS}"
            )));
        }
        Ok(Self {
            worlds,
            world_sources,
            strategies,
            planners,
            seeds,
            out: PathBuf::new(),
            jobs: 1,
            max_sim_time_s,
            shard: Shard::WHOLE,
        })
    }

    /// Every (world, strategy, planner, seed), worlds outermost, in the order given.
    pub fn tasks(&self) -> Vec<Task> {
        let mut tasks = Vec::new();
        for world in 0..self.worlds.len() {
            for strategy in 0..self.strategies.len() {
                for planner in 0..self.planners.len() {
                    for &seed in &self.seeds {
                        tasks.push(Task {
                            world,
                            strategy,
                            planner,
                            seed,
                        });
                    }
                }
            }
        }
        tasks
    }

    /// The tasks of this run's shard, in the plan's order.
    pub fn shard_tasks(&self) -> Vec<Task> {
        let shard = self.shard;
        self.tasks()
            .into_iter()
            .enumerate()
            .filter(|(i, _)| shard.contains(*i))
            .map(|(_, t)| t)
            .collect()
    }
}

/// `--worlds`: names and files, where an item `@FILE` stands for the worlds listed in FILE
/// (one per line; blank lines and `#` comments skipped; relative paths from FILE's folder).
fn world_items(text: &str) -> Result<Vec<String>, UsageError> {
    let mut out = Vec::new();
    for item in list("--worlds", text)? {
        let Some(file) = item.strip_prefix('@') else {
            out.push(item.to_string());
            continue;
        };
        let path = Path::new(file);
        let listed = drivers::input::read_text_bounded(path, MAX_LIST_FILE_BYTES)
            .map_err(|e| UsageError(format!("--worlds: world list {file}: {e}")))?;
        let base = path.parent().unwrap_or(Path::new(""));
        let before = out.len();
        for line in listed.lines() {
            let entry = line.split('#').next().unwrap_or("").trim();
            if entry.is_empty() {
                continue;
            }
            if World::builtin_names().contains(&entry) || Path::new(entry).is_absolute() {
                out.push(entry.to_string());
            } else {
                out.push(base.join(entry).display().to_string());
            }
        }
        if out.len() == before {
            return Err(UsageError(format!(
                "--worlds: world list {file} lists no world"
            )));
        }
    }
    Ok(out)
}

/// A comma-separated list without empty items, none repeated.
fn list<'a>(flag: &str, text: &'a str) -> Result<Vec<&'a str>, UsageError> {
    let items: Vec<&str> = text.split(',').map(str::trim).collect();
    if items.iter().any(|i| i.is_empty()) {
        return Err(UsageError(format!(
            "{flag}: empty item in {text:?} (expected a comma-separated list)"
        )));
    }
    let mut seen = BTreeSet::new();
    if let Some(twice) = items.iter().find(|i| !seen.insert(**i)) {
        return Err(UsageError(format!("{flag}: {twice:?} given twice")));
    }
    Ok(items)
}

fn parse_strategy(name: &str) -> Result<Strategy, UsageError> {
    Strategy::parse(name)
        .filter(|_| STRATEGY_NAMES.contains(&name))
        .ok_or_else(|| {
            UsageError(format!(
                "--strategies: unknown strategy {name:?} (expected some of {})",
                STRATEGY_NAMES.join(", ")
            ))
        })
}

/// Seeds: a comma-separated list of seeds `N` and inclusive ranges `A-B` (`1-10,20`), in the
/// order given, none repeated.
pub fn parse_seeds(text: &str) -> Result<Vec<u64>, String> {
    let mut seeds = Vec::new();
    let mut seen = BTreeSet::new();
    for item in text.split(',').map(str::trim) {
        if item.is_empty() {
            return Err(format!(
                "empty item in {text:?} (expected seeds like 1-10 or 1,3,5)"
            ));
        }
        let number = |s: &str| {
            s.trim()
                .parse::<u64>()
                .map_err(|_| format!("{s:?} is not a seed (a whole number from 0)"))
        };
        let (first, last) = match item.split_once('-') {
            Some((a, b)) => (number(a)?, number(b)?),
            None => (number(item)?, number(item)?),
        };
        if last < first {
            return Err(format!("range {item:?} goes down (write {last}-{first})"));
        }
        if last - first >= MAX_RUNS as u64 {
            return Err(format!("range {item:?} has more than {MAX_RUNS} seeds"));
        }
        for seed in first..=last {
            if !seen.insert(seed) {
                return Err(format!("seed {seed} given twice"));
            }
            seeds.push(seed);
        }
    }
    Ok(seeds)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_are_ranges_and_lists() {
        assert_eq!(parse_seeds("1-10"), Ok((1..=10).collect()));
        assert_eq!(parse_seeds("3"), Ok(vec![3]));
        assert_eq!(parse_seeds("0-2, 7,9-9"), Ok(vec![0, 1, 2, 7, 9]));
    }

    #[test]
    fn bad_seeds_say_why() {
        assert!(parse_seeds("5-1").unwrap_err().contains("goes down"));
        assert!(parse_seeds("a-b").unwrap_err().contains("\"a\""));
        assert!(parse_seeds("1-").unwrap_err().contains("not a seed"));
        assert!(parse_seeds("-3").unwrap_err().contains("not a seed"));
        assert!(parse_seeds("").unwrap_err().contains("empty"));
        assert!(parse_seeds("1,,2").unwrap_err().contains("empty"));
        assert!(parse_seeds("1-3,2")
            .unwrap_err()
            .contains("seed 2 given twice"));
        assert!(parse_seeds("0-18446744073709551615")
            .unwrap_err()
            .contains("more than"));
    }

    #[test]
    fn every_strategy_but_custom_can_be_compared() {
        let all: Vec<&str> = Strategy::ALL.iter().map(|s| s.name()).collect();
        assert_eq!(all, STRATEGY_NAMES);
        for name in STRATEGY_NAMES {
            assert_eq!(parse_strategy(name).map(Strategy::name).ok(), Some(name));
        }
        // The default of --strategies is every one of them.
        use clap::Args as _;
        let command = ExperimentArgs::augment_args(clap::Command::new("experiment"));
        let default = command
            .get_arguments()
            .find(|a| a.get_id() == "strategies")
            .and_then(|a| a.get_default_values().first()?.to_str().map(String::from));
        assert_eq!(default, Some(STRATEGY_NAMES.join(",")));
    }

    #[test]
    fn world_lists_are_read_relative_to_their_folder() {
        let dir = std::env::temp_dir().join(format!("mc-world-list-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("suite.txt");
        std::fs::write(
            &file,
            "# a suite\npacom\n\nmaps/a.json  # generated\n/abs/b.json\n",
        )
        .unwrap();
        let items = world_items(&format!("office,@{}", file.display())).unwrap();
        assert_eq!(
            items,
            [
                "office".to_string(),
                "pacom".to_string(),
                dir.join("maps/a.json").display().to_string(),
                "/abs/b.json".to_string()
            ]
        );
        std::fs::write(&file, "# nothing\n").unwrap();
        let e = world_items(&format!("@{}", file.display())).unwrap_err().0;
        assert!(e.contains("lists no world"), "{e}");
        let e = world_items("@/nonexistent/suite.txt").unwrap_err().0;
        assert!(
            e.contains("--worlds") && e.contains("/nonexistent/suite.txt"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn lists_and_strategies_are_checked() {
        assert_eq!(list("--worlds", "a, b").ok(), Some(vec!["a", "b"]));
        assert!(list("--worlds", "a,a").unwrap_err().0.contains("twice"));
        assert!(list("--worlds", "").unwrap_err().0.contains("--worlds"));
        assert_eq!(parse_strategy("vision").ok(), Some(Strategy::Vision));
        let e = parse_strategy("custom").unwrap_err().0;
        assert!(e.contains("--strategies") && e.contains("custom"), "{e}");
        assert!(parse_strategy("greedy").unwrap_err().0.contains("greedy"));
    }
}
