//! Turns a map's free pixels into wall segments for ray casting: the boundary between free and
//! solid pixels, traced into closed loops, collinear runs merged, pixel staircases simplified.

use super::pixels::PixelGrid;

/// Walls may deviate from the pixel boundary by this much (in pixels). SLAM maps have ragged
/// one-pixel edges; tracing them exactly gives ~35k segments on willow, this gives ~19k, and a
/// deviation under one pixel is below the map's own accuracy.
pub(crate) const SIMPLIFY_TOLERANCE_PX: f64 = 0.75;

const NONE: u32 = u32::MAX;

/// Directed boundary edges, free pixels on the left, at most two leaving each grid corner.
struct Edges {
    corners_x: usize,
    out: Vec<[u32; 2]>,
}

impl Edges {
    fn add(&mut self, from: [usize; 2], to: [usize; 2]) {
        let (f, t) = (self.id(from), self.id(to) as u32);
        let slot = &mut self.out[f];
        if slot[0] == NONE {
            slot[0] = t;
        } else {
            slot[1] = t;
        }
    }

    fn id(&self, c: [usize; 2]) -> usize {
        c[1] * self.corners_x + c[0]
    }

    fn xy(&self, id: u32) -> [i64; 2] {
        let id = id as usize;
        [(id % self.corners_x) as i64, (id / self.corners_x) as i64]
    }

    /// Removes and returns an edge leaving `from`, preferring a left turn after `dir_in`
    /// (which keeps diagonal free pixels in separate loops, matching 4-connectivity).
    fn take(&mut self, from: u32, dir_in: Option<[i64; 2]>) -> Option<u32> {
        let slot = self.out[from as usize];
        let pick = if slot[1] != NONE {
            let p = self.xy(from);
            let left = |to: u32| {
                let q = self.xy(to);
                dir_in.is_some_and(|d| d[0] * (q[1] - p[1]) - d[1] * (q[0] - p[0]) > 0)
            };
            usize::from(!left(slot[0]) && left(slot[1]))
        } else if slot[0] != NONE {
            0
        } else {
            return None;
        };
        let to = slot[pick];
        let s = &mut self.out[from as usize];
        if pick == 0 {
            s[0] = s[1];
        }
        s[1] = NONE;
        Some(to)
    }
}

fn boundary_edges(grid: &PixelGrid) -> Edges {
    let (w, h) = (grid.width, grid.height);
    let mut edges = Edges {
        corners_x: w + 1,
        out: vec![[NONE, NONE]; (w + 1) * (h + 1)],
    };
    let free = |x: usize, y: usize| !grid.is_solid(x as i64, y as i64);
    let free_or_out = |x: i64, y: i64| !grid.is_solid(x, y);
    for k in 0..=h {
        for x in 0..w {
            let below = free_or_out(x as i64, k as i64 - 1);
            let above = k < h && free(x, k);
            if above && !below {
                edges.add([x, k], [x + 1, k]);
            } else if below && !above {
                edges.add([x + 1, k], [x, k]);
            }
        }
    }
    for k in 0..=w {
        for y in 0..h {
            let left = free_or_out(k as i64 - 1, y as i64);
            let right = k < w && free(k, y);
            if left && !right {
                edges.add([k, y], [k, y + 1]);
            } else if right && !left {
                edges.add([k, y + 1], [k, y]);
            }
        }
    }
    edges
}

/// Closed loops of grid corners, keeping only corners where the direction changes.
fn trace_loops(mut edges: Edges) -> Vec<Vec<[i64; 2]>> {
    let mut loops = Vec::new();
    for start in 0..edges.out.len() as u32 {
        while edges.out[start as usize][0] != NONE {
            let mut corners = vec![edges.xy(start)];
            let mut cur = start;
            let mut dir: Option<[i64; 2]> = None;
            while let Some(next) = edges.take(cur, dir) {
                let (p, q) = (edges.xy(cur), edges.xy(next));
                let d = [q[0] - p[0], q[1] - p[1]];
                if dir == Some(d) {
                    corners.pop();
                }
                corners.push(q);
                dir = Some(d);
                cur = next;
                if cur == start {
                    break;
                }
            }
            // The loop closed on its first corner: drop the duplicate, and the first corner
            // too when it lies mid-run.
            corners.pop();
            if corners.len() >= 3 {
                let (a, b, c) = (corners[corners.len() - 1], corners[0], corners[1]);
                if (b[0] - a[0]) * (c[1] - b[1]) == (b[1] - a[1]) * (c[0] - b[0]) {
                    corners.remove(0);
                }
            }
            loops.push(corners);
        }
    }
    loops
}

