//! Room cores and the wide space around them: a morphological opening of the floor with a
//! disc as wide as the widest door.
//!
//! The centres of the discs that fit in the floor (cells with clearance ≥ r) are the
//! *erosion*; a doorway narrower than 2r holds none, so the erosion falls apart at doors,
//! and each of its 4-connected components is a room core. The *opening* (every cell within
//! r of a centre) is the part of the floor those discs sweep: rooms and wide corridors up to
//! their walls, but neither doorways nor narrow passages. Where a door is a gap in a thin
//! wall, the discs of the two sides reach through it and their sweeps overlap, so the
//! opening's cells are not grouped into components (that would join the two rooms again)
//! but labelled by a wavefront from the cores: each cell goes to the core that reaches it
//! first, and the two wavefronts meet in the doorway. The cells the discs sweep in the mouth
//! of a doorway or a passage are then left to the narrow floor (see `NECK_RATIO`), so that
//! rooms end at their doorways rather than a few decimetres into them.
//!
//! Distances are between cell centres; a cell's *clearance* is its distance to the nearest
//! non-free cell less half a cell, which is the distance to that cell's edge, so that the
//! middle cell of an n-cell-wide corridor has a clearance of half the corridor's width.

use std::collections::VecDeque;

use crate::map::distance::DistanceTransform;

use super::params::RoomParams;
use super::plane::Plane;

/// Squared centre distances (in cells) from every framed cell to the nearest non-free cell,
/// exact up to `cap_cells`, `distance::BEYOND` farther.
pub(super) fn clearance_sq(
    plane: &Plane,
    cap_cells: usize,
    dt: &mut DistanceTransform,
) -> Vec<u32> {
    let mut out = vec![0; plane.len()];
    let w = plane.width;
    dt.run(
        plane.width,
        plane.height,
        cap_cells,
        |p| !plane.free[p],
        |y, row| out[y * w..(y + 1) * w].copy_from_slice(row),
    );
    out
}

/// Clearance in metres from a squared centre distance (`cap_m` for one beyond the cap).
pub(super) fn clearance_m(sq: u32, res: f64, cap_m: f64) -> f64 {
    if sq == crate::map::distance::BEYOND {
        return cap_m;
    }
    ((sq as f64).sqrt() - 0.5).max(0.0) * res
}

/// The disc radius in cells, measured from a centre as clearances are (see the module doc):
/// a cell is a disc centre when its centre distance to the nearest non-free cell is at least
/// this.
pub(super) fn disc_reach_cells(params: &RoomParams, res: f64) -> f64 {
    params.door_max_width_m / 2.0 / res + 0.5
}

/// Where the discs reach into a doorway or the mouth of a passage, they cover its first
/// decimetres: a cell there is far from the centre of the disc that covers it (the centres
/// stay a disc's radius R from the jambs) and far from the walls (half the gap). Anywhere
/// along a wall, the distance to the nearest centre and the clearance add up to R (the nearest
/// centre lies straight out from the wall); in the middle of a gap of half-width h, on its
/// line, they add up to sqrt(R² - h²) + h, 1.31-1.41 R for the gaps of doors (h from 0.54 R
/// to 0.92 R). Cells whose two distances add up to more than this ratio of R are not wide
/// space, so that doorways and passages keep their full length and meet the rooms at their
/// mouths. (Near a room's inner corners, where the sum also grows, this adds a few cells to
/// the corner's sliver, which goes to the same room.)
const NECK_RATIO: f64 = 1.25;

/// Per framed cell, the core whose wide space it belongs to (`1..`), or 0 for narrow floor
/// and non-floor. Cores whose wide space is smaller than a room are dropped (their cells are
/// 0): the tiny core at the bend of a narrow passage, or in a closet just wide enough to hold
/// a disc, is no reason to cut the passage or to keep the closet.
pub(super) fn core_labels(
    plane: &Plane,
    clear_sq: &[u32],
    params: &RoomParams,
    dt: &mut DistanceTransform,
) -> Vec<u32> {
    let reach = disc_reach_cells(params, plane.resolution_m());
    let reach_sq = reach * reach;
    // Integer distances against a float bound: a hair of slack so that a distance equal to
    // the bound, up to rounding, counts as reaching it.
    let eps = 1e-9 * reach_sq.max(1.0);
    let centre: Vec<bool> = plane
        .free
        .iter()
        .zip(clear_sq)
        .map(|(&f, &d)| f && d as f64 >= reach_sq - eps)
        .collect();

    // Within reach of a centre (the discs sweep only floor, but a cell exactly at the reach
    // can be a wall's: hence the check of `free`), and not in a neck (see `NECK_RATIO`).
    let mut wide = vec![false; plane.len()];
    let w = plane.width;
    let neck = NECK_RATIO * reach;
    dt.run(
        plane.width,
        plane.height,
        (reach.ceil() as usize).saturating_add(1),
        |p| centre[p],
        |y, row| {
            for (x, &d) in row.iter().enumerate() {
                let p = y * w + x;
                wide[p] = centre[p]
                    || (plane.free[p]
                        && (d as f64) <= reach_sq + eps
                        && (d as f64).sqrt() + (clear_sq[p] as f64).sqrt() <= neck);
            }
        },
    );

    // Cores: 4-connected components of the centres, all seeded into one wavefront.
    let mut labels = vec![0u32; plane.len()];
    let mut queue = VecDeque::new();
    let mut next = 0u32;
    let mut stack = Vec::new();
    for start in 0..plane.len() {
        if !centre[start] || labels[start] != 0 {
            continue;
        }
        next = next.saturating_add(1);
        labels[start] = next;
        stack.push(start);
        while let Some(p) = stack.pop() {
            queue.push_back(p);
            for n in plane.neighbours4(p) {
                if centre[n] && labels[n] == 0 {
                    labels[n] = next;
                    stack.push(n);
                }
            }
        }
    }
    // The wavefront over the wide cells: first to arrive takes the cell.
    while let Some(p) = queue.pop_front() {
        let label = labels[p];
        for n in plane.neighbours4(p) {
            if wide[n] && labels[n] == 0 {
                labels[n] = label;
                queue.push_back(n);
            }
        }
    }

    let mut cells = vec![0usize; next as usize + 1];
    for &l in &labels {
        cells[l as usize] += 1;
    }
    let kept: Vec<bool> = cells
        .iter()
        .map(|&n| plane.area_m2(n) >= params.min_room_area_m2)
        .collect();
    for l in &mut labels {
        if !kept[*l as usize] {
            *l = 0;
        }
    }
    labels
}
