//! map_server maps, alone and inside JSON worlds, on the real shared maps and small synthetic ones.

use std::time::Instant;

use super::{shared_map, TempDir};
use crate::world::png_image::tests::encode;
use crate::{Pose2, World};

#[test]
fn lse_arena_loads_alone() {
    let w = World::load(&shared_map("lse_arena.yaml"), None).unwrap();
    assert_eq!(w.name, "lse_arena");
    assert!(w.is_map_world());
    assert!(!w.walls.is_empty());
    // 80 x 60 px at 0.05 m is 12 m2 in all; the floor is most of it.
    let area = w.free_area_m2(0.05);
    assert!((3.0..12.0).contains(&area), "free area {area}");
    let truth = w.truth_grid(0.05);
    assert!(truth.is_closed());
    let s = truth.cell_of([w.start.x, w.start.y]);
    assert!(truth.is_free_cell(s));
}

#[test]
fn willow_world_loads() {
    let t = Instant::now();
    let w = World::load(&shared_map("willow.json"), None).unwrap();
    let load_s = t.elapsed().as_secs_f64();
    assert_eq!(w.name, "willow");
    assert_eq!(w.objects.len(), 40);
    assert_eq!(w.start, Pose2::new(31.95, 35.5, 0.0));
    assert!(w.walls.len() < 25_000, "{} wall segments", w.walls.len());
    let (min, max) = w.bounds();
    assert!(min[0] >= 0.0 && min[1] >= 0.0 && max[0] <= 58.3 && max[1] <= 47.3);
    let area = w.free_area_m2(0.05);
    assert!((1000.0..1700.0).contains(&area), "free area {area}");
    assert!(w.truth_grid(0.1).is_closed());
    eprintln!(
        "willow: {} segments, {area:.0} m2 free, loaded in {load_s:.2} s",
        w.walls.len()
    );
}

#[test]
fn start_override_on_a_map() {
    let w = World::load(
        &shared_map("willow.json"),
        Some(Pose2::new(10.8, 12.5, 1.0)),
    );
    // Either a valid start elsewhere, or a clear error - never a panic.
    match w {
        Ok(w) => assert_eq!(w.start, Pose2::new(10.8, 12.5, 1.0)),
        Err(e) => assert!(e.to_string().contains("start (10.80, 12.50)"), "{e}"),
    }
}

const YAML: &str = "image: IMG\nresolution: 0.1\norigin: [-1.0, 2.0, 0.0]\nnegate: NEG\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";

/// 10x10 px: solid border, floor inside, as (solid, floor) grey values.
fn room(solid: u8, floor: u8) -> Vec<u8> {
    (0..100)
        .map(|i| {
            let (x, y) = (i % 10, i / 10);
            if x == 0 || y == 0 || x == 9 || y == 9 {
                solid
            } else {
                floor
            }
        })
        .collect()
}

/// Loads with the start in the middle of the room (find_start needs more room than 0.8 m).
fn load_room(yaml: &std::path::Path) -> World {
    World::load(yaml, Some(Pose2::new(-0.5, 2.5, 0.0))).unwrap()
}

fn check_room(w: &World) {
    // Floor is 8 x 8 px at 0.1 m, from (-0.9, 2.1) to (-0.1, 2.9).
    let truth = w.truth_grid(0.1);
    assert_eq!(truth.free_count(), 64);
    let (min, max) = w.bounds();
    assert!(
        (min[0] + 0.9).abs() < 1e-9 && (min[1] - 2.1).abs() < 1e-9,
        "{min:?}"
    );
    assert!(
        (max[0] + 0.1).abs() < 1e-9 && (max[1] - 2.9).abs() < 1e-9,
        "{max:?}"
    );
    assert_eq!(w.walls.len(), 4);
}