fn line_distance(p: [i64; 2], a: [i64; 2], b: [i64; 2]) -> f64 {
    let (dx, dy) = ((b[0] - a[0]) as f64, (b[1] - a[1]) as f64);
    let (px, py) = ((p[0] - a[0]) as f64, (p[1] - a[1]) as f64);
    let len = dx.hypot(dy);
    if len == 0.0 {
        px.hypot(py)
    } else {
        (dx * py - dy * px).abs() / len
    }
}

/// Douglas-Peucker on `points[first..=last]`, iterative so long loops cannot overflow the stack.
fn simplify_open(points: &[[i64; 2]], tolerance: f64, keep: &mut [bool]) {
    let mut stack = vec![(0, points.len() - 1)];
    while let Some((first, last)) = stack.pop() {
        keep[first] = true;
        keep[last] = true;
        let far = (first + 1..last)
            .map(|i| (i, line_distance(points[i], points[first], points[last])))
            .max_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((i, d)) = far {
            if d > tolerance {
                stack.push((first, i));
                stack.push((i, last));
            }
        }
    }
}

fn simplify_loop(corners: &[[i64; 2]], tolerance: f64) -> Vec<[i64; 2]> {
    if corners.len() <= 4 || tolerance <= 0.0 {
        return corners.to_vec();
    }
    let d2 = |p: [i64; 2]| (p[0] - corners[0][0]).pow(2) + (p[1] - corners[0][1]).pow(2);
    let far = (0..corners.len())
        .max_by_key(|&i| d2(corners[i]))
        .unwrap_or(0);
    let mut closed = corners.to_vec();
    closed.push(corners[0]);
    let mut keep = vec![false; closed.len()];
    simplify_open(&closed[..=far], tolerance, &mut keep[..=far]);
    simplify_open(&closed[far..], tolerance, &mut keep[far..]);
    closed.pop();
    closed
        .into_iter()
        .zip(keep)
        .filter_map(|(p, k)| k.then_some(p))
        .collect()
}

/// Wall segments, in metres, around every free region of `grid`.
pub(crate) fn wall_segments(grid: &PixelGrid, tolerance_px: f64) -> Vec<[[f64; 2]; 2]> {
    let to_world = |c: [i64; 2]| {
        [
            grid.origin_m[0] + c[0] as f64 * grid.resolution_m,
            grid.origin_m[1] + c[1] as f64 * grid.resolution_m,
        ]
    };
    let mut segments = Vec::new();
    for corners in trace_loops(boundary_edges(grid)) {
        let loop_ = simplify_loop(&corners, tolerance_px);
        for i in 0..loop_.len() {
            let (a, b) = (loop_[i], loop_[(i + 1) % loop_.len()]);
            if a != b {
                segments.push([to_world(a), to_world(b)]);
            }
        }
    }
    segments
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(rows_top_first: &[&str]) -> PixelGrid {
        let height = rows_top_first.len();
        let width = rows_top_first[0].len();
        let mut solid = vec![true; width * height];
        for (r, row) in rows_top_first.iter().enumerate() {
            for (x, ch) in row.chars().enumerate() {
                solid[(height - 1 - r) * width + x] = ch == '#';
            }
        }
        PixelGrid {
            resolution_m: 0.5,
            origin_m: [-1.0, 0.0],
            width,
            height,
            solid,
        }
    }

    #[test]
    fn rectangle_room_is_four_segments() {
        let g = grid(&["#####", "#...#", "#...#", "#####"]);
        let segs = wall_segments(&g, 0.0);
        assert_eq!(segs.len(), 4);
        let total: f64 = segs
            .iter()
            .map(|s| (s[1][0] - s[0][0]).hypot(s[1][1] - s[0][1]))
            .sum();
        assert!((total - 5.0).abs() < 1e-12, "perimeter {total}");
    }

    #[test]
    fn free_at_image_edge_is_walled_and_diagonals_stay_apart() {
        let g = grid(&["..", ".."]);
        assert_eq!(wall_segments(&g, 0.0).len(), 4);
        // Two free pixels touching at a corner make two separate square loops.
        let g = grid(&[".#", "#."]);
        assert_eq!(trace_loops(boundary_edges(&g)).len(), 2);
        assert_eq!(wall_segments(&g, 0.0).len(), 8);
    }

    #[test]
    fn staircase_is_simplified() {
        let g = grid(&[
            "#......", "##.....", "###....", "####...", "#####..", "######.",
        ]);
        let exact = wall_segments(&g, 0.0).len();
        let simple = wall_segments(&g, SIMPLIFY_TOLERANCE_PX).len();
        assert!(simple < exact / 2, "{simple} vs {exact}");
    }
}
