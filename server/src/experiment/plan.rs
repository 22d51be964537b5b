//! What an experiment runs, from its flags, every flag checked before anything runs.

use std::collections::BTreeSet;
use std::path::PathBuf;

use drivers::World;

use super::ExperimentArgs;
use crate::cli::UsageError;
use engine::Strategy;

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
    pub strategies: Vec<Strategy>,
    pub seeds: Vec<u64>,
    pub out: PathBuf,
    pub jobs: usize,
    pub max_sim_time_s: f64,
}

/// One mission of the experiment, by index into the plan's lists.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Task {
    pub world: usize,
    pub strategy: usize,
    pub seed: u64,
}

impl Plan {
    pub fn from_args(args: &ExperimentArgs) -> Result<Self, UsageError> {
        let strategies = list("--strategies", &args.strategies)?
            .into_iter()
            .map(parse_strategy)
            .collect::<Result<Vec<_>, _>>()?;
        let seeds = parse_seeds(&args.seeds).map_err(|e| UsageError(format!("--seeds: {e}")))?;
        if !(args.max_sim_time.is_finite() && args.max_sim_time > 0.0) {
            return Err(UsageError(format!(
                "--max-sim-time: must be a positive number of seconds, got {}",
                args.max_sim_time
            )));
        }
        let jobs = match args.jobs {
            Some(0) => return Err(UsageError("--jobs: must be at least 1".into())),
            Some(n) => n,
            None => std::thread::available_parallelism().map_or(1, usize::from),
        };
        let mut worlds = Vec::new();
        for name in list("--worlds", &args.worlds)? {
            let world =
                World::resolve(name, None).map_err(|e| UsageError(format!("--worlds: {e}")))?;
            if worlds.iter().any(|w: &World| w.name == world.name) {
                return Err(UsageError(format!(
                    "--worlds: two worlds named {:?} (their names name the output files)",
                    world.name
                )));
            }
            worlds.push(world);
        }
        let runs = worlds.len() * strategies.len() * seeds.len();
        if runs > MAX_RUNS {
            return Err(UsageError(format!(
                "--seeds: {runs} runs in all, more than {MAX_RUNS}"
            )));
        }
        Ok(Self {
            worlds,
            strategies,
            seeds,
            out: args.out.clone(),
            jobs,
            max_sim_time_s: args.max_sim_time,
        })
    }

    /// Every (world, strategy, seed), worlds outermost, in the order given.
    pub fn tasks(&self) -> Vec<Task> {
        let mut tasks = Vec::new();
        for world in 0..self.worlds.len() {
            for strategy in 0..self.strategies.len() {
                for &seed in &self.seeds {
                    tasks.push(Task {
                        world,
                        strategy,
                        seed,
                    });
                }
            }
        }
        tasks
    }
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
