//! `mission-control experiment`: a tiny experiment's result JSONs, CSV, summary, plots and
//! progress lines agree with each other; bad flags are one-line errors with status 2.

use std::collections::HashMap;
use std::path::Path;

use serde_json::Value;

use crate::cli::{assert_usage_error, mission_control, stderr_of};
use crate::support::temp_dir;

/// CSV column -> where the same figure is in the result JSON.
const FIGURES: &[(&str, &str)] = &[
    ("seed", "/seed"),
    ("sim_time_s", "/sim_time_s"),
    ("path_length_m", "/path_length_m"),
    ("decisions", "/decisions"),
    ("collisions", "/collisions"),
    ("laser_coverage", "/laser_coverage"),
    ("camera_coverage", "/camera_coverage"),
    ("free_area_m2", "/free_area_m2"),
    ("wall_time_s", "/wall_time_s"),
    ("decision_ms_median", "/decision_ms/median"),
    ("decision_ms_p95", "/decision_ms/p95"),
    ("objects_recall", "/objects/recall"),
    ("objects_precision", "/objects/precision"),
    ("objects_mean_error_m", "/objects/mean_error_m"),
    (
        "objects_before_recall",
        "/objects/before_improvement/recall",
    ),
    (
        "objects_before_precision",
        "/objects/before_improvement/precision",
    ),
    (
        "objects_before_mean_error_m",
        "/objects/before_improvement/mean_error_m",
    ),
    ("rooms_detected", "/rooms/detected"),
    ("rooms_truth_count", "/rooms/truth_count"),
    ("rooms_match_fraction", "/rooms/match_fraction"),
];

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// An empty field is JSON null; anything else the same number. (Both files hold the shortest
/// text that reads back as the same f64, but serde_json's default float parser may land one
/// unit in the last place off, hence the 1e-14 relative tolerance.)
fn assert_same(column: &str, field: &str, json: &Value) {
    if field.is_empty() {
        assert!(
            json.is_null(),
            "{column}: empty in the CSV, {json} in the JSON"
        );
    } else {
        let x: f64 = field
            .parse()
            .unwrap_or_else(|_| panic!("{column}: {field:?}"));
        let y = json
            .as_f64()
            .unwrap_or_else(|| panic!("{column}: {json} in the JSON"));
        assert!(
            (x - y).abs() <= 1e-14 * x.abs().max(y.abs()),
            "{column}: {x} vs {y}"
        );
    }
}

/// (t, distance) of the first series sample with `key` at or above `level`.
fn milestone(result: &Value, key: &str, level: f64) -> (Value, Value) {
    let series = result["series"].as_array().expect("series");
    series
        .iter()
        .find(|s| s[key].as_f64().expect("coverage") >= level)
        .map_or((Value::Null, Value::Null), |s| {
            (s["t"].clone(), s["distance_m"].clone())
        })
}

fn assert_png(path: &Path) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .expect("a PNG");
    let mut pixels = vec![0; reader.output_buffer_size().expect("size")];
    let info = reader.next_frame(&mut pixels).expect("PNG data");
    assert!(
        (300..=3000).contains(&info.width) && (200..=3000).contains(&info.height),
        "{}: {}x{}",
        path.display(),
        info.width,
        info.height
    );
    let drawn = pixels.iter().filter(|&&v| v < 200).count();
    assert!(
        drawn > pixels.len() / 200,
        "{}: almost blank",
        path.display()
    );
}