#[test]
fn png_p2_and_negate() {
    let dir = TempDir::new("map-formats");
    dir.write(
        "g.png",
        encode(10, 10, png::ColorType::Grayscale, &room(0, 255)),
    );
    let yaml = dir.write("g.yaml", YAML.replace("IMG", "g.png").replace("NEG", "0"));
    check_room(&load_room(&yaml));

    let rgb: Vec<u8> = room(10, 250).iter().flat_map(|&v| [v, v, v]).collect();
    dir.write("c.png", encode(10, 10, png::ColorType::Rgb, &rgb));
    let yaml = dir.write("c.yaml", YAML.replace("IMG", "c.png").replace("NEG", "0"));
    check_room(&load_room(&yaml));

    let mut p2 = b"P2\n# ascii\n10 10\n255\n".to_vec();
    for v in room(0, 254) {
        p2.extend_from_slice(format!("{v}\n").as_bytes());
    }
    dir.write("a.pgm", p2);
    let yaml = dir.write("a.yaml", YAML.replace("IMG", "a.pgm").replace("NEG", "0"));
    check_room(&load_room(&yaml));

    // negate: 1 flips the meaning: dark is free.
    let mut p5 = b"P5 10 10 255\n".to_vec();
    p5.extend(room(255, 0));
    dir.write("n.pgm", p5);
    let yaml = dir.write("n.yaml", YAML.replace("IMG", "n.pgm").replace("NEG", "1"));
    check_room(&load_room(&yaml));
}

#[test]
fn unknown_pixels_are_solid_and_unreachable_floor_is_dropped() {
    let dir = TempDir::new("map-unknown");
    // Left half: room with an unknown (205) pixel inside; right: a separate closed room.
    let mut px = vec![0u8; 20 * 10];
    for y in 1..9 {
        for x in 1..9 {
            px[y * 20 + x] = 254;
        }
        for x in 11..19 {
            px[y * 20 + x] = 254;
        }
    }
    px[7 * 20 + 7] = 205;
    let mut p5 = b"P5 20 10 255\n".to_vec();
    p5.extend(px);
    dir.write("u.pgm", p5);
    let yaml = dir.write("u.yaml", YAML.replace("IMG", "u.pgm").replace("NEG", "0"));
    let w = World::load(&yaml, Some(Pose2::new(-0.5, 2.6, 0.0))).unwrap();
    assert_eq!(w.truth_grid(0.1).free_count(), 63);
    // Walls: the room's outline and the unknown pixel's; nothing around the other room.
    assert_eq!(w.walls.len(), 8);
}

#[test]
fn json_world_on_a_map_with_objects() {
    let dir = TempDir::new("json-map");
    let mut p5 = b"P5 10 10 255\n".to_vec();
    p5.extend(room(0, 254));
    dir.write("r.pgm", p5);
    // At 0.2 m the floor is 1.6 m square, from (-0.8, 2.2) to (0.8, 3.8).
    let yaml = YAML
        .replace("IMG", "r.pgm")
        .replace("NEG", "0")
        .replace("0.1\n", "0.2\n");
    dir.write("r.yaml", yaml);
    let json = dir.write(
        "w.json",
        r#"{"name": "w", "map": "r.yaml", "start": {"x": -0.4, "y": 2.6},
            "objects": [{"label": "box", "x": 0.2, "y": 3.4, "radius": 0.15}]}"#,
    );
    let w = World::load(&json, None).unwrap();
    assert_eq!(w.objects.len(), 1);
    // 1.6 m square at 0.1 m is 256 cells; the object covers 4 cell centres.
    assert_eq!(w.truth_grid(0.1).free_count(), 256 - 4);
    let bad = dir.write(
        "bad.json",
        r#"{"map": "r.yaml", "start": {"x": -0.4, "y": 2.6},
            "objects": [{"label": "box", "x": -0.75, "y": 3.0, "radius": 0.1}]}"#,
    );
    let e = World::load(&bad, None).unwrap_err().to_string();
    assert!(
        e.contains("objects[0] (box)") && e.contains("overlaps a wall"),
        "{e}"
    );
}
