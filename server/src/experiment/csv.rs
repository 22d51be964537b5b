//! `results.csv`: one row per run with its result's scalar figures, sorted by world, strategy,
//! planner and seed. Numbers are written in Rust's shortest round-trip form, so they parse back to the
//! result JSON's values exactly; a missing value (no error without true positives, a level
//! never reached, a failed run's figures) is an empty field.

use super::milestones::Milestones;
use super::record::Record;
use super::Run;

type Figure = fn(&Record, &Milestones) -> String;

/// The columns after `world, strategy, planner, seed, outcome`; `error` comes last.
const FIGURES: &[(&str, Figure)] = &[
    ("sim_time_s", |r, _| num(r.sim_time_s)),
    ("path_length_m", |r, _| num(r.path_length_m)),
    ("decisions", |r, _| r.decisions.to_string()),
    ("collisions", |r, _| r.collisions.to_string()),
    ("laser_coverage", |r, _| num(r.laser_coverage)),
    ("camera_coverage", |r, _| num(r.camera_coverage)),
    ("free_area_m2", |r, _| num(r.free_area_m2)),
    ("laser_coverage_reachable", |r, _| {
        num(r.laser_coverage_reachable)
    }),
    ("camera_coverage_reachable", |r, _| {
        num(r.camera_coverage_reachable)
    }),
    ("reachable_area_m2", |r, _| num(r.reachable_area_m2)),
    ("wall_time_s", |r, _| num(r.wall_time_s)),
    ("decision_ms_median", |r, _| num(r.decision_ms.median)),
    ("decision_ms_p95", |r, _| num(r.decision_ms.p95)),
    ("objects_recall", |r, _| num(r.objects.after.recall)),
    ("objects_precision", |r, _| num(r.objects.after.precision)),
    ("objects_mean_error_m", |r, _| {
        opt(r.objects.after.mean_error_m)
    }),
    ("objects_before_recall", |r, _| {
        num(r.objects.before_improvement.recall)
    }),
    ("objects_before_precision", |r, _| {
        num(r.objects.before_improvement.precision)
    }),
    ("objects_before_mean_error_m", |r, _| {
        opt(r.objects.before_improvement.mean_error_m)
    }),
    ("rooms_detected", |r, _| r.rooms.detected.to_string()),
    ("rooms_truth_count", |r, _| {
        r.rooms.truth_count.map_or(String::new(), |n| n.to_string())
    }),
    ("rooms_match_fraction", |r, _| opt(r.rooms.match_fraction)),
    ("camera_95_time_s", |_, m| opt(m.camera.map(|m| m.time_s))),
    ("camera_95_distance_m", |_, m| {
        opt(m.camera.map(|m| m.distance_m))
    }),
    ("laser_99_time_s", |_, m| opt(m.laser.map(|m| m.time_s))),
    ("laser_99_distance_m", |_, m| {
        opt(m.laser.map(|m| m.distance_m))
    }),
];

/// The column names, in order.
pub fn header() -> Vec<&'static str> {
    let mut names = vec!["world", "strategy", "planner", "seed", "outcome"];
    names.extend(FIGURES.iter().map(|(name, _)| *name));
    names.push("error");
    names
}

pub fn render(runs: &[Run]) -> String {
    let mut sorted: Vec<&Run> = runs.iter().collect();
    sorted.sort_by(|a, b| {
        (&a.world, &a.strategy, &a.planner, a.seed).cmp(&(
            &b.world,
            &b.strategy,
            &b.planner,
            b.seed,
        ))
    });
    let mut text = header().join(",") + "\n";
    for run in sorted {
        text += &row(run).join(",");
        text.push('\n');
    }
    text
}

fn row(run: &Run) -> Vec<String> {
    let mut fields = vec![
        field(&run.world),
        field(&run.strategy),
        field(&run.planner),
        run.seed.to_string(),
    ];
    match &run.result {
        Ok(result) => {
            let milestones = Milestones::of(result);
            fields.push(result.outcome.name().to_string());
            fields.extend(FIGURES.iter().map(|(_, f)| f(result, &milestones)));
            fields.push(String::new());
        }
        Err(message) => {
            fields.push("error".to_string());
            fields.extend(FIGURES.iter().map(|_| String::new()));
            fields.push(field(message));
        }
    }
    fields
}

fn num(x: f64) -> String {
    x.to_string()
}

fn opt(x: Option<f64>) -> String {
    x.map_or(String::new(), num)
}

/// RFC 4180: quoted when it holds a comma, a quote or a line break, quotes doubled.
fn field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn failed(world: &str, strategy: &str, seed: u64, message: &str) -> Run {
        Run {
            world: world.into(),
            strategy: strategy.into(),
            planner: "tour".into(),
            seed,
            result: Err(message.into()),
            json: None,
            wall_time_s: 0.1,
            trajectory: None,
        }
    }

    #[test]
    fn rows_are_sorted_and_a_failed_run_is_an_error_row() {
        let runs = [
            failed("pacom", "vision", 10, "simulator: boom, \"bad\""),
            failed("office", "vision", 1, "x"),
            failed("pacom", "vision", 2, "y"),
            failed("pacom", "frontier", 1, "z"),
        ];
        let text = render(&runs);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 5);
        assert_eq!(lines[0], header().join(","));
        let keys: Vec<String> = lines[1..]
            .iter()
            .map(|l| l.split(',').take(4).collect::<Vec<_>>().join(" "))
            .collect();
        assert_eq!(
            keys,
            [
                "office vision tour 1",
                "pacom frontier tour 1",
                "pacom vision tour 2",
                "pacom vision tour 10"
            ]
        );
        assert!(lines[4].starts_with("pacom,vision,tour,10,error,,"));
        assert!(lines[4].ends_with(",\"simulator: boom, \"\"bad\"\"\""));
        assert_eq!(lines[2].split(',').count(), header().len());
    }

    #[test]
    fn numbers_round_trip() {
        for x in [0.1 + 0.2, 1.0 / 3.0, 1e-12, 12345.678, 0.0] {
            assert_eq!(num(x).parse::<f64>(), Ok(x));
        }
        assert_eq!(opt(None), "");
    }
}
