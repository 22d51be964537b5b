//! The generator's promises: valid worlds of about the asked area, the same bytes for the same
//! seed, doors and passages the robot fits through but one, and nothing else unreachable.

use std::collections::VecDeque;

use super::*;
use crate::world::geometry::point_segment_distance;

const LIBRARY_LABELS: [&str; 12] = [
    "backpack",
    "bin",
    "bottle",
    "box",
    "chair",
    "extinguisher",
    "lamp",
    "laptop",
    "plant",
    "robot",
    "sofa",
    "table",
];

/// Which truth rooms a disc of `radius_m` can reach from the start, on a 5 cm grid: a cell is
/// open when its centre is at least `radius_m` from every wall and object.
fn reachable_rooms(world: &World, radius_m: f64) -> Vec<bool> {
    let res = 0.05;
    let (min, max) = world.bounds();
    let w = ((max[0] - min[0]) / res).ceil() as usize + 1;
    let h = ((max[1] - min[1]) / res).ceil() as usize + 1;
    let centre = |i: usize, j: usize| {
        [
            min[0] + (i as f64 + 0.5) * res,
            min[1] + (j as f64 + 0.5) * res,
        ]
    };
    let mut blocked = vec![false; w * h];
    let cells = |lo: f64, hi: f64, origin: f64, n: usize| {
        let a = (((lo - origin) / res).floor().max(0.0)) as usize;
        let b = ((((hi - origin) / res).ceil()) as usize).min(n);
        a..b
    };
    for s in &world.walls {
        let (x0, x1) = (
            s[0][0].min(s[1][0]) - radius_m,
            s[0][0].max(s[1][0]) + radius_m,
        );
        let (y0, y1) = (
            s[0][1].min(s[1][1]) - radius_m,
            s[0][1].max(s[1][1]) + radius_m,
        );
        for j in cells(y0, y1, min[1], h) {
            for i in cells(x0, x1, min[0], w) {
                if point_segment_distance(centre(i, j), s[0], s[1]) < radius_m {
                    blocked[j * w + i] = true;
                }
            }
        }
    }
    for o in &world.objects {
        let r = o.radius + radius_m;
        for j in cells(o.y - r, o.y + r, min[1], h) {
            for i in cells(o.x - r, o.x + r, min[0], w) {
                let c = centre(i, j);
                if (c[0] - o.x).hypot(c[1] - o.y) < r {
                    blocked[j * w + i] = true;
                }
            }
        }
    }
    let mut seen = vec![false; w * h];
    let start = (
        ((world.start.x - min[0]) / res) as usize,
        ((world.start.y - min[1]) / res) as usize,
    );
    let mut queue = VecDeque::from([start]);
    seen[start.1 * w + start.0] = true;
    while let Some((i, j)) = queue.pop_front() {
        for (di, dj) in [(1i64, 0i64), (-1, 0), (0, 1), (0, -1)] {
            let (ni, nj) = (i as i64 + di, j as i64 + dj);
            if ni < 0 || nj < 0 || ni as usize >= w || nj as usize >= h {
                continue;
            }
            let k = nj as usize * w + ni as usize;
            if !blocked[k] && !seen[k] {
                seen[k] = true;
                queue.push_back((ni as usize, nj as usize));
            }
        }
    }
    world
        .rooms
        .iter()
        .map(|room| {
            let xs = room.polygon.iter().map(|p| p[0]);
            let ys = room.polygon.iter().map(|p| p[1]);
            let (rx0, rx1) = (
                xs.clone().fold(f64::INFINITY, f64::min),
                xs.fold(f64::NEG_INFINITY, f64::max),
            );
            let (ry0, ry1) = (
                ys.clone().fold(f64::INFINITY, f64::min),
                ys.fold(f64::NEG_INFINITY, f64::max),
            );
            cells(ry0, ry1, min[1], h).any(|j| {
                cells(rx0, rx1, min[0], w).any(|i| {
                    let c = centre(i, j);
                    seen[j * w + i] && c[0] > rx0 && c[0] < rx1 && c[1] > ry0 && c[1] < ry1
                })
            })
        })
        .collect()
}

