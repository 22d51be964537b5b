//! The built-in worlds keep their promises: sizes, objects, rooms, passable doors, and pacom's
//! hidden room.

use crate::world::builtin::BASE_DIR;
use crate::world::geometry::{distance_to_segments, point_in_polygon, point_segment_distance};
use crate::{World, WorldRoom};

/// Robot radius plus the planner's inflation margin: what a door must leave free.
const INFLATED_RADIUS_M: f64 = 0.35;

fn load(name: &str) -> World {
    World::builtin(name).expect("built-in exists").unwrap()
}

fn polygon_area(p: &[[f64; 2]]) -> f64 {
    let n = p.len();
    let twice: f64 = (0..n)
        .map(|i| p[i][0] * p[(i + 1) % n][1] - p[(i + 1) % n][0] * p[i][1])
        .sum();
    twice.abs() / 2.0
}

fn room<'a>(w: &'a World, name: &str) -> &'a WorldRoom {
    w.rooms
        .iter()
        .find(|r| r.name == name)
        .expect("room exists")
}

#[test]
fn every_builtin_loads_and_is_closed() {
    assert_eq!(World::builtin_names(), &["pacom", "office", "house"]);
    assert!(World::builtin("nope").is_none());
    for &name in World::builtin_names() {
        let w = load(name);
        assert_eq!(w.name, name);
        assert_eq!(World::resolve(name, None).unwrap(), w);
        let from_file = World::load(
            &std::path::Path::new(BASE_DIR).join(format!("{name}.json")),
            None,
        )
        .unwrap();
        assert_eq!(from_file, w);
        assert!(w.truth_grid(0.05).is_closed(), "{name} leaks");
        assert!(w.truth_grid(0.1).is_closed(), "{name} leaks at 0.1 m");
    }
}

#[test]
fn sizes_objects_and_rooms() {
    // (name, free area range m2, object count range, room count)
    let expect = [
        ("pacom", 55.0..70.0, 8..=12, 4),
        ("office", 150.0..250.0, 12..=16, 7),
        ("house", 90.0..140.0, 10..=14, 6),
    ];
    for (name, area_range, objects, rooms) in expect {
        let w = load(name);
        let area = w.free_area_m2(0.05);
        assert!(area_range.contains(&area), "{name}: {area} m2");
        assert!(
            objects.contains(&w.objects.len()),
            "{name}: {} objects",
            w.objects.len()
        );
        assert_eq!(w.rooms.len(), rooms, "{name} rooms");
        let rooms_area: f64 = w.rooms.iter().map(|r| polygon_area(&r.polygon)).sum();
        assert!(
            (rooms_area - area).abs() < 0.05 * area + 2.0,
            "{name}: rooms {rooms_area} vs {area}"
        );
    }
}

#[test]
fn objects_are_clear_of_walls_and_each_other() {
    for &name in World::builtin_names() {
        let w = load(name);
        for (i, o) in w.objects.iter().enumerate() {
            assert!(
                (0.15..=0.3).contains(&o.radius),
                "{name} objects[{i}] radius"
            );
            let wall_gap = distance_to_segments([o.x, o.y], &w.walls) - o.radius;
            assert!(
                wall_gap >= 0.6 - 1e-9,
                "{name} objects[{i}] is {wall_gap} m from a wall"
            );
            for (j, p) in w.objects.iter().enumerate().skip(i + 1) {
                let gap = (o.x - p.x).hypot(o.y - p.y) - o.radius - p.radius;
                assert!(
                    gap >= 1.0,
                    "{name} objects[{i}] and [{j}] are {gap} m apart"
                );
            }
        }
    }
}

#[test]
fn rooms_cover_the_floor() {
    for &name in World::builtin_names() {
        let w = load(name);
        let t = w.truth_grid(0.1);
        for c in t.free_cells() {
            let p = t.cell_center(c);
            assert!(
                w.room_at(p).is_some(),
                "{name}: free cell at {p:?} is in no room"
            );
        }
    }
}

