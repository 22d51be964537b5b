//! Rooms around an island: a table or a free-standing partition (an obstacle larger than
//! furniture, standing free in the floor) near a wall leaves a strip of floor between them
//! that a disc of door width fits into, so the strip comes out as a room of its own, joined
//! to the room around it by the two gaps at the island's ends (on the generated offices, 2 m²
//! pockets beside tables, and rooms cut in two by a table across their middle: 1-3 rooms too
//! many per 1,000 m²). The rooms that are the only rooms beside an island, when they meet one
//! another (each pair joined through the others by meeting lines), are one space around it:
//! they are merged. A table or block in the middle of a room leaves a strip on every side,
//! up to four rooms around it, each meeting the next at a corner of the island. Only lines
//! that reach the island count: rooms around a closet in a corridor also meet, through doors
//! elsewhere, and are no one space.
//!
//! An island is an 8-connected component of non-floor cells that does not reach the map's
//! frame, at most `RoomParams::island_max_area_m2` (walls are joined to the building's
//! outline), and on average at least `MIN_THICKNESS_M` thick (its area over the longer side of
//! its bounding box): a free-standing partition is thin, and the rooms on its two sides stay
//! rooms (`tests.rs`, `a_free_standing_partition_is_not_furniture`).

use super::merging::RoomMerges;
use super::plane::Plane;

/// Thinner islands are partitions (walls are 0.1-0.2 m thick), not tables or blocks.
const MIN_THICKNESS_M: f64 = 0.3;
/// More rooms beside one island than this are not one space around it (a block in a hall
/// with rooms all around).
const MAX_ROOMS_AROUND: usize = 4;
/// With more than two rooms beside it, an island must be a block, not a stub of wall left
/// standing by the map's gaps, between a corridor and two rooms that open onto it: at least
/// this thick across its bounding box, and filling at least half of that box.
const BLOCK_MIN_SIDE_M: f64 = 0.6;
const BLOCK_MIN_FILL: f64 = 0.5;

/// Merges, in `labels`, the rooms around each island that only they touch, when they also
/// meet one another along lines of `meets` (room pairs, lower first); returns whether any
/// were.
/// Labels stay in `1..`, with gaps where rooms were merged away.
pub(super) fn merge_around_islands(
    plane: &Plane,
    labels: &mut [u32],
    meets: &[[u32; 2]],
    island_max_area_m2: f64,
) -> bool {
    let res = plane.resolution_m();
    let max_cells = (island_max_area_m2 / (res * res)).floor() as usize;
    if max_cells == 0 {
        return false;
    }
    let mut merges = RoomMerges::new(labels);
    let mut seen = vec![false; plane.len()];
    let mut stack = Vec::new();
    for start in 0..plane.len() {
        if plane.free[start] || seen[start] || plane.is_frame(start) {
            continue;
        }
        // Flood the component: its size, whether it reaches the frame, the rooms beside it.
        seen[start] = true;
        stack.push(start);
        let (mut cells, mut framed) = (0usize, false);
        let w = plane.width;
        let (mut lo, mut hi) = ([start % w, start / w], [start % w, start / w]);
        let mut beside: Vec<u32> = Vec::new();
        // Pairs of rooms whose cells touch next to the island (lower first).
        let mut touching: Vec<[u32; 2]> = Vec::new();
        while let Some(p) = stack.pop() {
            cells += 1;
            let (x, y) = (p % w, p / w);
            lo = [lo[0].min(x), lo[1].min(y)];
            hi = [hi[0].max(x), hi[1].max(y)];
            if plane.is_frame(p) {
                framed = true;
                continue;
            }
            for q in plane.neighbours8(p) {
                if plane.free[q] {
                    let l = labels[q];
                    if l != 0 && !beside.contains(&l) && beside.len() <= MAX_ROOMS_AROUND {
                        beside.push(l);
                    }
                    // Free cells beside a non-frame cell are not on the frame either.
                    for r in plane.neighbours4(q) {
                        let m = labels[r];
                        let pair = [l.min(m), l.max(m)];
                        if l != 0 && m != 0 && l != m && !touching.contains(&pair) {
                            touching.push(pair);
                        }
                    }
                }
            }
            for q in plane.neighbours8(p) {
                if !plane.free[q] && !seen[q] {
                    seen[q] = true;
                    stack.push(q);
                }
            }
        }
        let longer_side_m = ((hi[0] - lo[0]).max(hi[1] - lo[1]) + 1) as f64 * res;
        let thin = plane.area_m2(cells) / longer_side_m < MIN_THICKNESS_M;
        let sides_m = [hi[0] - lo[0] + 1, hi[1] - lo[1] + 1].map(|n| n as f64 * res);
        let block = sides_m[0].min(sides_m[1]) >= BLOCK_MIN_SIDE_M
            && plane.area_m2(cells) >= BLOCK_MIN_FILL * sides_m[0] * sides_m[1];
        let around = beside.len() == 2 || (block && (3..=MAX_ROOMS_AROUND).contains(&beside.len()));
        touching.retain(|pair| meets.contains(pair));
        if framed || cells > max_cells || thin || !around || !all_meet(&beside, &touching) {
            continue;
        }
        for &room in &beside[1..] {
            merges.merge(beside[0], room);
        }
    }
    merges.apply(labels)
}

/// Whether `rooms` are one group by the meeting lines among them alone.
fn all_meet(rooms: &[u32], meets: &[[u32; 2]]) -> bool {
    let mut reached = vec![false; rooms.len()];
    reached[0] = true;
    let mut grew = true;
    while grew {
        grew = false;
        for i in 0..rooms.len() {
            for j in 0..rooms.len() {
                let pair = [rooms[i].min(rooms[j]), rooms[i].max(rooms[j])];
                if reached[i] && !reached[j] && meets.contains(&pair) {
                    reached[j] = true;
                    grew = true;
                }
            }
        }
    }
    reached.iter().all(|&r| r)
}
