//! Furniture: small islands of non-free cells inside free space, segmented as floor.
//!
//! A chair or a bin in the laser map is a ring or an arc of occupied cells with unknown cells
//! inside, standing in free space; in a 2 m corridor it leaves two gaps narrower than a door,
//! and the corridor would be cut in two at it. Gaps between laser beams leave single unknown
//! cells in free floor too. Both are islands: 8-connected components of non-free cells (the
//! complement of 4-connected free space) that do not reach the map's edge. Every cell around
//! such a component is free, by construction, so only its size is checked.

use super::params::RoomParams;
use super::plane::Plane;

/// Marks the furniture islands of `plane` as free.
pub(super) fn fill_furniture(plane: &mut Plane, params: &RoomParams) {
    let res = plane.resolution_m();
    let max_cells = params.furniture_max_area_m2 / (res * res);
    let max_span_cells = params.furniture_max_length_m / res;
    let mut seen = vec![false; plane.len()];
    let mut stack = Vec::new();
    let mut island = Vec::new();
    for start in 0..plane.len() {
        if plane.free[start] || seen[start] || plane.is_frame(start) {
            continue;
        }
        seen[start] = true;
        stack.push(start);
        island.clear();
        let mut touches_frame = false;
        let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
        while let Some(p) = stack.pop() {
            island.push(p);
            let (x, y) = (p % plane.width, p / plane.width);
            (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
            for n in plane.neighbours8(p) {
                if plane.free[n] || seen[n] {
                    continue;
                }
                if plane.is_frame(n) {
                    // Reaching the frame: part of what surrounds the map, not an island.
                    // The rest of the component is still taken, so it is walked only once.
                    touches_frame = true;
                    continue;
                }
                seen[n] = true;
                stack.push(n);
            }
        }
        let span = (x1 - x0).max(y1 - y0) + 1;
        if !touches_frame && island.len() as f64 <= max_cells && span as f64 <= max_span_cells {
            for &p in &island {
                plane.free[p] = true;
            }
        }
    }
}
