//! Pinches: narrowings that are no doors.
//!
//! A corridor only a little wider than `door_max_width_m` (the house's 1.45 m hallway) falls
//! apart at every place where its rough laser walls pinch it below that width, and each
//! pinch looks like a door. A door, though, is narrower than at least one of the spaces it
//! opens into: past its jambs, the floor widens. So a meeting line is a door only if it is at
//! most `door_max_width_ratio` of the local width of the wider of its two rooms, that width
//! being twice the largest clearance of that room's cells near the line (within 1.5 door
//! widths); the rooms on the two sides of any other line are merged.
//!
//! Measured on the built-in worlds, doors come out at 0.5 of the wider side or less (a room's
//! width is capped at about 2.65 m, so a 1.2 m door into any room is at most 0.45; a 1.2 m door
//! into a 2 m corridor is 0.6), and the pinches of the rough 1.45 m hallway at 0.76-0.83.
//! A passage meeting a room is a door by this rule (the room is wide); a 1.1 m door between a
//! 1.45 m corridor and a 1.6 m wide closet is one too (1.1 < 0.7 x 1.6).
//!
//! A room's width at the line is also measured along the line itself, just inside the room
//! (`extent_along`): where a passage joins a corridor from the side (a T junction), the
//! corridor is hardly wider than the passage across its own axis, so by clearance alone the
//! mouth was a pinch and the passage merged into the corridor (the large suite's connectors,
//! 1.7 m wide between 1.9 m corridors); along the mouth, though, the corridor runs on past
//! both of its ends, as a room does past a door's jambs. A pinch of a hallway ends at the
//! hallway's walls on both sides.

use super::doors::DoorLine;
use super::merging::RoomMerges;
use super::params::RoomParams;
use super::plane::Plane;

/// How far from a door's centre a room's width is measured, in door widths.
const NEAR_DOORS: f64 = 1.5;
/// How far inside a room, from the line, its extent along the line is measured.
const INSIDE_M: [f64; 2] = [0.15, 0.5];
/// Extents along a line are followed this far each way, in door widths: beyond any door.
const ALONG_DOORS: f64 = 2.0;

/// Merges, in `labels`, the rooms on the two sides of each line of `lines` that is a pinch;
/// returns whether any were. Labels stay in `1..`, with gaps where rooms were merged away.
pub(super) fn merge_pinches(
    plane: &Plane,
    labels: &mut [u32],
    clear_sq: &[u32],
    lines: &[DoorLine],
    params: &RoomParams,
) -> bool {
    let res = plane.resolution_m();
    let radius_cells = NEAR_DOORS * params.door_max_width_m / res;
    let mut merges = RoomMerges::new(labels);
    for line in lines {
        let widest = line
            .rooms
            .map(|room| widest_near(plane, labels, clear_sq, room, line.center_m, radius_cells));
        let widest_sq = widest[0].max(widest[1]);
        // Centre distance D of the clearest cell: the space is about 2D - 0.5 cells wide (see
        // `doors`); BEYOND is far wider than any door.
        let across_m = (2.0 * (widest_sq as f64).sqrt() - 0.5) * res;
        let along_m = line
            .rooms
            .map(|room| extent_along(plane, labels, room, line, params))
            .into_iter()
            .fold(0.0, f64::max);
        let width_m = across_m.max(along_m);
        if line.width_m > params.door_max_width_ratio * width_m {
            merges.merge(line.rooms[0], line.rooms[1]);
        }
    }
    merges.apply(labels)
}

/// The length of the run of `room`'s cells along `line`, through the point a little inside
/// the room from the line's centre (the longest of the depths `INSIDE_M`; 0 where neither
/// point is in the room).
fn extent_along(
    plane: &Plane,
    labels: &[u32],
    room: u32,
    line: &DoorLine,
    params: &RoomParams,
) -> f64 {
    let res = plane.resolution_m();
    let [ux, uy] = line.along;
    let normal = [-uy, ux];
    let max_steps = (ALONG_DOORS * params.door_max_width_m / res).ceil() as usize;
    let in_room = |x: f64, y: f64| plane.index_of_m(x, y).is_some_and(|p| labels[p] == room);
    let mut longest: f64 = 0.0;
    for depth in INSIDE_M {
        for side in [1.0, -1.0] {
            let x = line.center_m[0] + side * depth * normal[0];
            let y = line.center_m[1] + side * depth * normal[1];
            if !in_room(x, y) {
                continue;
            }
            let run = |sign: f64| {
                (1..=max_steps)
                    .take_while(|&k| {
                        let t = sign * k as f64 * res;
                        in_room(x + t * ux, y + t * uy)
                    })
                    .count()
            };
            longest = longest.max((run(1.0) + run(-1.0) + 1) as f64 * res);
        }
    }
    longest
}

/// The largest squared clearance of `room`'s cells within `radius_cells` of `center_m`.
fn widest_near(
    plane: &Plane,
    labels: &[u32],
    clear_sq: &[u32],
    room: u32,
    center_m: [f64; 2],
    radius_cells: f64,
) -> u32 {
    let res = plane.resolution_m();
    // The centre in framed cell coordinates (continuous, cell centres at k + 0.5).
    let cx = center_m[0] / res - plane.geometry.origin[0] as f64 + 1.0;
    let cy = center_m[1] / res - plane.geometry.origin[1] as f64 + 1.0;
    let (w, h) = (plane.width as f64, plane.height as f64);
    let x0 = (cx - radius_cells).floor().clamp(0.0, w) as usize;
    let x1 = (cx + radius_cells).ceil().clamp(0.0, w) as usize;
    let y0 = (cy - radius_cells).floor().clamp(0.0, h) as usize;
    let y1 = (cy + radius_cells).ceil().clamp(0.0, h) as usize;
    let r2 = radius_cells * radius_cells;
    let mut widest = 0;
    for y in y0..y1 {
        let dy = y as f64 + 0.5 - cy;
        for x in x0..x1 {
            let dx = x as f64 + 0.5 - cx;
            let p = y * plane.width + x;
            if labels[p] == room && dx * dx + dy * dy <= r2 {
                widest = widest.max(clear_sq[p]);
            }
        }
    }
    widest
}
