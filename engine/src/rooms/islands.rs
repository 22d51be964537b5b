//! Rooms around an island: a table or a free-standing partition (an obstacle larger than
//! furniture, standing free in the floor) near a wall leaves a strip of floor between them
//! that a disc of door width fits into, so the strip comes out as a room of its own, joined
//! to the room around it by the two gaps at the island's ends (on the generated offices, 2 m²
//! pockets beside tables, and rooms cut in two by a table across their middle: 1-3 rooms too
//! many per 1,000 m²). Two rooms that are the only rooms beside an island, and that meet, are
//! one space around it: they are merged.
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

/// Merges, in `labels`, the two rooms around each island that only they touch, when they
/// also meet along a line of `meets` (room pairs, lower first); returns whether any were.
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
                    if l != 0 && !beside.contains(&l) && beside.len() < 3 {
                        beside.push(l);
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
        if framed || cells > max_cells || thin || beside.len() != 2 {
            continue;
        }
        let pair = [beside[0].min(beside[1]), beside[0].max(beside[1])];
        if !meets.contains(&pair) {
            continue;
        }
        merges.merge(pair[0], pair[1]);
    }
    merges.apply(labels)
}
