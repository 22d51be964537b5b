//! The saved state on disk: a short pacom mission saved and read back, the continued engine
//! built from it; cut, hostile and mismatched files refused naming the file and field; a save
//! cut off between its renames still read.

use std::path::PathBuf;

use proptest::prelude::*;

use super::*;
use crate::runner::{MissionSpec, Stepper};

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("saved-state-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// pacom, seed 1, 60 s in.
fn saved_pacom() -> (MissionSpec, SavedMission) {
    let world = drivers::World::builtin("pacom")
        .expect("built in")
        .expect("valid");
    let spec = MissionSpec::new(world, engine::Strategy::Combined, 1);
    let mut stepper = Stepper::new(&spec).expect("stepper");
    while stepper.sim.time_s() < 60.0 {
        stepper.step().expect("step");
    }
    let (sim, engine) = (&stepper.sim, &stepper.engine);
    let saved = SavedMission {
        state: engine.mission_state(),
        world: "pacom".into(),
        strategy: spec.strategy_name.clone(),
        seed: spec.seed,
        engine_config: engine.config().clone(),
        sim: Some((
            spec.sim.clone(),
            SimResume {
                pose: sim.true_pose(),
                steps: sim.steps(),
                distance_m: sim.distance_travelled_m(),
                collisions: sim.collisions(),
            },
        )),
        reason: "periodic".into(),
    };
    (spec, saved)
}

#[test]
fn a_saved_mission_reads_back_and_continues() {
    let (spec, saved) = saved_pacom();
    let dir = temp("round-trip").join("pacom");
    save(&dir, &saved, None).expect("saved");
    let back = load(&dir).expect("loaded");
    let (a, b) = (&saved.state, &back.state);
    // Exact: the geometry, the view-map, the trodden cells, the objects (less their image
    // crops), zones, poses, clock and counts.
    assert_eq!(a.grid.geometry, b.grid.geometry);
    assert_eq!(a.seen, b.seen);
    assert_eq!(a.grid.trodden, b.grid.trodden);
    let no_image = |ts: &[engine::objects::Track]| -> Vec<_> {
        ts.iter()
            .map(|t| engine::objects::Track {
                image: None,
                ..t.clone()
            })
            .collect()
    };
    assert_eq!(no_image(&a.tracks), b.tracks);
    assert!(!b.tracks.is_empty(), "pacom's first minute sees objects");
    assert_eq!(
        (a.next_track_id, a.pose_in_map, a.start, a.now_s, a.stats),
        (b.next_track_id, b.pose_in_map, b.start, b.now_s, b.stats)
    );
    assert_eq!(
        (a.object_stats, &a.trajectory),
        (b.object_stats, &b.trajectory)
    );
    assert_eq!(saved.sim, back.sim);
    assert_eq!(saved.engine_config, back.engine_config);
    // Quantised: the log-odds to 8/65535, the hit points to a 65535th of a cell; every cell
    // keeps its state.
    let occ = saved.engine_config.occupancy;
    let state = |l: f32| (l > occ.occupied_threshold, l < occ.free_threshold);
    for (x, y) in a.grid.log_odds.iter().zip(&b.grid.log_odds) {
        assert!((x - y).abs() <= 2e-4, "{x} against {y}");
        assert_eq!(state(*x), state(*y));
    }
    for (x, y) in a.grid.hit_sums.iter().zip(&b.grid.hit_sums) {
        assert_eq!(x[2] > 0.0, y[2] > 0.0);
        if x[2] > 0.0 {
            let (mx, my) = (x[0] / x[2], y[0] / y[2]);
            assert!((mx - my).abs() < 1e-5, "{mx} against {my}");
            assert!((x[2] - y[2]).abs() <= 0.04 + 1e-3 * x[2]);
        }
    }
    // map_server's pair opens as a map: the YAML names the PGM and the grid's origin.
    let yaml = std::fs::read_to_string(dir.join(MAP_YAML)).expect("yaml");
    assert!(yaml.contains("image: map.pgm") && yaml.contains("resolution: 0.05"));
    // The loaded state starts an engine that goes on.
    let mut resumed = spec.clone();
    resumed.start = crate::runner::MissionStart::Resume(std::sync::Arc::new(back));
    let mut stepper = Stepper::new(&resumed).expect("resumed stepper");
    assert!((stepper.sim.time_s() - 60.0).abs() < 0.06);
    for _ in 0..200 {
        stepper.step().expect("step");
    }
    assert!(stepper.engine.objects().tracks().len() >= saved.state.tracks.len().min(1));
}

#[test]
fn bad_files_are_refused_naming_the_file_and_field() {
    let (_, saved) = saved_pacom();
    let base = temp("hostile");
    let write = |name: &str| {
        let dir = base.join(name);
        save(&dir, &saved, None).expect("saved");
        dir
    };
    let expect = |dir: &std::path::Path, needles: &[&str]| {
        let e = load(dir).expect_err("refused").to_string();
        for n in needles {
            assert!(e.contains(n), "{e:?} should name {n:?}");
        }
    };
    // Cut off.
    let dir = write("cut-json");
    let json = std::fs::read(dir.join(STATE_JSON)).expect("json");
    std::fs::write(dir.join(STATE_JSON), &json[..json.len() / 2]).expect("cut");
    expect(&dir, &["state.json", "line"]);
    let dir = write("cut-view");
    let view = std::fs::read(dir.join(VIEW_PGM)).expect("view");
    std::fs::write(dir.join(VIEW_PGM), &view[..view.len() - 10]).expect("cut");
    expect(&dir, &["view.pgm", "announces"]);
    let dir = write("missing-hits");
    std::fs::remove_file(dir.join(HITS_PPM)).expect("removed");
    expect(&dir, &["hits.ppm", "cannot read"]);
    // Another version, another format.
    let text = String::from_utf8(json.clone()).expect("utf-8");
    let dir = write("version");
    std::fs::write(
        dir.join(STATE_JSON),
        text.replace("\"version\": 1", "\"version\": 7"),
    )
    .expect("w");
    expect(&dir, &["state.json", "version", "7"]);
    // A grid whose images do not fit it, and one too large to allocate.
    let g = saved.state.grid.geometry;
    let dir = write("wider");
    let wider = text.replace(
        &format!("\"width\": {}", g.width),
        &format!("\"width\": {}", g.width + 1),
    );
    std::fs::write(dir.join(STATE_JSON), wider).expect("w");
    expect(&dir, &["view.pgm", "pixels", "cells"]);
    let dir = write("huge");
    let huge = text.replace(&format!("\"width\": {}", g.width), "\"width\": 4000000000");
    std::fs::write(dir.join(STATE_JSON), huge).expect("w");
    expect(&dir, &["state.json", "grid", "at most"]);
    // A view-map pixel neither 0 nor 255.
    let dir = write("grey-view");
    let mut view = std::fs::read(dir.join(VIEW_PGM)).expect("view");
    let last = view.len() - 1;
    view[last] = 7;
    std::fs::write(dir.join(VIEW_PGM), view).expect("w");
    expect(&dir, &["view.pgm", "only 0 and 255"]);
    // A covariance that is not one: the engine refuses it, naming the track and field.
    let dir = write("covariance");
    let mut file: json::StateFile = serde_json::from_slice(&json).expect("the file parses");
    file.objects.tracks[0].covariance = [[-1.0, 0.0], [0.0, 1.0]];
    std::fs::write(
        dir.join(STATE_JSON),
        serde_json::to_vec(&file).expect("json"),
    )
    .expect("w");
    let back = load(&dir).expect("the file itself reads");
    let e = engine::Engine::resume(
        back.engine_config.clone(),
        drivers::RobotSpec::default(),
        back.state,
    )
    .expect_err("refused");
    assert!(
        e.to_string().contains("tracks[0]") && e.to_string().contains("covariance"),
        "{e}"
    );
}

#[test]
fn a_save_cut_off_between_its_renames_leaves_a_whole_state() {
    let (_, saved) = saved_pacom();
    let base = temp("atomic");
    let dir = base.join("m");
    save(&dir, &saved, None).expect("first");
    // A save killed half-way through writing: a cut-off `.partial` beside the whole state.
    std::fs::create_dir_all(base.join("m.partial")).expect("partial");
    std::fs::write(base.join("m.partial").join(STATE_JSON), b"{\"form").expect("w");
    assert!(load(&dir).is_ok());
    // Killed between the two renames: only `m.old` is whole.
    std::fs::rename(&dir, base.join("m.old")).expect("aside");
    assert_eq!(
        load(&dir).expect("read from m.old").state.now_s,
        saved.state.now_s
    );
    // The next save replaces both and cleans up.
    save(&dir, &saved, None).expect("second");
    assert!(dir.is_dir() && !base.join("m.old").exists() && !base.join("m.partial").exists());
    let listed = listing::list(&base);
    assert_eq!(listed.len(), 1, "{listed:?}");
    assert_eq!((listed[0].name.as_str(), listed[0].finished), ("m", false));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    /// Any change of a few bytes of `state.json` reads or is refused: never a panic.
    #[test]
    fn mutated_state_json_never_panics(changes in proptest::collection::vec((any::<u16>(), any::<u8>()), 1..6)) {
        let dir = std::env::temp_dir().join(format!("saved-state-prop-{}", std::process::id()));
        let files = tiny_files();
        if !dir.join(STATE_JSON).exists() {
            atomic::write_dir(&dir, &files).expect("written");
        }
        let mut json = files.iter().find(|(n, _)| *n == STATE_JSON).map(|(_, b)| b.clone()).unwrap_or_default();
        for (at, byte) in changes {
            let i = usize::from(at) % json.len().max(1);
            json[i] = byte;
        }
        std::fs::write(dir.join(STATE_JSON), &json).expect("w");
        let _ = load(&dir);
    }
}

/// A saved state of an engine that has seen nothing yet (small and fast to write).
fn tiny_files() -> Vec<(&'static str, Vec<u8>)> {
    let mut engine = engine::Engine::new(
        engine::EngineConfig::default(),
        drivers::RobotSpec::default(),
    )
    .expect("engine");
    // One scan so that the grid has cells.
    let scan = drivers::LaserScan {
        stamp_s: 0.0,
        pose_in_odom: Pose2::default(),
        laser_in_robot: Pose2::default(),
        angle_min_rad: -1.5,
        angle_increment_rad: 0.1,
        range_min_m: 0.05,
        range_max_m: 8.0,
        ranges_m: vec![2.0; 31],
    };
    engine.handle(&drivers::SensorFrame::Laser(scan));
    let saved = SavedMission {
        state: engine.mission_state(),
        world: "pacom".into(),
        strategy: "combined".into(),
        seed: 1,
        engine_config: engine.config().clone(),
        sim: None,
        reason: "end".into(),
    };
    encode(&saved, None)
}
