//! The floor the robot can reach: the true free cells its footprint can cover, driving from
//! the start. A room behind a gap narrower than the robot is floor, and the laser may even
//! see into it, but no mission can explore it; coverage of the reachable floor says how much
//! of what could be done was done (docs/result-json.md).
//!
//! The robot's centre may stand where the disc of its radius holds free floor only (the free
//! cells eroded by the radius); the centres connected to the start's are reachable, and the
//! floor is every free cell within the radius of one of them (dilated back).

use drivers::TruthGrid;

/// The reachable floor of `truth` for a robot of `radius_m` starting at `start` (metres): a
/// grid of the same layout whose free cells are the reachable ones. Empty when the start is
/// not a place the robot fits.
pub fn reachable_floor(truth: &TruthGrid, radius_m: f64, start: [f64; 2]) -> TruthGrid {
    let (w, h) = (truth.width, truth.height);
    let mut out = TruthGrid {
        free: vec![false; truth.free.len()],
        ..truth.clone()
    };
    if w == 0 || h == 0 {
        return out;
    }
    let disc = disc_offsets(radius_m, truth.resolution_m);
    let at = |x: i64, y: i64| -> Option<usize> {
        (x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h)
            .then(|| y as usize * w + x as usize)
    };
    let fits = |i: usize| {
        let (x, y) = ((i % w) as i64, (i / w) as i64);
        truth.free[i]
            && disc
                .iter()
                .all(|&(dx, dy)| at(x + dx, y + dy).is_some_and(|j| truth.free[j]))
    };
    let s = truth.cell_of(start);
    let Some(first) = at(s[0] - truth.origin_cell[0], s[1] - truth.origin_cell[1]) else {
        return out;
    };
    // The start itself may sit closer to a wall than the radius (worlds place it by hand):
    // begin from the nearest centre the robot fits at, within one radius.
    let Some(first) = std::iter::once((0, 0))
        .chain(disc.iter().copied())
        .filter_map(|(dx, dy)| at((first % w) as i64 + dx, (first / w) as i64 + dy))
        .find(|&i| fits(i))
    else {
        return out;
    };
    let mut centre = vec![false; truth.free.len()];
    let mut stack = vec![first];
    centre[first] = true;
    while let Some(i) = stack.pop() {
        let (x, y) = ((i % w) as i64, (i / w) as i64);
        for (dx, dy) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
            if let Some(j) = at(x + dx, y + dy) {
                if !centre[j] && fits(j) {
                    centre[j] = true;
                    stack.push(j);
                }
            }
        }
    }
    for i in (0..centre.len()).filter(|&i| centre[i]) {
        let (x, y) = ((i % w) as i64, (i / w) as i64);
        out.free[i] = true;
        for &(dx, dy) in &disc {
            if let Some(j) = at(x + dx, y + dy) {
                out.free[j] |= truth.free[j];
            }
        }
    }
    out
}

/// Cell offsets within `radius_m` of a cell's centre.
fn disc_offsets(radius_m: f64, resolution_m: f64) -> Vec<(i64, i64)> {
    let r = (radius_m / resolution_m).max(0.0);
    let reach = r.ceil() as i64;
    let mut out = Vec::new();
    for dy in -reach..=reach {
        for dx in -reach..=reach {
            if (dx * dx + dy * dy) as f64 <= r * r && (dx, dy) != (0, 0) {
                out.push((dx, dy));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two 2 m x 2 m rooms at 10 cm joined by a gap of `gap` cells in a one-cell wall.
    fn two_rooms(gap: usize) -> TruthGrid {
        let (w, h) = (41, 20);
        let mut free = vec![true; w * h];
        for y in 0..h {
            if !(10 - gap / 2..10 - gap / 2 + gap).contains(&y) {
                free[y * w + 20] = false;
            }
        }
        TruthGrid {
            resolution_m: 0.1,
            origin_cell: [0, 0],
            width: w,
            height: h,
            free,
        }
    }

    #[test]
    fn a_room_behind_a_gap_narrower_than_the_robot_is_not_reachable() {
        // Past the wall by more than the footprint can poke its edge into the gap.
        let beyond_the_wall = |g: &TruthGrid| {
            (0..g.free.len())
                .filter(|&i| g.free[i] && i % g.width > 21)
                .count()
        };
        let narrow = two_rooms(3);
        let r = reachable_floor(&narrow, 0.2, [0.5, 1.0]);
        // The first room, but for the corners a round footprint cannot cover.
        assert!((360..=403).contains(&r.free_count()), "{}", r.free_count());
        assert_eq!(beyond_the_wall(&r), 0);
        let wide = two_rooms(8);
        let r = reachable_floor(&wide, 0.2, [0.5, 1.0]);
        assert!(beyond_the_wall(&r) >= 340, "{}", beyond_the_wall(&r));
        // A start outside the floor reaches nothing.
        assert_eq!(reachable_floor(&wide, 0.2, [-5.0, 1.0]).free_count(), 0);
    }
}
