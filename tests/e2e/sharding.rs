//! `experiment --shard K/N` and `experiment merge`: a tiny plan run whole and as two shards
//! merged gives the same results.csv and summary.md (timings aside); bad shards are refused
//! with the file named.

use std::path::{Path, PathBuf};

use crate::cli::{assert_usage_error, mission_control, stderr_of};
use crate::support::temp_dir;

/// Columns and summary cells that are wall-clock timings.
const TIMING_COLUMNS: [&str; 3] = ["wall_time_s", "decision_ms_median", "decision_ms_p95"];

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn experiment(out: &Path, extra: &[&str]) {
    let mut args = vec![
        "experiment",
        "--worlds",
        "pacom",
        "--strategies",
        "vision",
        "--planners",
        "paper,tour",
        "--seeds",
        "1-2",
        "--max-sim-time",
        "40",
        "--jobs",
        "2",
        "--out",
        out.to_str().expect("utf-8 path"),
    ];
    args.extend_from_slice(extra);
    let o = mission_control(&args);
    assert!(o.status.success(), "{args:?}: {}", stderr_of(&o));
}

fn merge(dirs: &[&Path], out: &Path) -> std::process::Output {
    let mut args: Vec<&str> = vec!["experiment", "merge"];
    args.extend(dirs.iter().map(|d| d.to_str().expect("utf-8 path")));
    args.extend(["--out", out.to_str().expect("utf-8 path")]);
    mission_control(&args)
}

/// The CSV without its timing columns.
fn csv_without_timings(text: &str) -> Vec<Vec<String>> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let keep: Vec<usize> = (0..header.len())
        .filter(|&i| !TIMING_COLUMNS.contains(&header[i]))
        .collect();
    std::iter::once(header.join(","))
        .chain(lines.map(String::from))
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            keep.iter().map(|&i| cells[i].to_string()).collect()
        })
        .collect()
}

/// The summary with its last column (the decision time) blanked.
fn summary_without_timings(text: &str) -> Vec<String> {
    text.lines()
        .map(
            |l| match (l.starts_with("| "), l.trim_end().strip_suffix(" |")) {
                (true, Some(row)) => row
                    .rsplit_once(" | ")
                    .map_or(l.to_string(), |(a, _)| a.into()),
                _ => l.to_string(),
            },
        )
        .collect()
}

fn names(dir: PathBuf) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn two_shards_merged_give_the_files_of_one_run() {
    let dir = temp_dir("shards");
    let (whole, s1, s2, merged) = (
        dir.join("whole"),
        dir.join("s1"),
        dir.join("s2"),
        dir.join("merged"),
    );
    experiment(&whole, &[]);
    experiment(&s1, &["--shard", "1/2"]);
    experiment(&s2, &["--shard", "2/2"]);
    // Each shard did half the plan, and says so.
    for s in [&s1, &s2] {
        assert_eq!(names(s.join("results")).len(), 2, "{}", s.display());
        assert!(read(&s.join("summary.md")).contains("of its 4 runs"));
    }
    let o = merge(&[&s2, &s1], &merged);
    assert!(o.status.success(), "{}", stderr_of(&o));
    assert_eq!(
        csv_without_timings(&read(&whole.join("results.csv"))),
        csv_without_timings(&read(&merged.join("results.csv")))
    );
    let summary = read(&merged.join("summary.md"));
    assert!(summary.contains("| paper | vision |") && summary.contains("| tour | vision |"));
    assert_eq!(
        summary_without_timings(&read(&whole.join("summary.md"))),
        summary_without_timings(&summary)
    );
    assert_eq!(names(whole.join("results")), names(merged.join("results")));
    assert_eq!(
        names(merged.join("results")),
        [
            "pacom-vision-paper-1.json",
            "pacom-vision-paper-2.json",
            "pacom-vision-tour-1.json",
            "pacom-vision-tour-2.json"
        ]
    );
    assert_eq!(
        names(whole.clone()),
        names(merged.clone()),
        "the same files"
    );

    // Refused: a shard twice, a missing shard, a whole run with a shard, another plan.
    let bad = dir.join("bad");
    let refused = |dirs: &[&Path], needles: &[&str]| {
        let o = merge(dirs, &bad);
        let err = stderr_of(&o);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        for n in needles {
            assert!(err.contains(n), "{err} should mention {n}");
        }
    };
    refused(
        &[&s1, &s1],
        &["s1/plan.json", "shard 1/2 again", "overlapping"],
    );
    refused(&[&s1], &["shard 2/2 missing"]);
    let o = merge(&[&s1, &s2], &s2);
    assert_eq!(o.status.code(), Some(2), "{}", stderr_of(&o));
    assert!(
        stderr_of(&o).contains("is one of the shards' folders"),
        "{}",
        stderr_of(&o)
    );
    refused(
        &[&whole, &s1],
        &["s1/plan.json", "shard 1/2", "whole/plan.json"],
    );
    let other = dir.join("other");
    std::fs::create_dir_all(&other).expect("mkdir");
    let plan =
        read(&s2.join("plan.json")).replace("\"max_sim_time_s\": 40.0", "\"max_sim_time_s\": 50.0");
    std::fs::write(other.join("plan.json"), plan).expect("write");
    refused(&[&s1, &other], &["other/plan.json", "max-sim-time differ"]);
    // A result of shard 2 copied into shard 1: overlapping.
    let stray = names(s2.join("results"))[0].clone();
    std::fs::copy(
        s2.join("results").join(&stray),
        s1.join("results").join(&stray),
    )
    .expect("copy");
    refused(&[&s1, &s2], &[&stray, "not a task of shard 1/2"]);
    std::fs::remove_file(s1.join("results").join(&stray)).expect("rm");
    // A result gone: named.
    let gone = names(s2.join("results"))[0].clone();
    std::fs::remove_file(s2.join("results").join(&gone)).expect("rm");
    refused(&[&s1, &s2], &[&gone, "missing"]);
    refused(&[&dir.join("nowhere")], &["nowhere/plan.json"]);
}

#[test]
fn bad_shards_and_planners_are_usage_errors() {
    let dir = temp_dir("shards-bad");
    let out = dir.join("out");
    let out = out.to_str().expect("utf-8 path");
    for (shard, needle) in [
        ("0/2", "1-based"),
        ("3/2", "K must be"),
        ("1/0", "N must be"),
        ("two", "K/N"),
    ] {
        assert_usage_error(
            &[
                "experiment",
                "--strategies",
                "vision",
                "--shard",
                shard,
                "--out",
                out,
            ],
            &["--shard", needle],
        );
    }
    assert_usage_error(
        &["experiment", "--planners", "paper,greedy", "--out", out],
        &["--planners", "greedy"],
    );
    assert_usage_error(
        &["experiment", "--planners", "tour,tour", "--out", out],
        &["--planners", "twice"],
    );
    assert_usage_error(&["run", "--planner", "greedy"], &["--planner", "greedy"]);
    assert!(!Path::new(out).exists(), "nothing is written on bad input");
}
