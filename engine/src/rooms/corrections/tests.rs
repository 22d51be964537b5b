use super::super::{segment_rooms, segment_rooms_corrected, RoomMap, RoomParams};
use super::*;
use crate::testgrid::TestGrid;

const RES: f64 = 0.1;

/// A plan at 10 cm, `w` x `h` m, all wall but the rectangles of floor `[x0, y0, x1, y1]`.
fn plan(w_m: f64, h_m: f64, floor: &[[f64; 4]]) -> TestGrid {
    let (w, h) = ((w_m / RES).round() as usize, (h_m / RES).round() as usize);
    let rows: Vec<String> = (0..h)
        .map(|r| {
            let y = (h - 1 - r) as f64 * RES + RES / 2.0;
            (0..w)
                .map(|c| {
                    let x = c as f64 * RES + RES / 2.0;
                    let free = floor
                        .iter()
                        .any(|f| x >= f[0] && x < f[2] && y >= f[1] && y < f[3]);
                    if free {
                        '.'
                    } else {
                        '#'
                    }
                })
                .collect()
        })
        .collect();
    let rows: Vec<&str> = rows.iter().map(String::as_str).collect();
    TestGrid::from_ascii(RES, &rows)
}

/// Two 4 x 4 m rooms side by side, a 0.8 m door between them.
const TWO_ROOMS: [[f64; 4]; 3] = [
    [0.2, 0.2, 4.2, 4.2],
    [4.4, 0.2, 8.4, 4.2],
    [4.2, 1.8, 4.4, 2.6],
];

fn add(
    c: &mut RoomCorrections,
    r: Result<RoomCorrection, RoomCorrectionError>,
) -> Result<(), RoomCorrectionError> {
    c.push(r?)
}

fn rooms_of(grid: &TestGrid, corrections: &RoomCorrections) -> RoomMap {
    segment_rooms_corrected(grid, &RoomParams::default(), corrections).unwrap()
}

fn id_at(map: &RoomMap, x: f64, y: f64) -> u16 {
    map.room_at_point(x, y).map_or(0, |r| r.id)
}

/// `TWO_ROOMS` moved up by `dy` m.
fn two_rooms_up(dy: f64) -> Vec<[f64; 4]> {
    TWO_ROOMS
        .iter()
        .map(|f| [f[0], f[1] + dy, f[2], f[3] + dy])
        .collect()
}

#[test]
fn a_name_follows_its_room_when_the_map_grows_and_the_ids_change() {
    let grid = plan(8.6, 8.6, &two_rooms_up(4.2));
    let rooms = segment_rooms(&grid, &RoomParams::default()).unwrap();
    assert_eq!(rooms.rooms.len(), 2);
    let right = id_at(&rooms, 6.0, 6.2);
    let mut c = RoomCorrections::default();
    add(&mut c, RoomCorrection::rename(&rooms, right, " Lab ")).unwrap();
    let named = rooms_of(&grid, &c);
    assert_eq!(
        named.room_at_point(6.0, 6.2).unwrap().name.as_deref(),
        Some("Lab")
    );
    assert_eq!(named.room_at_point(2.0, 6.2).unwrap().name, None);

    // The robot finds a room below both, through a door: it comes first, the ids move.
    let mut floor = two_rooms_up(4.2);
    floor.push([0.2, 0.2, 8.4, 4.2]);
    floor.push([1.8, 4.2, 2.6, 4.4]);
    let grown = plan(8.6, 8.6, &floor);
    let renamed = rooms_of(&grown, &c);
    assert_eq!(renamed.rooms.len(), 3, "{:?}", renamed.rooms);
    assert_ne!(id_at(&renamed, 6.0, 6.2), right, "the ids changed");
    assert_eq!(
        renamed.room_at_point(6.0, 6.2).unwrap().name.as_deref(),
        Some("Lab")
    );
    assert_eq!(renamed.rooms.iter().filter(|r| r.name.is_some()).count(), 1);
}

#[test]
fn a_merge_survives_every_segmentation_and_removes_the_door() {
    let grid = plan(8.6, 4.4, &TWO_ROOMS);
    let rooms = segment_rooms(&grid, &RoomParams::default()).unwrap();
    assert_eq!((rooms.rooms.len(), rooms.doors.len()), (2, 1));
    let total: f64 = rooms.rooms.iter().map(|r| r.area_m2).sum();
    let mut c = RoomCorrections::default();
    add(&mut c, RoomCorrection::merge(&rooms, 1, 2)).unwrap();
    for _ in 0..3 {
        let merged = rooms_of(&grid, &c);
        assert_eq!(merged.rooms.len(), 1);
        assert!(merged.doors.is_empty());
        assert!((merged.rooms[0].area_m2 - total).abs() < 1e-9);
        assert_eq!(id_at(&merged, 2.0, 2.0), id_at(&merged, 6.0, 2.0));
    }
    assert_eq!(
        add(&mut c, RoomCorrection::merge(&rooms, 1, 1)),
        Err(RoomCorrectionError::SameRoom(1, 1))
    );
    assert_eq!(
        add(&mut c, RoomCorrection::merge(&rooms, 1, 7)),
        Err(RoomCorrectionError::UnknownRoom(7))
    );
}

#[test]
fn rooms_that_do_not_meet_are_not_merged() {
    let grid = plan(8.6, 4.4, &TWO_ROOMS[..2]);
    let rooms = segment_rooms(&grid, &RoomParams::default()).unwrap();
    assert_eq!(rooms.rooms.len(), 2);
    let mut c = RoomCorrections::default();
    assert_eq!(
        add(&mut c, RoomCorrection::merge(&rooms, 1, 2)),
        Err(RoomCorrectionError::NotNeighbours(1, 2))
    );
    assert!(c.is_empty());
}

