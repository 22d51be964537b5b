//! `summary.md`: per world, one markdown table with a row per planner and strategy, grouped by
//! planner: means and sample standard deviations over the runs that did not fail.

use std::fmt::Write as _;

use super::milestones::{Milestone, Milestones, CAMERA_LEVEL, LASER_LEVEL};
use super::record::Record;
use super::{Plan, Run};

const HEADER: &str = "| planner | strategy | runs | outcomes | laser coverage | camera coverage \
    | camera 95 %: path m | camera 95 %: sim time s | laser 99 %: path m | laser 99 %: sim time s \
    | decisions | object recall | object precision | object mean error mm | decision ms median |";

pub fn render(plan: &Plan, runs: &[Run]) -> String {
    let mut text = String::from("# Experiment summary\n\n");
    let strategies: Vec<&str> = plan.strategies.iter().map(|s| s.name()).collect();
    let planners: Vec<&str> = plan.planners.iter().map(|p| p.name()).collect();
    let _ = writeln!(
        text,
        "Strategies {}; planners {}; seeds {}; at most {} s simulated per mission.\n",
        strategies.join(", "),
        planners.join(", "),
        seed_ranges(&plan.seeds),
        plan.max_sim_time_s
    );
    if plan.shard != super::Shard::WHOLE {
        let _ = writeln!(
            text,
            "Shard {} of the plan: {} of its {} runs (`experiment merge` combines the shards).\n",
            plan.shard,
            runs.len(),
            plan.tasks().len()
        );
    }
    let _ = writeln!(
        text,
        "Each cell: mean ± sample standard deviation over the runs that did not fail. \
         Coverage levels ({:.0} % camera, {:.0} % laser): path length and simulated time at \
         the first sample at or above them, over the runs that reached them. Object error: \
         over runs with a true positive. Decision time: median of the runs' medians.",
        100.0 * CAMERA_LEVEL,
        100.0 * LASER_LEVEL
    );
    for world in &plan.worlds {
        let _ = write!(text, "\n## {}\n\n{HEADER}\n", world.name);
        text += &"|---".repeat(HEADER.matches(" | ").count() + 1);
        text += "|\n";
        for planner in &planners {
            for strategy in &strategies {
                let of_row: Vec<&Run> = runs
                    .iter()
                    .filter(|r| {
                        r.world == world.name && r.strategy == *strategy && r.planner == *planner
                    })
                    .collect();
                text += &row(planner, strategy, &of_row);
                text.push('\n');
            }
        }
    }
    text
}

fn row(planner: &str, strategy: &str, runs: &[&Run]) -> String {
    let ok: Vec<&Record> = runs
        .iter()
        .filter_map(|r| r.result.as_deref().ok())
        .collect();
    let figure = |f: fn(&Record) -> f64, decimals| {
        mean_sd(&ok.iter().map(|r| f(r)).collect::<Vec<_>>(), decimals)
    };
    let milestones: Vec<Milestones> = ok.iter().map(|r| Milestones::of(r)).collect();
    let level = |pick: fn(&Milestones) -> Option<Milestone>, f: fn(&Milestone) -> f64, d| {
        let reached: Vec<f64> = milestones.iter().filter_map(pick).map(|m| f(&m)).collect();
        let missed = milestones.len() - reached.len();
        match (reached.is_empty(), missed) {
            _ if milestones.is_empty() => "-".to_string(),
            (true, _) => format!("not reached in {missed}/{} runs", milestones.len()),
            (false, 0) => mean_sd(&reached, d),
            (false, _) => format!(
                "{} (not reached in {missed}/{} runs)",
                mean_sd(&reached, d),
                milestones.len()
            ),
        }
    };
    let errors_mm: Vec<f64> = ok
        .iter()
        .filter_map(|r| r.objects.after.mean_error_m)
        .map(|e| 1000.0 * e)
        .collect();
    let mut medians: Vec<f64> = ok.iter().map(|r| r.decision_ms.median).collect();
    medians.sort_by(f64::total_cmp);
    let median = medians
        .get(medians.len() / 2)
        .map_or("-".to_string(), |m| format!("{m:.2}"));
    let cells = [
        planner.to_string(),
        strategy.to_string(),
        runs.len().to_string(),
        outcomes(runs),
        figure(|r| r.laser_coverage, 3),
        figure(|r| r.camera_coverage, 3),
        level(|m| m.camera, |m| m.distance_m, 1),
        level(|m| m.camera, |m| m.time_s, 0),
        level(|m| m.laser, |m| m.distance_m, 1),
        level(|m| m.laser, |m| m.time_s, 0),
        figure(|r| r.decisions as f64, 1),
        figure(|r| r.objects.after.recall, 2),
        figure(|r| r.objects.after.precision, 2),
        mean_sd(&errors_mm, 1),
        median,
    ];
    format!("| {} |", cells.join(" | "))
}

/// `3 complete, 1 timeout`, in order of first appearance.
fn outcomes(runs: &[&Run]) -> String {
    let mut counts: Vec<(&str, usize)> = Vec::new();
    for run in runs {
        let name = run.result.as_ref().map_or("error", |r| r.outcome.name());
        match counts.iter_mut().find(|(n, _)| *n == name) {
            Some((_, count)) => *count += 1,
            None => counts.push((name, 1)),
        }
    }
    let parts: Vec<String> = counts.iter().map(|(n, c)| format!("{c} {n}")).collect();
    parts.join(", ")
}

/// `mean ± sd` (sample standard deviation; 0 for one value), `-` for none.
pub fn mean_sd(values: &[f64], decimals: usize) -> String {
    if values.is_empty() {
        return "-".to_string();
    }
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let sd = if values.len() > 1 {
        (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    } else {
        0.0
    };
    format!("{mean:.decimals$} ± {sd:.decimals$}")
}

/// `1-10, 12`: seeds as inclusive runs of consecutive ones.
fn seed_ranges(seeds: &[u64]) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut i = 0;
    while i < seeds.len() {
        let mut j = i;
        while j + 1 < seeds.len() && seeds[j + 1] == seeds[j] + 1 {
            j += 1;
        }
        parts.push(if j == i {
            seeds[i].to_string()
        } else {
            format!("{}-{}", seeds[i], seeds[j])
        });
        i = j + 1;
    }
    parts.join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_and_sample_deviation() {
        assert_eq!(mean_sd(&[1.0, 2.0, 3.0], 2), "2.00 ± 1.00");
        assert_eq!(mean_sd(&[0.5], 3), "0.500 ± 0.000");
        assert_eq!(mean_sd(&[], 1), "-");
    }

    #[test]
    fn seeds_are_written_as_ranges() {
        assert_eq!(seed_ranges(&[1, 2, 3, 5, 7, 8]), "1-3, 5, 7-8");
        assert_eq!(seed_ranges(&[]), "");
    }
}
