//! The result JSON of each built-in world, pinned: refactors must not change a mission.
//!
//! `tests/golden/results/<world>-<strategy>-<seed>.json` holds the result of a mission with the
//! paper's planner (`--planner paper`), timings stripped. A change that is meant to change missions rewrites them with
//! `UPDATE_GOLDEN=1 cargo test --release -p server --test e2e golden_results`; review the diff.

use std::path::PathBuf;

use engine::{Planner, Strategy};
use serde_json::Value;

use crate::support::run_builtin_with;

/// Wall-clock figures: the only fields that differ between two runs of one seed.
const TIMING_FIELDS: [&str; 2] = ["wall_time_s", "decision_ms"];

/// Floats are compared to this relative tolerance, so that a libm that rounds the last bit
/// differently does not fail the test; a changed decision moves figures far more than this.
const RELATIVE_TOLERANCE: f64 = 1e-9;

fn golden_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/golden/results")
        .join(format!("{name}.json"))
}

fn stripped(result: &server::runner::MissionResult) -> Value {
    let mut value = serde_json::to_value(result).expect("result serialises");
    let object = value.as_object_mut().expect("result is an object");
    for field in TIMING_FIELDS {
        object.remove(field);
    }
    value
}

/// The first place where `actual` differs from `expected`, as a JSON path.
fn first_difference(expected: &Value, actual: &Value, path: &str) -> Option<String> {
    match (expected, actual) {
        (Value::Object(e), Value::Object(a)) => {
            let mut keys: Vec<&String> = e.keys().chain(a.keys()).collect();
            keys.sort();
            keys.dedup();
            keys.into_iter().find_map(|k| match (e.get(k), a.get(k)) {
                (Some(ev), Some(av)) => first_difference(ev, av, &format!("{path}.{k}")),
                (ev, av) => Some(format!("{path}.{k}: expected {ev:?}, got {av:?}")),
            })
        }
        (Value::Array(e), Value::Array(a)) => {
            if e.len() != a.len() {
                return Some(format!(
                    "{path}: {} items expected, got {}",
                    e.len(),
                    a.len()
                ));
            }
            e.iter()
                .zip(a)
                .enumerate()
                .find_map(|(i, (ev, av))| first_difference(ev, av, &format!("{path}[{i}]")))
        }
        (Value::Number(e), Value::Number(a)) => {
            let (e, a) = (
                e.as_f64().unwrap_or(f64::NAN),
                a.as_f64().unwrap_or(f64::NAN),
            );
            let close = (e - a).abs() <= RELATIVE_TOLERANCE * e.abs().max(a.abs()) || e == a;
            (!close).then(|| format!("{path}: expected {e}, got {a}"))
        }
        (e, a) => (e != a).then(|| format!("{path}: expected {e}, got {a}")),
    }
}

fn check(world: &str, strategy: Strategy, seed: u64) -> server::runner::MissionResult {
    // The golden files are the paper planner's: named here, not left to the default.
    let result = run_builtin_with(world, strategy, seed, Planner::Paper);
    println!("{}", result.summary_line());
    let name = format!("{world}-{}-{seed}", result.strategy);
    let path = golden_path(&name);
    let actual = stripped(&result);
    if std::env::var_os("UPDATE_GOLDEN").is_some() {
        let text = serde_json::to_string_pretty(&actual).expect("serialises") + "\n";
        std::fs::write(&path, text).expect("write the golden result");
        return result;
    }
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (UPDATE_GOLDEN=1 creates it)", path.display()));
    let expected: Value = serde_json::from_str(&text).expect("golden result parses");
    if let Some(difference) = first_difference(&expected, &actual, &name) {
        panic!("{name} differs from {}: {difference}", path.display());
    }
    result
}

/// The three built-in worlds with the paper's combined strategy, and the classical baseline on
/// the smallest: the same seed gives the same result JSON as the one recorded.
#[test]
fn golden_results_of_the_built_in_worlds_are_unchanged() {
    for world in ["pacom", "office", "house"] {
        let r = check(world, Strategy::Combined, 1);
        assert_eq!(r.collisions, 0, "{world}");
        assert!(r.laser_coverage >= 0.98, "{world}: {}", r.summary_line());
        assert!(r.camera_coverage >= 0.93, "{world}: {}", r.summary_line());
    }
    check("pacom", Strategy::NearestFrontier, 2);
}

#[test]
fn golden_comparison_finds_a_changed_figure() {
    let expected: Value = serde_json::json!({"a": [1.0, {"b": 2.5}], "c": "x"});
    let mut actual = expected.clone();
    assert_eq!(first_difference(&expected, &actual, "r"), None);
    actual["a"][1]["b"] = serde_json::json!(2.5000001);
    assert_eq!(
        first_difference(&expected, &actual, "r").as_deref(),
        Some("r.a[1].b: expected 2.5, got 2.5000001")
    );
}