#[test]
fn a_split_line_from_wall_to_wall_makes_two_rooms_with_a_door() {
    // One 8 x 4 m hall.
    let grid = plan(8.6, 4.4, &[[0.2, 0.2, 8.4, 4.2]]);
    let rooms = segment_rooms(&grid, &RoomParams::default()).unwrap();
    assert_eq!(rooms.rooms.len(), 1);
    let mut c = RoomCorrections::default();
    // Ending inside the floor: nothing is cut, and nothing is kept.
    assert_eq!(
        add(
            &mut c,
            RoomCorrection::split(&rooms, 1, [3.0, 0.0], [3.0, 3.0])
        ),
        Err(RoomCorrectionError::NoCut(1))
    );
    assert!(c.is_empty());
    add(
        &mut c,
        RoomCorrection::split(&rooms, 1, [3.05, -0.3], [3.05, 4.7]),
    )
    .unwrap();
    let split = rooms_of(&grid, &c);
    assert_eq!(split.rooms.len(), 2, "{:?}", split.rooms);
    let (a, b) = (id_at(&split, 1.0, 2.0), id_at(&split, 6.0, 2.0));
    assert!(a != 0 && b != 0 && a != b);
    let area = |id: u16| split.room(id).unwrap().area_m2;
    let total = rooms.rooms[0].area_m2;
    assert!((area(a) + area(b) - total).abs() < 1e-9, "no cell lost");
    assert!((area(a) - 2.85 * 4.0).abs() < 0.25, "{}", area(a));
    assert_eq!(split.doors.len(), 1);
    assert_eq!(split.doors[0].rooms, [a.min(b), a.max(b)]);

    // Split, then name the two halves: the names stick to each half.
    let split_rooms = split.clone();
    add(&mut c, RoomCorrection::rename(&split_rooms, a, "west")).unwrap();
    add(&mut c, RoomCorrection::rename(&split_rooms, b, "east")).unwrap();
    let named = rooms_of(&grid, &c);
    assert_eq!(
        named.room_at_point(1.0, 2.0).unwrap().name.as_deref(),
        Some("west")
    );
    assert_eq!(
        named.room_at_point(6.0, 2.0).unwrap().name.as_deref(),
        Some("east")
    );

    // A merge of the halves after the split undoes it, in the operator's order.
    add(&mut c, RoomCorrection::merge(&split_rooms, a, b)).unwrap();
    assert_eq!(rooms_of(&grid, &c).rooms.len(), 1);
}

#[test]
fn bad_corrections_are_refused_naming_the_field() {
    let grid = plan(8.6, 4.4, &TWO_ROOMS);
    let rooms = segment_rooms(&grid, &RoomParams::default()).unwrap();
    let mut c = RoomCorrections::default();
    assert_eq!(
        add(&mut c, RoomCorrection::rename(&rooms, 9, "x")),
        Err(RoomCorrectionError::UnknownRoom(9))
    );
    assert!(matches!(
        add(&mut c, RoomCorrection::rename(&rooms, 1, " ")),
        Err(RoomCorrectionError::BadName(_))
    ));
    assert!(matches!(
        add(&mut c, RoomCorrection::rename(&rooms, 1, "a\u{7}")),
        Err(RoomCorrectionError::BadName(_))
    ));
    let long = "é".repeat(MAX_NAME_CHARS + 1);
    assert_eq!(
        add(&mut c, RoomCorrection::rename(&rooms, 1, &long))
            .unwrap_err()
            .to_string(),
        "name: 65 characters, at most 64"
    );
    assert_eq!(
        add(
            &mut c,
            RoomCorrection::split(&rooms, 1, [f64::NAN, 0.0], [1.0, 1.0])
        )
        .unwrap_err()
        .to_string(),
        "from: (NaN, 0) is not a finite point within 10000 m of the origin"
    );
    assert!(matches!(
        add(
            &mut c,
            RoomCorrection::split(&rooms, 1, [0.0, 0.0], [0.0, 1e6])
        ),
        Err(RoomCorrectionError::BadPoint { field: "to", .. })
    ));
    assert!(matches!(
        add(
            &mut c,
            RoomCorrection::split(&rooms, 1, [1.0, 1.0], [1.0, 1.05])
        ),
        Err(RoomCorrectionError::BadLength(_))
    ));
    assert!(c.is_empty());
    for k in 0..MAX_ROOM_CORRECTIONS {
        add(&mut c, RoomCorrection::rename(&rooms, 1, &format!("n{k}"))).unwrap();
    }
    assert_eq!(
        add(&mut c, RoomCorrection::rename(&rooms, 1, "one more")),
        Err(RoomCorrectionError::TooMany)
    );
}

#[test]
fn a_seed_lies_deep_in_its_room() {
    let grid = plan(8.6, 4.4, &TWO_ROOMS);
    let rooms = segment_rooms(&grid, &RoomParams::default()).unwrap();
    for room in &rooms.rooms {
        let s = seed_of(&rooms, room.id).unwrap();
        assert_eq!(id_at(&rooms, s[0], s[1]), room.id);
        assert!((s[0] - room.centroid_m[0]).hypot(s[1] - room.centroid_m[1]) < 0.2);
    }
    assert_eq!(seed_of(&rooms, 0), None);
    assert_eq!(seed_of(&rooms, 3), None);
}
