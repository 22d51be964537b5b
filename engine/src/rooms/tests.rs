//! Room segmentation on hand-made floor plans and on the built-in worlds.

use drivers::World;

use super::*;
use crate::map::grid::{Occupancy, OccupancyGrid, OccupancyParams};
use crate::testgrid::TestGrid;

const RES: f64 = 0.05;

/// A floor plan at 5 cm: everything occupied until rectangles of floor are carved out.
#[derive(Debug, Clone)]
struct Plan {
    width: usize,
    height: usize,
    cells: Vec<Occupancy>,
}

impl Plan {
    fn new(width_m: f64, height_m: f64) -> Self {
        let (width, height) = (
            (width_m / RES).round() as usize,
            (height_m / RES).round() as usize,
        );
        Self {
            width,
            height,
            cells: vec![Occupancy::Occupied; width * height],
        }
    }

    /// Sets the cells whose centres lie in `[x0, x1) x [y0, y1)` (metres).
    fn set(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, state: Occupancy) -> &mut Self {
        for y in 0..self.height {
            for x in 0..self.width {
                let (cx, cy) = ((x as f64 + 0.5) * RES, (y as f64 + 0.5) * RES);
                if cx >= x0 && cx < x1 && cy >= y0 && cy < y1 {
                    self.cells[y * self.width + x] = state;
                }
            }
        }
        self
    }

    fn free(&mut self, x0: f64, y0: f64, x1: f64, y1: f64) -> &mut Self {
        self.set(x0, y0, x1, y1, Occupancy::Free)
    }

    /// An object as the laser maps it: a ring of occupied cells with unknown inside.
    fn blob(&mut self, cx: f64, cy: f64, radius_m: f64) -> &mut Self {
        for y in 0..self.height {
            for x in 0..self.width {
                let (px, py) = ((x as f64 + 0.5) * RES, (y as f64 + 0.5) * RES);
                let d = ((px - cx).powi(2) + (py - cy).powi(2)).sqrt();
                if d <= radius_m {
                    self.cells[y * self.width + x] = if d > radius_m - 1.5 * RES {
                        Occupancy::Occupied
                    } else {
                        Occupancy::Unknown
                    };
                }
            }
        }
        self
    }

    fn grid(&self) -> OccupancyGrid {
        let geometry = GridGeometry {
            resolution_m: RES,
            origin: [0, 0],
            width: self.width,
            height: self.height,
        };
        states_to_grid(&geometry, &self.cells)
    }
}

fn states_to_grid(geometry: &GridGeometry, states: &[Occupancy]) -> OccupancyGrid {
    let mut grid = OccupancyGrid::new(OccupancyParams {
        resolution_m: geometry.resolution_m,
        ..OccupancyParams::default()
    });
    grid.set_from_states(geometry, states);
    grid
}

fn segment(grid: &OccupancyGrid) -> RoomMap {
    segment_rooms(grid, &RoomParams::default()).expect("default parameters are valid")
}

/// The room holding a point, by id.
fn id_at(map: &RoomMap, x: f64, y: f64) -> u16 {
    map.room_at_point(x, y).map_or(0, |r| r.id)
}

fn close(value: f64, want: f64, tolerance: f64) -> bool {
    (value - want).abs() <= tolerance
}