#[test]
fn the_same_area_and_seed_give_the_same_bytes_and_other_seeds_other_buildings() {
    let a = generate(800.0, 7).unwrap();
    let b = generate(800.0, 7).unwrap();
    assert_eq!(a.json, b.json);
    assert_ne!(a.json, generate(800.0, 8).unwrap().json);
    assert_ne!(a.json, generate(900.0, 7).unwrap().json);
    // And it loads back as the same world.
    let back = World::from_json_str(&a.json, Path::new("."), "back.json", None).unwrap();
    assert_eq!(back, a.world);
    assert_eq!(a.world.name, "office-800m2-seed7");
}

#[test]
fn areas_outside_the_range_are_refused_before_anything_is_built() {
    for bad in [199.9, 5000.1, 0.0, -1000.0, f64::NAN, f64::INFINITY, 1e300] {
        let e = generate(bad, 1).unwrap_err();
        assert!(matches!(e, GenerateError::Area(_)), "{bad}");
        assert!(e.to_string().contains("area_m2"), "{e}");
    }
    assert!(generate(MIN_AREA_M2, 1).is_ok());
    assert!(generate(MAX_AREA_M2, 1).is_ok());
}

#[test]
fn buildings_have_the_area_corridors_rooms_and_objects_asked_for() {
    for (area, seed) in [
        (200.0, 1),
        (450.0, 2),
        (1000.0, 3),
        (1800.0, 4),
        (3000.0, 5),
        (5000.0, 6),
    ] {
        let g = generate(area, seed).unwrap();
        let w = &g.world;
        let (min, max) = w.bounds();
        let outer = (max[0] - min[0]) * (max[1] - min[1]);
        assert!((outer - area).abs() <= 0.02 * area, "{area}: outer {outer}");
        let free = w.free_area_m2(0.05);
        assert!(free > 0.85 * area && free < area, "{area}: free {free}");
        let corridors = w
            .rooms
            .iter()
            .filter(|r| r.name.contains("corridor") || r.name.contains("connector"))
            .count();
        assert!(corridors >= 2, "{area}: {corridors} corridors");
        let rooms = w.rooms.len() - corridors;
        assert!(rooms as f64 >= area / 60.0, "{area}: {rooms} rooms");
        assert!(
            w.objects.len() >= rooms,
            "{area}: {} objects",
            w.objects.len()
        );
        for o in &w.objects {
            assert!(LIBRARY_LABELS.contains(&o.label.as_str()), "{}", o.label);
            assert!((0.15..=0.3).contains(&o.radius), "{}", o.radius);
        }
        if area >= 1000.0 {
            assert!(
                w.rooms.iter().any(|r| r.name.starts_with("connector")),
                "{area}: a loop"
            );
        }
        assert!(
            w.rooms
                .iter()
                .filter(|r| r.name.contains("too narrow"))
                .count()
                <= 1
        );
    }
}

#[test]
fn the_robot_reaches_every_room_but_the_one_behind_the_narrow_door() {
    let radius = RobotSpec::default().radius_m + 0.05;
    // 200 m² seed 5 has no room under 20 m²: the smallest gets the narrow door.
    for (area, seed) in [
        (200.0, 5),
        (200.0, 11),
        (600.0, 12),
        (1500.0, 13),
        (2500.0, 14),
    ] {
        let g = generate(area, seed).unwrap();
        let reached = reachable_rooms(&g.world, radius);
        for (room, reached) in g.world.rooms.iter().zip(reached) {
            let narrow = Some(&room.name) == g.unreachable_room.as_ref();
            assert_eq!(reached, !narrow, "{area} m², seed {seed}: {}", room.name);
        }
        assert!(g.unreachable_room.is_some(), "{area}");
    }
}
