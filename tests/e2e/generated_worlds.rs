//! The large-building suite (worlds/large): each committed floor is exactly what
//! `generate-world` makes from its recorded area and seed, the suite lists them and
//! willow.json, and `generate-world` refuses bad areas with a usage error.

use std::path::PathBuf;

use drivers::world::generate;
use drivers::World;

use crate::cli::{assert_usage_error, mission_control, stderr_of};
use crate::support::temp_dir;

fn suite_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../worlds/large")
}

/// `(file, area_m2, seed)` from worlds/large/generated.txt.
fn recorded() -> Vec<(String, f64, u64)> {
    let text = std::fs::read_to_string(suite_dir().join("generated.txt")).expect("generated.txt");
    text.lines()
        .map(|l| l.split('#').next().unwrap_or("").trim())
        .filter(|l| !l.is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            assert_eq!(f.len(), 3, "{l:?}: expected FILE AREA SEED");
            (
                f[0].to_string(),
                f[1].parse().expect("area"),
                f[2].parse().expect("seed"),
            )
        })
        .collect()
}

#[test]
fn the_committed_floors_are_what_the_generator_makes_from_their_area_and_seed() {
    let floors = recorded();
    assert!(floors.len() >= 4, "{floors:?}");
    for (file, area, seed) in &floors {
        assert!((1000.0..=3000.0).contains(area), "{file}: {area} m²");
        let committed = std::fs::read_to_string(suite_dir().join(file)).expect("committed floor");
        let generated = generate::generate(*area, *seed).expect("generates");
        assert!(
            committed == generated.json,
            "worlds/large/{file} differs from generate-world --area {area} --seed {seed}: \
             regenerate it (docs/experiments.md, \"The large-building suite\")"
        );
    }
    let seeds: std::collections::BTreeSet<u64> = floors.iter().map(|f| f.2).collect();
    assert_eq!(seeds.len(), floors.len(), "distinct seeds");
}

#[test]
fn the_suite_lists_the_floors_and_willow_and_every_one_loads() {
    let text = std::fs::read_to_string(suite_dir().join("suite.txt")).expect("suite.txt");
    let listed: Vec<&str> = text
        .lines()
        .map(|l| l.split('#').next().unwrap_or("").trim())
        .filter(|l| !l.is_empty())
        .collect();
    for (file, ..) in recorded() {
        assert!(listed.contains(&file.as_str()), "suite.txt lacks {file}");
    }
    assert!(
        listed.contains(&"../../../shared/maps/willow.json"),
        "{listed:?}"
    );
    for entry in listed {
        let path = suite_dir().join(entry);
        World::resolve(path.to_str().expect("utf-8"), None)
            .unwrap_or_else(|e| panic!("{entry}: {e}"));
    }
}

#[test]
fn generate_world_writes_the_generators_file_and_refuses_bad_areas() {
    let dir = temp_dir("generate-world");
    let out = dir.join("w.json");
    let out_s = out.to_str().expect("utf-8 path");
    let o = mission_control(&[
        "generate-world",
        "--area",
        "400",
        "--seed",
        "9",
        "--out",
        out_s,
    ]);
    assert!(o.status.success(), "{}", stderr_of(&o));
    let written = std::fs::read_to_string(&out).expect("written");
    assert_eq!(
        written,
        generate::generate(400.0, 9).expect("generates").json
    );
    for bad in ["199", "5001", "-3", "NaN", "inf"] {
        assert_usage_error(
            &[
                "generate-world",
                "--area",
                bad,
                "--seed",
                "1",
                "--out",
                out_s,
            ],
            &["--area"],
        );
    }
    assert_usage_error(
        &["generate-world", "--area", "400", "--seed", "1"],
        &["--out"],
    );
    let through = dir.join("w.json").join("x.json");
    let o = mission_control(&[
        "generate-world",
        "--area",
        "400",
        "--seed",
        "1",
        "--out",
        through.to_str().expect("utf-8 path"),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr_of(&o));
    assert!(stderr_of(&o).contains("--out"), "{}", stderr_of(&o));
}