/// Flood fill over cell centres where a robot inflated like the planner's fits; every room
/// must be mostly reachable, so no door is too narrow and no object blocks a doorway.
#[test]
fn every_room_is_reachable_by_an_inflated_robot() {
    let res = 0.05;
    for &name in World::builtin_names() {
        let w = load(name);
        let t = w.truth_grid(res);
        let fits = |c: [i64; 2]| {
            let p = t.cell_center(c);
            let walls = distance_to_segments(p, &w.walls);
            let objects = w
                .objects
                .iter()
                .map(|o| (o.x - p[0]).hypot(o.y - p[1]) - o.radius)
                .fold(f64::INFINITY, f64::min);
            t.is_free_cell(c) && walls.min(objects) >= INFLATED_RADIUS_M
        };
        let start = t.cell_of([w.start.x, w.start.y]);
        assert!(fits(start), "{name}: start does not fit");
        let mut seen = std::collections::HashSet::from([start]);
        let mut stack = vec![start];
        while let Some([x, y]) = stack.pop() {
            for n in [[x + 1, y], [x - 1, y], [x, y + 1], [x, y - 1]] {
                if !seen.contains(&n) && fits(n) {
                    seen.insert(n);
                    stack.push(n);
                }
            }
        }
        for r in &w.rooms {
            let reached = seen
                .iter()
                .filter(|&&c| point_in_polygon(t.cell_center(c), &r.polygon))
                .count() as f64
                * res
                * res;
            let area = polygon_area(&r.polygon);
            assert!(
                reached > 0.25 * area,
                "{name}: only {reached} of {area} m2 of {} reachable",
                r.name
            );
        }
    }
}

#[test]
fn pacom_layout() {
    let w = load("pacom");
    let (min, max) = w.bounds();
    assert!(min[0] >= 0.0 && min[1] >= 0.0 && max[0] <= 14.0 && max[1] <= 10.0);
    let start_room = room(&w, "start room");
    assert!(point_in_polygon(
        [w.start.x, w.start.y],
        &start_room.polygon
    ));
    assert!((8.0..=10.0).contains(&polygon_area(&start_room.polygon)));
    assert!((12.0..=18.0).contains(&polygon_area(&room(&w, "hidden room").polygon)));
    // The corridor is one L: no door between its south and east arms.
    assert!((32.0..=36.0).contains(&polygon_area(&room(&w, "main corridor").polygon)));
    room(&w, "dog-leg passage");
}

/// The hidden room's door: where the dog-leg passage enters it.
const HIDDEN_DOOR: [[f64; 2]; 2] = [[9.0, 5.5], [10.1, 5.5]];

#[test]
fn pacom_hidden_room_is_out_of_sight_of_the_corridors() {
    let w = load("pacom");
    let corridors: Vec<&WorldRoom> = vec![room(&w, "main corridor")];
    let hidden = room(&w, "hidden room");
    let coarse = w.truth_grid(0.2);
    let viewpoints: Vec<[f64; 2]> = coarse
        .free_cells()
        .map(|c| coarse.cell_center(c))
        .filter(|&p| corridors.iter().any(|r| point_in_polygon(p, &r.polygon)))
        .collect();
    let fine = w.truth_grid(0.1);
    let targets: Vec<[f64; 2]> = fine
        .free_cells()
        .map(|c| fine.cell_center(c))
        .filter(|&p| point_in_polygon(p, &hidden.polygon))
        .filter(|&p| point_segment_distance(p, HIDDEN_DOOR[0], HIDDEN_DOOR[1]) > 0.5)
        .collect();
    assert!(viewpoints.len() > 500 && targets.len() > 1000);
    for &v in &viewpoints {
        for &t in &targets {
            assert!(!w.line_of_sight(v, t), "corridor point {v:?} sees {t:?}");
        }
    }
    // The check can see: the room is visible from its passage, the passage from the corridor.
    assert!(w.line_of_sight([9.55, 5.0], [8.0, 8.0]));
    assert!(w.line_of_sight([12.5, 3.5], [9.5, 3.5]));
}

#[test]
fn office_and_house_layouts() {
    let w = load("office");
    let c = &room(&w, "corridor").polygon;
    let xs = c.iter().map(|p| p[0]);
    let ys = c.iter().map(|p| p[1]);
    let len = xs.clone().fold(f64::MIN, f64::max) - xs.fold(f64::MAX, f64::min);
    let width = ys.clone().fold(f64::MIN, f64::max) - ys.fold(f64::MAX, f64::min);
    assert!((15.0..=20.0).contains(&len) && (1.5..=2.0).contains(&width));
    let house = load("house");
    for name in [
        "hallway",
        "living room",
        "kitchen",
        "bedroom 1",
        "bedroom 2",
        "bathroom",
    ] {
        room(&house, name);
    }
}
