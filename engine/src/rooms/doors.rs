//! Doors: the lines where two rooms meet.
//!
//! Once every floor cell has its room, each pair of 4-adjacent cells of two different rooms
//! is a cell edge on the line between them. Edges of the same pair of rooms whose cells touch
//! (8-adjacent) form one line, and each line is a door: one pair of rooms can have several.
//! A door's width is the smaller of two estimates: the extent of the line (its edges'
//! midpoints along their principal axis, plus one cell for the cells at the two ends), and
//! twice the largest clearance along it (a line across a doorway passes through its middle,
//! where the clearance is half the doorway's width). The second is the robust one: where the
//! line runs on along the walls beside a doorway (a sliver of floor next to a jamb that went
//! to the other room), it gets longer, but no clearer. The first bounds the second when the
//! line crosses wider floor than the doorway's. The centre is where the clearance is largest
//! (the mean of those edges' midpoints), for the same reason.

use super::plane::Plane;
use crate::map::distance::BEYOND;

/// A door between the rooms with (final) labels `rooms[0] < rooms[1]`.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct DoorLine {
    pub rooms: [u32; 2],
    pub center_m: [f64; 2],
    pub width_m: f64,
    /// Unit vector along the line (the principal axis of its edges' midpoints).
    pub along: [f64; 2],
}

#[derive(Debug, Clone, Copy)]
struct Edge {
    rooms: [u32; 2],
    cells: [usize; 2],
}

/// The meeting lines between the rooms of `labels` (0 = no room), at least `min_width_m`
/// wide, ordered by their pair of rooms and then by their first cell. `clear_sq`: squared
/// centre distances to the nearest non-floor cell (see `opening`).
pub(super) fn meeting_lines(
    plane: &Plane,
    labels: &[u32],
    clear_sq: &[u32],
    min_width_m: f64,
) -> Vec<DoorLine> {
    let mut edges = Vec::new();
    for (p, &a) in labels.iter().enumerate() {
        if a == 0 {
            continue;
        }
        // Labelled cells are floor, never on the frame: p + 1 and p + width exist.
        for q in [p + 1, p + plane.width] {
            let b = labels[q];
            if b != 0 && b != a {
                edges.push(Edge {
                    rooms: [a.min(b), a.max(b)],
                    cells: [p, q],
                });
            }
        }
    }
    // Stable, so within a pair the edges stay in cell order.
    edges.sort_by_key(|e| e.rooms);

    let mut doors = Vec::new();
    // Per cell: the group (pair of rooms) that last registered it, plus one, and the edge.
    let mut stamp = vec![0u32; plane.len()];
    let mut owner = vec![0usize; plane.len()];
    let mut parent: Vec<usize> = (0..edges.len()).collect();
    let mut group = 0u32;
    let mut start = 0;
    while start < edges.len() {
        let rooms = edges[start].rooms;
        let end = start + edges[start..].partition_point(|e| e.rooms == rooms);
        group = group.wrapping_add(1);
        for (i, edge) in edges.iter().enumerate().take(end).skip(start) {
            for c in edge.cells {
                for n in plane.neighbours8(c).into_iter().chain([c]) {
                    if stamp[n] == group {
                        union(&mut parent, i, owner[n]);
                    }
                }
            }
            for c in edge.cells {
                stamp[c] = group;
                owner[c] = i;
            }
        }
        // Lines in the order of their first edge.
        let mut lines: Vec<(usize, Vec<usize>)> = Vec::new();
        for i in start..end {
            let root = find(&mut parent, i);
            match lines.iter_mut().find(|(r, _)| *r == root) {
                Some((_, members)) => members.push(i),
                None => lines.push((root, vec![i])),
            }
        }
        for (_, members) in lines {
            let midpoints: Vec<[f64; 2]> = members
                .iter()
                .map(|&i| {
                    let [a, b] = edges[i].cells.map(|c| plane.center_m(c));
                    [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0]
                })
                .collect();
            let edge_clear: Vec<u32> = members
                .iter()
                .map(|&i| {
                    edges[i]
                        .cells
                        .map(|c| clear_sq[c])
                        .into_iter()
                        .max()
                        .unwrap_or(0)
                })
                .collect();
            let clearest = edge_clear.iter().copied().max().unwrap_or(0);
            let res = plane.resolution_m();
            let (_, extent_m, along) = centre_and_extent(&midpoints);
            let mut width_m = extent_m + res;
            if clearest != BEYOND {
                // Centre distance D of the middle cell of an n-cell gap: n = 2D or 2D - 1.
                width_m = width_m.min((2.0 * (clearest as f64).sqrt() - 0.5) * res);
            }
            let middle: Vec<[f64; 2]> = midpoints
                .iter()
                .zip(&edge_clear)
                .filter(|(_, &c)| c == clearest)
                .map(|(&m, _)| m)
                .collect();
            let (center_m, _, _) = centre_and_extent(&middle);
            if width_m >= min_width_m {
                doors.push(DoorLine {
                    rooms,
                    center_m,
                    width_m,
                    along,
                });
            }
        }
        start = end;
    }
    doors
}

fn find(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

fn union(parent: &mut [usize], a: usize, b: usize) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    // The smaller index as root keeps the result independent of the order of unions.
    let (lo, hi) = (ra.min(rb), ra.max(rb));
    parent[hi] = lo;
}

/// The mean of some points and their extent along their principal axis.
fn centre_and_extent(points: &[[f64; 2]]) -> ([f64; 2], f64, [f64; 2]) {
    let n = points.len().max(1) as f64;
    let cx = points.iter().map(|p| p[0]).sum::<f64>() / n;
    let cy = points.iter().map(|p| p[1]).sum::<f64>() / n;
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for p in points {
        let (dx, dy) = (p[0] - cx, p[1] - cy);
        sxx += dx * dx;
        syy += dy * dy;
        sxy += dx * dy;
    }
    // Direction of the largest eigenvalue of the 2 x 2 covariance.
    let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let (ux, uy) = (angle.cos(), angle.sin());
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in points {
        let t = (p[0] - cx) * ux + (p[1] - cy) * uy;
        lo = lo.min(t);
        hi = hi.max(t);
    }
    let extent = if hi >= lo { hi - lo } else { 0.0 };
    ([cx, cy], extent, [ux, uy])
}
