//! Truth rasterisation: grid alignment, walls on cell edges, diagonal walls, objects.

use std::path::Path;

use crate::{Pose2, World};

/// Walls of no thickness: most tests here are about where a bare segment's cells and cell
/// edges are.
fn world(walls: &str, objects: &str, start: [f64; 2]) -> World {
    thick_world(walls, 0.0, objects, start)
}

fn thick_world(walls: &str, thickness_m: f64, objects: &str, start: [f64; 2]) -> World {
    let text = format!(
        r#"{{"name": "t", "walls": {walls}, "wall_thickness_m": {thickness_m}, "objects": [{objects}], "start": {{"x": {}, "y": {}}}}}"#,
        start[0], start[1]
    );
    World::from_json_str(&text, Path::new("."), "t.json", None).unwrap()
}

#[test]
fn thick_walls_take_their_area_from_the_floor() {
    // 0.1 m walls centred on the square's outline: the floor is [0.05, 1.95]^2, whose edges
    // are cell edges at 0.05 m (the cells outside a face are floor) but not at 0.1 m.
    let w = thick_world(SQUARE, 0.1, "", [1.0, 1.0]);
    let t = w.truth_grid(0.05);
    assert!(t.is_closed());
    assert!(
        (t.free_area_m2() - 1.9 * 1.9).abs() < 1e-9,
        "{}",
        t.free_area_m2()
    );
    assert!(!t.is_free_cell([0, 10]) && t.is_free_cell([1, 10]) && !t.is_free_cell([39, 10]));
    let t = w.truth_grid(0.1);
    assert!(
        (t.free_area_m2() - 1.8 * 1.8).abs() < 1e-9,
        "{}",
        t.free_area_m2()
    );
    // A diagonal wall 0.3 m thick covers about its area, round ends included.
    let diamond = "[[[2, 0], [4, 2], [2, 4], [0, 2], [2, 0]]]";
    let thin = world(diamond, "", [2.0, 2.0])
        .truth_grid(0.02)
        .free_area_m2();
    let thick = thick_world(diamond, 0.3, "", [2.0, 2.0])
        .truth_grid(0.02)
        .free_area_m2();
    // Inside a square of side 2 sqrt 2, the walls take 0.15 m of each side; the cells a
    // diagonal edge cuts are blocked, which costs the bare diamond 8 - `thin` too.
    let side = 2.0 * std::f64::consts::SQRT_2;
    let want = (side - 0.3) * (side - 0.3) - (8.0 - thin);
    assert!(
        (thick - want).abs() < 0.06,
        "{thick} vs {want} (bare {thin})"
    );
    // The line of sight stops at a thick wall's face, not its centre line.
    assert!(!w.line_of_sight([1.0, 1.0], [1.0, 1.96]));
    assert!(w.line_of_sight([1.0, 1.0], [1.0, 1.94]));
}

const SQUARE: &str = "[[[0, 0], [2, 0], [2, 2], [0, 2], [0, 0]]]";

#[test]
fn walls_on_cell_edges_keep_the_whole_floor() {
    let w = world(SQUARE, "", [1.0, 1.0]);
    for res in [0.5, 0.1, 0.05] {
        let t = w.truth_grid(res);
        assert!(t.is_closed());
        assert!(
            (t.free_area_m2() - 4.0).abs() < 1e-9,
            "res {res}: {}",
            t.free_area_m2()
        );
    }
    let t = w.truth_grid(0.5);
    let mut cells: Vec<_> = t.free_cells().collect();
    cells.sort_unstable();
    let expect: Vec<[i64; 2]> = (0..4).flat_map(|x| (0..4).map(move |y| [x, y])).collect();
    assert_eq!(cells, expect);
    assert!(t.is_free_cell([0, 0]) && !t.is_free_cell([-1, 0]) && !t.is_free_cell([4, 0]));
    assert_eq!(t.cell_center([1, 2]), [0.75, 1.25]);
    assert_eq!(t.cell_of([0.99, 1.0]), [1, 2]);
}

#[test]
fn offset_walls_block_the_cells_they_cross() {
    // Walls at 0.25 and 1.75 cut through cells at 0.5 m resolution.
    let w = world(
        "[[[0.25, 0.25], [1.75, 0.25], [1.75, 1.75], [0.25, 1.75], [0.25, 0.25]]]",
        "",
        [1.0, 1.0],
    );
    let t = w.truth_grid(0.5);
    assert_eq!(t.free_count(), 4);
    assert!(t.is_closed());
}

#[test]
fn diagonal_walls_do_not_leak() {
    // A diamond: every wall is diagonal and passes through cell corners at 0.5 m.
    let diamond = "[[[2, 0], [4, 2], [2, 4], [0, 2], [2, 0]]]";
    let w = world(diamond, "", [2.0, 2.0]);
    for res in [0.5, 0.3, 0.1, 0.05] {
        let t = w.truth_grid(res);
        assert!(t.is_closed(), "leak at {res}");
        assert!(
            t.free_area_m2() > 4.0 && t.free_area_m2() < 8.0,
            "{res}: {}",
            t.free_area_m2()
        );
    }
    // A thin room at a shallow slope.
    let thin = "[[[0, 0], [10, 1], [10, 2.5], [0, 1.5], [0, 0]]]";
    let w = world(thin, "", [5.0, 1.25]);
    for res in [0.37, 0.1, 0.05] {
        assert!(w.truth_grid(res).is_closed(), "leak at {res}");
    }
}

#[test]
fn objects_block_cells_whose_centre_they_cover() {
    let obj = r#"{"label": "o", "x": 1.25, "y": 1.25, "radius": 0.3}"#;
    let w = world(
        "[[[0, 0], [4, 0], [4, 4], [0, 4], [0, 0]]]",
        obj,
        [3.0, 3.0],
    );
    let t = w.truth_grid(0.5);
    assert_eq!(t.free_count(), 64 - 1);
    assert!(!t.is_free_cell([2, 2]));
}

#[test]
fn bad_resolutions_give_an_empty_grid() {
    let w = world(SQUARE, "", [1.0, 1.0]);
    for res in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e-9] {
        let t = w.truth_grid(res);
        assert_eq!(t.free_count(), 0);
        assert!(w.try_truth_grid(res).is_err());
    }
}

#[test]
fn room_at_and_line_of_sight() {
    let w = World::builtin("house").unwrap().unwrap();
    assert_eq!(
        w.room_at([5.0, 2.0]).map(|r| r.name.as_str()),
        Some("living room")
    );
    assert_eq!(w.room_at([50.0, 2.0]), None);
    assert!(w.line_of_sight([1.0, 1.0], [5.0, 3.0]));
    assert!(!w.line_of_sight([1.0, 1.0], [1.0, 8.0]));
    let moved = World::resolve("house", Some(Pose2::new(9.0, 2.0, 0.0))).unwrap();
    assert_eq!(moved.start, Pose2::new(9.0, 2.0, 0.0));
}