#[test]
fn a_small_experiment_writes_results_csv_summary_and_plots() {
    let dir = temp_dir("experiment").join("out");
    let o = mission_control(&[
        "experiment",
        "--worlds",
        "pacom",
        "--strategies",
        "vision,frontier",
        "--seeds",
        "1-2",
        "--max-sim-time",
        "200",
        "--jobs",
        "2",
        "--out",
        dir.to_str().expect("utf-8 path"),
    ]);
    let err = stderr_of(&o);
    assert!(o.status.success(), "{err}");
    // Progress: one line per run, numbered 1 to 4 whatever the completion order.
    for k in 1..=4 {
        let line = err
            .lines()
            .find(|l| l.starts_with(&format!("[{k}/4] pacom ")))
            .unwrap_or_else(|| panic!("no progress line {k}: {err}"));
        assert!(line.contains("s wall)") && line.contains("left"), "{line}");
    }

    let csv = read(&dir.join("results.csv"));
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let rows: Vec<HashMap<&str, &str>> = lines
        .map(|l| header.iter().copied().zip(l.split(',')).collect())
        .collect();
    assert_eq!(rows.len(), 4, "{csv}");
    let keys: Vec<String> = rows
        .iter()
        .map(|r| {
            format!(
                "{}-{}-{}-{}",
                r["world"], r["strategy"], r["planner"], r["seed"]
            )
        })
        .collect();
    let expected = [
        "pacom-frontier-tour-1",
        "pacom-frontier-tour-2",
        "pacom-vision-tour-1",
        "pacom-vision-tour-2",
    ];
    assert_eq!(keys, expected, "sorted by world, strategy, planner, seed");
    for (row, key) in rows.iter().zip(&keys) {
        let result: Value =
            serde_json::from_str(&read(&dir.join(format!("results/{key}.json")))).expect("JSON");
        assert_eq!(row["outcome"], result["outcome"], "{key}");
        assert_eq!(row["error"], "");
        for (column, pointer) in FIGURES {
            assert_same(column, row[column], result.pointer(pointer).expect(pointer));
        }
        let (t, d) = milestone(&result, "camera_coverage", 0.95);
        assert_same("camera_95_time_s", row["camera_95_time_s"], &t);
        assert_same("camera_95_distance_m", row["camera_95_distance_m"], &d);
        let (t, d) = milestone(&result, "laser_coverage", 0.99);
        assert_same("laser_99_time_s", row["laser_99_time_s"], &t);
        assert_same("laser_99_distance_m", row["laser_99_distance_m"], &d);
    }
    let entries = std::fs::read_dir(dir.join("results"))
        .expect("results/")
        .count();
    assert_eq!(entries, 4);

    // The summary's pacom table: both strategies, 2 runs each, means as the CSV's.
    let summary = read(&dir.join("summary.md"));
    assert!(summary.contains("## pacom"), "{summary}");
    let table_header: Vec<&str> = summary
        .lines()
        .find(|l| l.starts_with("| planner | strategy |"))
        .expect("table header")
        .split(" | ")
        .collect();
    for strategy in ["vision", "frontier"] {
        let cells: Vec<&str> = summary
            .lines()
            .find(|l| l.starts_with(&format!("| tour | {strategy} |")))
            .unwrap_or_else(|| panic!("no {strategy} row: {summary}"))
            .split(" | ")
            .collect();
        assert_eq!(cells.len(), table_header.len());
        assert_eq!(cells[2], "2");
        for (title, column) in [
            ("laser coverage", "laser_coverage"),
            ("camera coverage", "camera_coverage"),
            ("object recall", "objects_recall"),
        ] {
            let at = table_header.iter().position(|h| *h == title).expect(title);
            let shown: f64 = cells[at]
                .split(" ± ")
                .next()
                .and_then(|m| m.parse().ok())
                .unwrap_or_else(|| panic!("{title}: {:?}", cells[at]));
            let values: Vec<f64> = rows
                .iter()
                .filter(|r| r["strategy"] == strategy)
                .map(|r| r[column].parse().expect("number"))
                .collect();
            let mean = values.iter().sum::<f64>() / values.len() as f64;
            assert!(
                (shown - mean).abs() < 0.006,
                "{strategy} {title}: {shown} vs {mean}"
            );
        }
    }

    for name in [
        "coverage-pacom.png",
        "trajectory-pacom-vision-tour.png",
        "trajectory-pacom-frontier-tour.png",
    ] {
        assert_png(&dir.join(name));
    }
}

#[test]
fn bad_experiment_flags_are_clear_errors_with_status_2() {
    let dir = temp_dir("experiment-bad");
    let out = dir.join("out");
    let out = out.to_str().expect("utf-8 path");
    // Each bad flag with good others (--strategies vision unless it is the bad one).
    let with = |extra: &[&'static str]| -> Vec<String> {
        let mut args = vec!["experiment", "--out", out];
        if !extra.contains(&"--strategies") {
            args.extend(["--strategies", "vision"]);
        }
        args.extend_from_slice(extra);
        args.into_iter().map(String::from).collect()
    };
    let check = |args: Vec<String>, needles: &[&str]| {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        assert_usage_error(&args, needles);
    };
    check(
        with(&["--strategies", "greedy"]),
        &["--strategies", "greedy"],
    );
    check(with(&["--strategies", ""]), &["--strategies"]);
    check(
        with(&["--worlds", "pacom,atlantis"]),
        &["--worlds", "atlantis"],
    );
    check(with(&["--worlds", ""]), &["--worlds"]);
    check(with(&["--seeds", "5-1"]), &["--seeds", "5-1"]);
    check(with(&["--seeds", "a-b"]), &["--seeds", "a"]);
    check(with(&["--seeds", ""]), &["--seeds"]);
    check(with(&["--jobs", "0"]), &["--jobs"]);
    check(with(&["--max-sim-time", "-5"]), &["--max-sim-time"]);
    assert_usage_error(&["experiment", "--seeds", "1"], &["--out"]);
    // An output folder that cannot be made: a path through a file.
    let file = dir.join("a-file");
    std::fs::write(&file, "x").expect("write");
    let through = file.join("out");
    assert_usage_error(
        &[
            "experiment",
            "--strategies",
            "vision",
            "--out",
            through.to_str().expect("utf-8 path"),
        ],
        &["--out", "a-file"],
    );
    assert!(!Path::new(out).exists(), "nothing is written on bad input");
}