/// Shoelace area of an outline.
fn polygon_area_m2(polygon: &[[f64; 2]]) -> f64 {
    let n = polygon.len();
    let twice: f64 = (0..n)
        .map(|i| {
            let (a, b) = (polygon[i], polygon[(i + 1) % n]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum();
    twice / 2.0
}

/// What every map must satisfy: ids by position, labels and areas agree, rooms large enough,
/// doors between existing rooms and listed by both, outlines counter-clockwise around about
/// the room's area (they do not subtract holes).
fn check_invariants(map: &RoomMap, params: &RoomParams) {
    assert_eq!(map.labels.len(), map.geometry.len());
    let res = map.geometry.resolution_m;
    let mut cells = vec![0usize; map.rooms.len() + 1];
    for &l in &map.labels {
        assert!(usize::from(l) <= map.rooms.len(), "label {l} has no room");
        cells[usize::from(l)] += 1;
    }
    for (k, room) in map.rooms.iter().enumerate() {
        assert_eq!(usize::from(room.id), k + 1);
        let area = cells[k + 1] as f64 * res * res;
        assert!(close(room.area_m2, area, 1e-9), "room {} area", room.id);
        assert!(room.area_m2 >= params.min_room_area_m2 - 1e-9);
        assert!(room.outline_m.len() >= 3, "room {} outline", room.id);
        let outline_area = polygon_area_m2(&room.outline_m);
        assert!(
            outline_area >= room.area_m2 * 0.9 && outline_area <= room.area_m2 * 1.3 + 0.5,
            "room {}: outline area {outline_area} vs {}",
            room.id,
            room.area_m2
        );
        for &d in &room.door_ids {
            assert!(map.doors[d].rooms.contains(&room.id));
        }
    }
    for (k, door) in map.doors.iter().enumerate() {
        assert_eq!(door.id, k);
        assert!(door.rooms[0] < door.rooms[1]);
        for r in door.rooms {
            let room = map.room(r).expect("door's room exists");
            assert!(room.door_ids.contains(&door.id));
        }
        assert!(door.width_m >= params.door_min_width_m);
    }
}

/// Two 4 x 4 m rooms side by side, a wall `wall_m` thick between them with an opening
/// `opening_m` wide centred at y = 2.5.
fn two_rooms(wall_m: f64, opening_m: f64) -> Plan {
    let b0 = 4.5 + wall_m;
    let mut plan = Plan::new(b0 + 4.5, 5.0);
    plan.free(0.5, 0.5, 4.5, 4.5)
        .free(b0, 0.5, b0 + 4.0, 4.5)
        .free(4.5, 2.5 - opening_m / 2.0, b0, 2.5 + opening_m / 2.0);
    plan
}

#[test]
fn two_rooms_joined_by_a_door_are_two_rooms_and_one_door() {
    // Walls of one cell (a laser map's wall), of two, and a 25 cm masonry wall.
    for wall_m in [0.05, 0.1, 0.25] {
        let map = segment(&two_rooms(wall_m, 0.9).grid());
        check_invariants(&map, &RoomParams::default());
        assert_eq!(map.rooms.len(), 2, "wall {wall_m}: {:?}", map.rooms);
        assert_eq!(map.doors.len(), 1, "wall {wall_m}: {:?}", map.doors);
        let door = &map.doors[0];
        assert!(close(door.width_m, 0.9, 0.1), "wall {wall_m}: {door:?}");
        let middle = 4.5 + wall_m / 2.0;
        assert!(
            close(door.center_m[0], middle, 0.1) && close(door.center_m[1], 2.5, 0.1),
            "wall {wall_m}: {door:?}"
        );
        let (a, b) = (id_at(&map, 2.5, 2.5), id_at(&map, middle + 2.5, 2.5));
        assert!(a != 0 && b != 0 && a != b);
        assert_eq!(door.rooms, [a.min(b), a.max(b)]);
        for room in &map.rooms {
            assert!(close(room.area_m2, 16.0, 1.6), "wall {wall_m}: {room:?}");
            assert_eq!(room.kind, RoomKind::Room);
            assert_eq!(room.door_ids, vec![0]);
        }
    }
}

#[test]
fn a_wide_opening_joins_the_two_rooms() {
    for wall_m in [0.05, 0.25] {
        let map = segment(&two_rooms(wall_m, 2.5).grid());
        check_invariants(&map, &RoomParams::default());
        assert_eq!(map.rooms.len(), 1, "wall {wall_m}: {:?}", map.rooms);
        assert!(map.doors.is_empty());
        assert!(close(map.rooms[0].area_m2, 32.0 + 2.5 * wall_m, 1.0));
    }
}

#[test]
fn an_l_corridor_with_two_rooms_off_it_is_three_rooms_and_two_doors() {
    let mut plan = Plan::new(11.0, 9.0);
    plan.free(0.5, 0.5, 10.5, 2.5) // south arm
        .free(8.5, 0.5, 10.5, 8.5) // east arm
        .free(0.5, 2.6, 4.5, 6.6) // room above the south arm
        .free(2.0, 2.5, 3.0, 2.6) // its 1 m door
        .free(5.0, 4.0, 8.4, 8.5) // room west of the east arm
        .free(8.4, 6.0, 8.5, 7.0); // its 1 m door
    let map = segment(&plan.grid());
    check_invariants(&map, &RoomParams::default());
    assert_eq!(map.rooms.len(), 3, "{:?}", map.rooms);
    assert_eq!(map.doors.len(), 2, "{:?}", map.doors);
    let corridor = id_at(&map, 5.0, 1.5);
    assert_eq!(id_at(&map, 9.5, 7.5), corridor, "the L is one room");
    let room = map.room(corridor).expect("corridor");
    assert_eq!(room.kind, RoomKind::Corridor);
    assert!(close(room.area_m2, 32.0, 1.5), "{room:?}");
    let (north, west) = (id_at(&map, 2.5, 4.5), id_at(&map, 6.5, 6.0));
    assert!(north != corridor && west != corridor && north != west);
    for door in &map.doors {
        assert!(close(door.width_m, 1.0, 0.1), "{door:?}");
        assert!(door.rooms.contains(&corridor));
    }
    for id in [north, west] {
        assert_eq!(map.room(id).map(|r| r.kind), Some(RoomKind::Room));
    }
}

#[test]
fn a_long_narrow_passage_is_a_room_of_its_own() {
    let mut plan = Plan::new(13.0, 5.0);
    plan.free(0.5, 0.5, 4.5, 4.5)
        .free(4.5, 1.95, 8.5, 3.05)
        .free(8.5, 0.5, 12.5, 4.5);
    let map = segment(&plan.grid());
    check_invariants(&map, &RoomParams::default());
    assert_eq!(map.rooms.len(), 3, "{:?}", map.rooms);
    assert_eq!(map.doors.len(), 2, "{:?}", map.doors);
    let (a, passage, b) = (
        id_at(&map, 2.5, 2.5),
        id_at(&map, 6.5, 2.5),
        id_at(&map, 10.5, 2.5),
    );
    assert!(a != passage && b != passage && a != b && a != 0 && b != 0);
    let room = map.room(passage).expect("passage");
    assert_eq!(room.kind, RoomKind::Corridor);
    assert!(close(room.area_m2, 4.4, 0.5), "{room:?}");
    assert!(close(room.width_m, 1.1, 0.1), "{room:?}");
    for door in &map.doors {
        assert!(door.rooms.contains(&passage));
        assert!(close(door.width_m, 1.1, 0.15), "{door:?}");
    }
}

#[test]
fn an_object_in_a_corridor_does_not_cut_it() {
    let mut plan = Plan::new(11.0, 3.0);
    plan.free(0.5, 0.5, 10.5, 2.5).blob(5.5, 1.5, 0.2);
    let map = segment(&plan.grid());
    check_invariants(&map, &RoomParams::default());
    assert_eq!(map.rooms.len(), 1, "{:?}", map.rooms);
    assert!(map.doors.is_empty());
    assert_eq!(map.rooms[0].kind, RoomKind::Corridor);

    // Without the furniture rule, nor the islands' (islands.rs), the object leaves two gaps
    // of 0.8 m: doorways.
    let params = RoomParams {
        furniture_max_area_m2: 0.0,
        island_max_area_m2: 0.0,
        ..RoomParams::default()
    };
    let map = segment_rooms(&plan.grid(), &params).expect("valid");
    check_invariants(&map, &params);
    assert_eq!(map.rooms.len(), 2, "{:?}", map.rooms);
}

#[test]
fn a_free_standing_partition_is_not_furniture() {
    // A 3 m long, 10 cm thick partition with a 0.5 m gap at each end splits the hall: its
    // 0.3 m² would pass for furniture by area alone.
    let mut plan = Plan::new(5.0, 9.0);
    plan.free(0.5, 0.5, 4.5, 8.5)
        .set(0.5, 4.45, 4.5, 4.55, Occupancy::Occupied)
        .free(0.5, 4.45, 1.0, 4.55)
        .free(4.0, 4.45, 4.5, 4.55);
    let map = segment(&plan.grid());
    check_invariants(&map, &RoomParams::default());
    assert_eq!(map.rooms.len(), 2, "{:?}", map.rooms);
    assert_eq!(map.doors.len(), 2, "{:?}", map.doors);
}

#[test]
fn a_table_near_a_wall_does_not_make_a_room_of_the_strip_behind_it() {
    // A 6 x 5 m room, a 0.6 x 2.4 m table 2 m from its left wall: the strip behind the table
    // holds a disc of door width, the gaps at the table's ends (1.3 m) do not.
    let mut plan = Plan::new(7.0, 6.0);
    plan.free(0.5, 0.5, 6.5, 5.5)
        .set(2.5, 1.8, 3.1, 4.2, Occupancy::Occupied);
    let map = segment(&plan.grid());
    check_invariants(&map, &RoomParams::default());
    assert_eq!(map.rooms.len(), 1, "{:?}", map.rooms);
    assert!(map.doors.is_empty(), "{:?}", map.doors);
    assert!(
        close(map.rooms[0].area_m2, 30.0 - 1.44, 0.3),
        "{:?}",
        map.rooms
    );

    // Without the rule: the strip and the rest, joined by two doors.
    let params = RoomParams {
        island_max_area_m2: 0.0,
        ..RoomParams::default()
    };
    let map = segment_rooms(&plan.grid(), &params).expect("valid");
    check_invariants(&map, &params);
    assert_eq!(map.rooms.len(), 2, "{:?}", map.rooms);
    assert_eq!(map.doors.len(), 2, "{:?}", map.doors);
}

/// Regression (the large suite's connectors merged into their corridors): a 1.6 m passage
/// joining a 1.9 m corridor from the side, its mouth as wide as the passage and nearly as wide
/// as the corridor across, is a room of its own, and its mouth a door.
#[test]
fn a_passage_joining_a_corridor_from_the_side_is_a_room_of_its_own() {
    // The corridor along x (0.5-14.5, 0.5-2.4), the passage up from its middle (6.7-8.3).
    let mut plan = Plan::new(15.0, 11.0);
    plan.free(0.5, 0.5, 14.5, 2.4).free(6.7, 2.4, 8.3, 10.5);
    let map = segment(&plan.grid());
    check_invariants(&map, &RoomParams::default());
    assert_eq!(map.rooms.len(), 2, "{:?}", map.rooms);
    assert_eq!(map.doors.len(), 1, "{:?}", map.doors);
    let (corridor, passage) = (id_at(&map, 2.0, 1.5), id_at(&map, 7.5, 7.0));
    assert!(corridor != 0 && passage != 0 && corridor != passage);
    let door = &map.doors[0];
    assert!(close(door.center_m[0], 7.5, 0.2), "{door:?}");
    assert!(close(door.center_m[1], 2.4, 0.4), "{door:?}");

    // A pinch of a hallway, as wide as that mouth, still joins the hallway's two halves.
    let mut plan = Plan::new(15.0, 3.0);
    plan.free(0.5, 0.5, 14.5, 2.4)
        .set(7.0, 0.5, 7.4, 0.65, Occupancy::Occupied);
    let map = segment(&plan.grid());
    check_invariants(&map, &RoomParams::default());
    assert_eq!(map.rooms.len(), 1, "{:?}", map.rooms);
}

/// Regression (the 3,000 m² floor's corridors, connectors and dead ends came out as one
/// room): a passage as wide as a corridor, joining it from the side, holds the disc of door
/// width all along and has no line to the corridor; it is a room of its own, split at the
/// corridor's wall (a T), while a corridor's bend (an L) stays one room.
#[test]
fn a_corridor_wide_passage_off_a_corridor_is_a_room_of_its_own_but_a_bend_is_not() {
    // The corridor along x (0.5-20.5, 0.5-2.9), the passage up from it (9.0-10.9) to 12 m.
    let mut plan = Plan::new(21.0, 12.5);
    plan.free(0.5, 0.5, 20.5, 2.9).free(9.0, 2.9, 10.9, 12.0);
    let map = segment(&plan.grid());
    check_invariants(&map, &RoomParams::default());
    assert_eq!(map.rooms.len(), 2, "{:?}", map.rooms);
    let (corridor, passage) = (id_at(&map, 2.0, 1.7), id_at(&map, 10.0, 8.0));
    assert!(corridor != 0 && passage != 0 && corridor != passage);
    // The corridor keeps the square where they meet.
    assert_eq!(id_at(&map, 10.0, 2.0), corridor);
    assert_eq!(id_at(&map, 10.0, 3.5), passage);
    for room in &map.rooms {
        assert_eq!(room.kind, RoomKind::Corridor, "{room:?}");
    }

    // The same two as an L: the passage at the corridor's end.
    let mut plan = Plan::new(21.0, 12.5);
    plan.free(0.5, 0.5, 20.5, 2.9).free(18.6, 2.9, 20.5, 12.0);
    let map = segment(&plan.grid());
    check_invariants(&map, &RoomParams::default());
    assert_eq!(map.rooms.len(), 1, "{:?}", map.rooms);
}

/// Regression (the large suite's lounges and labs came out in four pieces): a block in the
/// middle of a narrow room leaves a strip on each side and the room's two ends, four rooms
/// around it that meet at its corners; they are one room.
#[test]
fn a_block_in_the_middle_of_a_room_leaves_it_one_room() {
    // A 4.2 x 11 m room, a 1.4 x 3.4 m block in its middle: strips of 1.4 m beside it.
    let mut plan = Plan::new(5.2, 12.0);
    plan.free(0.5, 0.5, 4.7, 11.5)
        .set(1.9, 4.3, 3.3, 7.7, Occupancy::Occupied);
    let map = segment(&plan.grid());
    check_invariants(&map, &RoomParams::default());
    assert_eq!(map.rooms.len(), 1, "{:?}", map.rooms);
    assert!(map.doors.is_empty(), "{:?}", map.doors);
}

#[test]
fn a_closet_behind_a_door_is_part_of_its_room() {
    let mut plan = Plan::new(6.0, 5.0);
    plan.free(0.5, 0.5, 4.5, 4.5)
        .free(4.6, 1.5, 5.6, 2.7)
        .free(4.5, 1.7, 4.6, 2.5);
    let map = segment(&plan.grid());
    check_invariants(&map, &RoomParams::default());
    assert_eq!(map.rooms.len(), 1, "{:?}", map.rooms);
    assert!(map.doors.is_empty());
    assert_eq!(id_at(&map, 5.1, 2.1), id_at(&map, 2.5, 2.5));
    assert!(close(map.rooms[0].area_m2, 16.0 + 1.2 + 0.08, 0.3));
}

#[test]
fn a_bend_in_a_passage_almost_as_wide_as_a_door_does_not_cut_it() {
    // The arms are narrower than the widest door, but at 1.65 m the bend holds a disc of that
    // width: a tiny core, whose wide space is no room of its own (its meeting line with the
    // long arm is no constriction). The short arm (1 m) is then a doorway, shared between the
    // bend and the room it leads from.
    for width_m in [1.1, 1.45, 1.65] {
        let mut plan = Plan::new(10.0, 11.0);
        let (x1, y1) = (5.5 + width_m, 1.0 + width_m);
        plan.free(0.5, 0.5, 4.5, 4.5)
            .free(4.5, 1.0, x1, y1)
            .free(5.5, 1.0, x1, 6.5)
            .free(4.0, 6.5, 8.0, 10.5);
        let map = segment(&plan.grid());
        check_invariants(&map, &RoomParams::default());
        assert_eq!(map.rooms.len(), 3, "width {width_m}: {:?}", map.rooms);
        assert_eq!(map.doors.len(), 2, "width {width_m}: {:?}", map.doors);
        let passage = id_at(&map, 5.5 + width_m / 2.0, 1.0 + width_m / 2.0);
        assert_eq!(id_at(&map, 5.5 + width_m / 2.0, 5.0), passage);
    }
}

#[test]
fn a_small_room_behind_a_door_is_a_room() {
    // 1.6 x 1.6 m: too small for its core's wide space to count, large enough as a room.
    let mut plan = Plan::new(6.7, 5.0);
    plan.free(0.5, 0.5, 4.5, 4.5)
        .free(4.6, 1.5, 6.2, 3.1)
        .free(4.5, 1.9, 4.6, 2.7);
    let map = segment(&plan.grid());
    check_invariants(&map, &RoomParams::default());
    assert_eq!(map.rooms.len(), 2, "{:?}", map.rooms);
    assert_eq!(map.doors.len(), 1, "{:?}", map.doors);
    assert!(close(map.doors[0].width_m, 0.8, 0.1), "{:?}", map.doors);
}

#[test]
fn degenerate_grids_give_sensible_maps() {
    let params = RoomParams::default();
    let empty = segment_rooms(&TestGrid::from_ascii(RES, &[]), &params).expect("valid");
    assert!(empty.rooms.is_empty() && empty.doors.is_empty() && empty.labels.is_empty());

    let unknown = vec!["?".repeat(60); 40];
    let rows: Vec<&str> = unknown.iter().map(String::as_str).collect();
    let map = segment_rooms(&TestGrid::from_ascii(RES, &rows), &params).expect("valid");
    assert!(map.rooms.is_empty() && map.labels.iter().all(|&l| l == 0));

    // All free: the map's edge bounds it, one room of 5 x 5 m.
    let free = vec![".".repeat(100); 100];
    let rows: Vec<&str> = free.iter().map(String::as_str).collect();
    let map = segment_rooms(&TestGrid::from_ascii(RES, &rows), &params).expect("valid");
    check_invariants(&map, &params);
    assert_eq!(map.rooms.len(), 1);
    assert!(close(map.rooms[0].area_m2, 25.0, 1e-9));
    assert!(map.labels.iter().all(|&l| l == 1));
    assert_eq!(
        map.rooms[0].outline_m.len(),
        4,
        "{:?}",
        map.rooms[0].outline_m
    );

    // Free, but smaller than a room.
    let small = vec![".".repeat(10); 10];
    let rows: Vec<&str> = small.iter().map(String::as_str).collect();
    let map = segment_rooms(&TestGrid::from_ascii(RES, &rows), &params).expect("valid");
    assert!(map.rooms.is_empty());

    for rows in [&["."][..], &["#"], &["?"], &[".#", "#."], &["", ""]] {
        let map = segment_rooms(&TestGrid::from_ascii(RES, rows), &params).expect("valid");
        assert!(map.rooms.is_empty(), "{rows:?}");
    }

    // A 1 m grid: one cell is a room.
    let map = segment_rooms(&TestGrid::from_ascii(1.0, &["...", "..."]), &params).expect("ok");
    check_invariants(&map, &params);
    assert_eq!(map.rooms.len(), 1);

    assert!(segment_rooms(&TestGrid::from_ascii(0.0, &["..."]), &params).is_err());
    assert!(segment_rooms(&TestGrid::from_ascii(f64::NAN, &["..."]), &params).is_err());
}

#[test]
fn noise_never_panics_and_keeps_the_invariants() {
    let mut state = 0x2545_f491_4f6c_dd1d_u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    for (w, h, free_percent) in [(120, 90, 70), (90, 120, 90), (64, 64, 50), (150, 40, 97)] {
        let cells: Vec<Occupancy> = (0..w * h)
            .map(|_| match next() % 100 {
                v if v < free_percent => Occupancy::Free,
                v if v % 2 == 0 => Occupancy::Occupied,
                _ => Occupancy::Unknown,
            })
            .collect();
        let geometry = GridGeometry {
            resolution_m: RES,
            origin: [-37, 12],
            width: w,
            height: h,
        };
        for params in [
            RoomParams::default(),
            RoomParams {
                min_room_area_m2: 0.01,
                door_min_width_m: 0.0,
                ..RoomParams::default()
            },
        ] {
            let map = segment_rooms(&states_to_grid(&geometry, &cells), &params).expect("ok");
            check_invariants_without_outline_area(&map, &params);
        }
    }
}

/// The invariants, but noise's rooms are full of holes, so their outlines enclose far more
/// than their area.
fn check_invariants_without_outline_area(map: &RoomMap, params: &RoomParams) {
    let mut trimmed = map.clone();
    for room in &mut trimmed.rooms {
        let side = room.area_m2.sqrt();
        room.outline_m = vec![[0.0, 0.0], [side, 0.0], [side, side], [0.0, side]];
    }
    check_invariants(&trimmed, params);
    for room in &map.rooms {
        assert!(room.outline_m.len() >= 3);
        assert!(room.outline_m.iter().flatten().all(|v| v.is_finite()));
    }
}

#[test]
fn outlines_follow_the_walls_of_an_l_shaped_room() {
    let mut plan = Plan::new(7.0, 7.0);
    plan.free(0.5, 0.5, 6.5, 3.0).free(0.5, 3.0, 3.0, 6.5);
    let map = segment(&plan.grid());
    check_invariants(&map, &RoomParams::default());
    assert_eq!(map.rooms.len(), 1);
    let outline = &map.rooms[0].outline_m;
    let want = [
        [0.5, 0.5],
        [6.5, 0.5],
        [6.5, 3.0],
        [3.0, 3.0],
        [3.0, 6.5],
        [0.5, 6.5],
    ];
    assert_eq!(outline.len(), want.len(), "{outline:?}");
    for (got, want) in outline.iter().zip(want) {
        assert!(
            close(got[0], want[0], 1e-9) && close(got[1], want[1], 1e-9),
            "{outline:?}"
        );
    }
    assert!(close(polygon_area_m2(outline), map.rooms[0].area_m2, 1e-9));
}

#[test]
fn params_default_validate_and_round_trip() {
    let params = RoomParams::default();
    assert_eq!(params.validate(), Ok(()));
    let json = serde_json::to_string(&params).expect("serialises");
    let back: RoomParams = serde_json::from_str(&json).expect("parses");
    assert_eq!(back, params);
    let partial: RoomParams =
        serde_json::from_str(r#"{"door_max_width_m": 1.5}"#).expect("defaults fill in");
    assert_eq!(partial.door_max_width_m, 1.5);
    assert_eq!(partial.min_room_area_m2, params.min_room_area_m2);
    assert!(serde_json::from_str::<RoomParams>(r#"{"door_width": 1.0}"#).is_err());

    for (params, field) in [
        (
            RoomParams {
                door_max_width_m: 0.0,
                ..RoomParams::default()
            },
            "door_max_width_m",
        ),
        (
            RoomParams {
                min_room_area_m2: f64::NAN,
                ..RoomParams::default()
            },
            "min_room_area_m2",
        ),
        (
            RoomParams {
                furniture_max_area_m2: -1.0,
                ..RoomParams::default()
            },
            "furniture_max_area_m2",
        ),
        (
            RoomParams {
                corridor_max_width_m: f64::INFINITY,
                ..RoomParams::default()
            },
            "corridor_max_width_m",
        ),
    ] {
        let err = params.validate().expect_err("invalid");
        assert!(err.contains(field), "{err}");
        let grid = TestGrid::from_ascii(RES, &["..."]);
        assert!(segment_rooms(&grid, &params).is_err());
    }
}

#[test]
fn a_room_map_serialises_and_reads_back() {
    let map = segment(&two_rooms(0.1, 0.9).grid());
    let json = serde_json::to_value(&map).expect("serialises");
    assert_eq!(json["geometry"]["resolution_m"], 0.05);
    assert_eq!(json["rooms"][0]["kind"], "room");
    assert!(json["doors"][0]["width_m"].is_number());
    let back: RoomMap = serde_json::from_value(json).expect("reads back");
    assert_eq!(back, map);
}

/// A world as a laser map would show it: the truth's floor, with the walls drawn as the cells
/// they run through. (The truth grid keeps a wall lying on a cell edge as a blocked edge
/// between two free cells, so on its own it loses every zero-thickness inner wall: the door
/// jambs of the pacom start room, for one.)
fn world_grid(world: &World, res: f64) -> OccupancyGrid {
    let truth = world.truth_grid(res);
    let geometry = GridGeometry {
        resolution_m: res,
        origin: truth.origin_cell,
        width: truth.width,
        height: truth.height,
    };
    let mut states: Vec<Occupancy> = truth
        .free
        .iter()
        .map(|&f| {
            if f {
                Occupancy::Free
            } else {
                Occupancy::Occupied
            }
        })
        .collect();
    for [a, b] in &world.walls {
        let length = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        let steps = (length / (res / 4.0)).ceil().max(1.0) as usize;
        for k in 0..=steps {
            // Just inside the ends: a jamb ending on a cell edge does not take the next cell.
            let t = (k as f64 / steps as f64)
                .clamp(1e-6 / length.max(1e-6), 1.0 - 1e-6 / length.max(1e-6));
            let (x, y) = (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]));
            let cell = [
                (x / res + 1e-9).floor() as i64,
                (y / res + 1e-9).floor() as i64,
            ];
            if let Some(i) = geometry.index(cell) {
                states[i] = Occupancy::Occupied;
            }
        }
    }
    states_to_grid(&geometry, &states)
}

fn builtin(name: &str) -> World {
    World::builtin(name)
        .expect("built-in exists")
        .expect("built-in loads")
}

/// For each named room of the world: the detected room holding most of its cells, and the
/// share of its cells in that room.
fn match_named_rooms(world: &World, map: &RoomMap) -> Vec<(String, u16, f64)> {
    // One pass over the cells: counts[named room][detected room].
    let mut counts = vec![vec![0usize; map.rooms.len() + 1]; world.rooms.len()];
    for (i, &l) in map.labels.iter().enumerate() {
        let c = map.geometry.center_of(map.geometry.cell_at(i));
        if let Some(k) = world.room_index_at([c.x, c.y]) {
            counts[k][usize::from(l)] += 1;
        }
    }
    world
        .rooms
        .iter()
        .zip(&counts)
        .map(|(named, counts)| {
            let total: usize = counts[1..].iter().sum();
            let (best, n) = counts
                .iter()
                .enumerate()
                .skip(1)
                .max_by_key(|(_, &n)| n)
                .map_or((0, 0), |(l, &n)| (l as u16, n));
            (named.name.clone(), best, n as f64 / total.max(1) as f64)
        })
        .collect()
}

fn report(world: &World, map: &RoomMap) {
    eprintln!(
        "{}: {} rooms, {} doors",
        world.name,
        map.rooms.len(),
        map.doors.len()
    );
    for room in &map.rooms {
        eprintln!(
            "  room {} {:?}: {:.2} m², width {:.2} m, centroid ({:.2}, {:.2}), {} corners, doors {:?}",
            room.id,
            room.kind,
            room.area_m2,
            room.width_m,
            room.centroid_m[0],
            room.centroid_m[1],
            room.outline_m.len(),
            room.door_ids
        );
    }
    for door in &map.doors {
        eprintln!(
            "  door {}: rooms {:?}, ({:.2}, {:.2}), {:.2} m",
            door.id, door.rooms, door.center_m[0], door.center_m[1], door.width_m
        );
    }
    for (name, id, share) in match_named_rooms(world, map) {
        eprintln!(
            "  {name}: mostly room {id} ({:.0} % of its cells)",
            share * 100.0
        );
    }
}

#[test]
fn the_pacom_world_has_four_rooms() {
    let world = builtin("pacom");
    let map = segment(&world_grid(&world, RES));
    report(&world, &map);
    check_invariants(&map, &RoomParams::default());
    assert_eq!(map.rooms.len(), 4);
    let start = id_at(&map, 2.0, 2.0);
    let corridor = id_at(&map, 6.0, 1.5);
    let passage = id_at(&map, 10.5, 3.5);
    let hidden = id_at(&map, 9.0, 7.5);
    let mut ids = vec![start, corridor, passage, hidden];
    ids.sort_unstable();
    ids.dedup();
    assert_eq!(ids.len(), 4, "{start} {corridor} {passage} {hidden}");
    assert!(!ids.contains(&0));
    assert_eq!(id_at(&map, 12.5, 8.0), corridor, "the L is one corridor");
    assert_eq!(id_at(&map, 9.5, 5.0), passage, "the passage's north arm");
    assert_eq!(map.room(corridor).map(|r| r.kind), Some(RoomKind::Corridor));
    assert_eq!(map.room(passage).map(|r| r.kind), Some(RoomKind::Corridor));
    for id in [start, hidden] {
        assert_eq!(map.room(id).map(|r| r.kind), Some(RoomKind::Room));
    }
    let pairs: Vec<[u16; 2]> = map.doors.iter().map(|d| d.rooms).collect();
    let pair = |a: u16, b: u16| [a.min(b), a.max(b)];
    assert_eq!(map.doors.len(), 3, "{:?}", map.doors);
    for want in [
        pair(start, corridor),
        pair(corridor, passage),
        pair(passage, hidden),
    ] {
        assert!(pairs.contains(&want), "{want:?} in {pairs:?}");
    }
    // 1.1-1.2 m between the walls' centre lines, 1.0-1.1 m between their 0.1 m faces.
    for door in &map.doors {
        assert!(close(door.width_m, 1.05, 0.1), "{door:?}");
    }
    for (name, _, share) in match_named_rooms(&world, &map) {
        assert!(share > 0.9, "{name}: {share}");
    }
}

#[test]
fn office_and_house_segment_into_their_named_rooms() {
    // The house's living room and kitchen share a 1.5 m opening: a door by the default
    // `door_max_width_m`, so they are two rooms, as the world names them.
    for (name, rooms, doors) in [("office", 7, 6), ("house", 6, 6)] {
        let world = builtin(name);
        let map = segment(&world_grid(&world, RES));
        report(&world, &map);
        check_invariants(&map, &RoomParams::default());
        assert_eq!(world.rooms.len(), rooms);
        assert_eq!(map.rooms.len(), rooms, "{name}");
        assert_eq!(map.doors.len(), doors, "{name}");
        let matches = match_named_rooms(&world, &map);
        let mut ids: Vec<u16> = matches.iter().map(|m| m.1).collect();
        ids.sort_unstable();
        ids.dedup();
        assert_eq!(ids.len(), rooms, "{name}: {matches:?}");
        for (room, _, share) in &matches {
            assert!(*share > 0.95, "{name}, {room}: {share}");
        }
        let corridors: Vec<&Room> = map
            .rooms
            .iter()
            .filter(|r| r.kind == RoomKind::Corridor)
            .collect();
        assert_eq!(corridors.len(), 1, "{name}: {corridors:?}");
    }
}

#[test]
fn a_400_by_400_grid_segments() {
    // Timing is printed, not asserted: the machines that run the tests vary.
    let mut plan = Plan::new(20.0, 20.0);
    for row in 0..4 {
        for col in 0..4 {
            let (x, y) = (0.5 + col as f64 * 4.8, 0.5 + row as f64 * 4.8);
            plan.free(x, y, x + 4.6, y + 4.6);
            if col < 3 {
                plan.free(x + 4.6, y + 1.5, x + 4.8, y + 2.4);
            }
            if row < 3 {
                plan.free(x + 1.5, y + 4.6, x + 2.5, y + 4.8);
            }
            plan.blob(x + 2.3, y + 2.3, 0.25);
        }
    }
    let grid = plan.grid();
    assert_eq!(grid.geometry().len(), 400 * 400);
    let mut fastest = std::time::Duration::MAX;
    let mut map = segment(&grid);
    for _ in 0..5 {
        let t0 = std::time::Instant::now();
        map = segment(&grid);
        fastest = fastest.min(t0.elapsed());
    }
    eprintln!(
        "400 x 400: {} rooms, {} doors in {fastest:?} (fastest of 5)",
        map.rooms.len(),
        map.doors.len()
    );
    check_invariants(&map, &RoomParams::default());
    assert_eq!(map.rooms.len(), 16);
    assert_eq!(map.doors.len(), 24);
}

/// A laser map's faults on a clean map: unknown beyond the walls (the laser does not see
/// through them), unknown specks in free floor (gaps between beams), and rough walls
/// (occupied cells sticking out of them).
fn roughen(grid: &OccupancyGrid, seed: u64) -> OccupancyGrid {
    let mut state = seed | 1;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state % 1000
    };
    let g = *grid.geometry();
    let states: Vec<Occupancy> = (0..g.len()).map(|i| grid.state_at_index(i)).collect();
    let mut out = states.clone();
    let (w, h) = (g.width, g.height);
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            let neighbours = [
                (x > 0).then(|| i - 1),
                (x + 1 < w).then(|| i + 1),
                (y > 0).then(|| i - w),
                (y + 1 < h).then(|| i + w),
            ];
            let near = |s: Occupancy| neighbours.iter().flatten().any(|&n| states[n] == s);
            out[i] = match states[i] {
                Occupancy::Occupied if !near(Occupancy::Free) => Occupancy::Unknown,
                Occupancy::Free if near(Occupancy::Occupied) && next() < 150 => Occupancy::Occupied,
                Occupancy::Free if next() < 30 => Occupancy::Unknown,
                s => s,
            };
        }
    }
    states_to_grid(&g, &out)
}

#[test]
fn the_pacom_world_keeps_its_four_rooms_in_a_rough_map() {
    let world = builtin("pacom");
    for seed in [1, 2, 3] {
        let map = segment(&roughen(&world_grid(&world, RES), seed));
        check_invariants(&map, &RoomParams::default());
        assert_eq!(map.rooms.len(), 4, "seed {seed}: {:?}", map.rooms);
        assert_eq!(map.doors.len(), 3, "seed {seed}: {:?}", map.doors);
        for (name, _, share) in match_named_rooms(&world, &map) {
            assert!(share > 0.85, "seed {seed}, {name}: {share}");
        }
    }
    for name in ["office", "house"] {
        let world = builtin(name);
        let clean = segment(&world_grid(&world, RES));
        for seed in [1, 2] {
            let map = segment(&roughen(&world_grid(&world, RES), seed));
            check_invariants(&map, &RoomParams::default());
            assert_eq!(map.rooms.len(), clean.rooms.len(), "{name} seed {seed}");
            assert_eq!(map.doors.len(), clean.doors.len(), "{name} seed {seed}");
        }
    }
}

/// The generated floors of the large suite (worlds/large), loaded.
fn large_suite() -> Vec<World> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../worlds/large");
    ["office-1000", "office-1500", "office-2000", "office-3000"]
        .iter()
        .map(|name| {
            let path = dir.join(format!("{name}.json"));
            World::load(&path, None).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        })
        .collect()
}

