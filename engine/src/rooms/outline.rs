//! Room outlines: the outer boundary of a room's cells, traced along cell edges and
//! simplified with Douglas-Peucker.
//!
//! The trace walks the corners of the cell lattice with the room on its left, so the outline
//! runs counter-clockwise. It starts at the lower left corner of the room's first cell (lowest
//! row, then lowest column), whose lower edge is on the outer boundary. At each corner it
//! takes the first of left turn, straight on and right turn whose edge has the room on its
//! left and not on its right. Trying the left turn first keeps two cells that touch only at a
//! corner apart, as 4-connectivity has it, so the walk never crosses a diagonal contact.

use super::plane::Plane;

/// Direction vectors: east, north, west, south (a left turn is the next one).
const DIRS: [(i64, i64); 4] = [(1, 0), (0, 1), (-1, 0), (0, -1)];

/// The outline in metres (counter-clockwise, the first corner not repeated) of the room
/// `label` of `labels`, whose first cell is `first` and which has `cells` cells.
pub(super) fn outline(
    plane: &Plane,
    labels: &[u32],
    label: u32,
    first: usize,
    cells: usize,
    tolerance_m: f64,
) -> Vec<[f64; 2]> {
    let (w, h) = (plane.width as i64, plane.height as i64);
    let inside = |x: i64, y: i64| {
        x >= 0 && y >= 0 && x < w && y < h && labels[(y * w + x) as usize] == label
    };
    // The cells on the left and on the right of the edge from corner (x, y) in direction d.
    let flanks = |x: i64, y: i64, d: usize| -> ((i64, i64), (i64, i64)) {
        match d {
            0 => ((x, y), (x, y - 1)),
            1 => ((x - 1, y), (x, y)),
            2 => ((x - 1, y - 1), (x - 1, y)),
            _ => ((x, y - 1), (x - 1, y - 1)),
        }
    };
    let start = ((first % plane.width) as i64, (first / plane.width) as i64);
    let mut corners = vec![plane.corner_m(start.0, start.1)];
    let (mut x, mut y, mut d) = (start.0, start.1, 0usize);
    // A boundary has at most four edges per cell; the bound only guards against a bug.
    for _ in 0..4 * cells + 4 {
        x += DIRS[d].0;
        y += DIRS[d].1;
        let next = [(d + 1) % 4, d, (d + 3) % 4].into_iter().find(|&nd| {
            let (l, r) = flanks(x, y, nd);
            inside(l.0, l.1) && !inside(r.0, r.1)
        });
        let Some(nd) = next else {
            break;
        };
        if (x, y) == start && nd == 0 {
            break;
        }
        if nd != d {
            corners.push(plane.corner_m(x, y));
        }
        d = nd;
    }
    simplify_ring(&corners, tolerance_m)
}

/// Douglas-Peucker on a closed ring: split at the first point and the point farthest from it,
/// simplify the two chains, join them.
fn simplify_ring(ring: &[[f64; 2]], tolerance_m: f64) -> Vec<[f64; 2]> {
    if ring.len() <= 3 {
        return ring.to_vec();
    }
    let far = (1..ring.len())
        .max_by(|&a, &b| dist2(ring[0], ring[a]).total_cmp(&dist2(ring[0], ring[b])))
        .unwrap_or(1);
    // The ring with its first point repeated at the end, so both chains are slices.
    let mut closed = ring.to_vec();
    closed.push(ring[0]);
    let mut keep = vec![false; closed.len()];
    keep[0] = true;
    keep[far] = true;
    let mut stack = vec![(0, far), (far, closed.len() - 1)];
    while let Some((a, b)) = stack.pop() {
        if b <= a + 1 {
            continue;
        }
        let (mut worst, mut worst_d) = (a, -1.0);
        for (i, &p) in closed.iter().enumerate().take(b).skip(a + 1) {
            let dd = segment_distance(p, closed[a], closed[b]);
            if dd > worst_d {
                (worst, worst_d) = (i, dd);
            }
        }
        if worst_d > tolerance_m {
            keep[worst] = true;
            stack.push((a, worst));
            stack.push((worst, b));
        }
    }
    let out: Vec<[f64; 2]> = closed[..ring.len()]
        .iter()
        .zip(&keep)
        .filter(|(_, &k)| k)
        .map(|(&p, _)| p)
        .collect();
    // Two points are not an outline: a sliver of a room keeps its corners.
    if out.len() < 3 {
        ring.to_vec()
    } else {
        out
    }
}

fn dist2(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)
}

/// Distance from `p` to the segment `[a, b]`.
fn segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    dist2(p, [a[0] + t * dx, a[1] + t * dy]).sqrt()
}