/// The kind a named room of a generated floor has: its name says (docs/worlds.md).
fn named_kind(name: &str) -> RoomKind {
    if name.contains("corridor") || name.contains("connector") {
        RoomKind::Corridor
    } else {
        RoomKind::Room
    }
}

/// Regression: the floor of an office, meeting room or lab around its table is as narrow as
/// a corridor, and 27 of the suite's 246 rooms were called corridors (reports listing
/// "corridor 12 · 31 m²" for an office). A room found alone (no other named room in it)
/// must have the kind its name says, but for one per floor.
#[test]
fn rooms_of_the_large_suite_have_the_kind_their_names_say() {
    for world in large_suite() {
        let map = segment(&world_grid(&world, RES));
        let matches = match_named_rooms(&world, &map);
        let alone = |id: u16| matches.iter().filter(|m| m.1 == id).count() == 1;
        let wrong: Vec<String> = matches
            .iter()
            .filter(|(_, id, _)| alone(*id))
            .filter_map(|(name, id, _)| {
                let kind = map.room(*id).map(|r| r.kind);
                (kind != Some(named_kind(name))).then(|| format!("{name}: {kind:?}"))
            })
            .collect();
        assert!(wrong.len() <= 1, "{}: {wrong:?}", world.name);
    }
}

/// Regression (the large suite's rooms: corridor networks merged, lounges and labs with a block
/// in them split, 4 of 8 missions within one of the true count): on the suite's truth, every
/// floor's rooms are within one of the named ones, and each named room is found alone (its
/// own room holds most of it, and no other named room holds more of that room) on at least
/// 90 % of them.
#[test]
fn the_large_suite_segments_into_its_named_rooms() {
    for world in large_suite() {
        let map = segment(&world_grid(&world, RES));
        let matches = match_named_rooms(&world, &map);
        let alone = matches
            .iter()
            .filter(|(_, id, _)| *id != 0 && matches.iter().filter(|m| m.1 == *id).count() == 1)
            .count();
        let truth = world.rooms.len();
        assert!(
            map.rooms.len().abs_diff(truth) <= 1,
            "{}: {} rooms of {truth}",
            world.name,
            map.rooms.len()
        );
        assert!(
            alone as f64 >= 0.9 * truth as f64,
            "{}: {alone} of {truth} named rooms alone ({} found)",
            world.name,
            map.rooms.len()
        );
    }
}
