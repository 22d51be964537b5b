//! Small exact 2D helpers in f64, shared by validation, rasterisation and the simulator.

/// Distance from `p` to the closed segment `a`-`b`.
pub(crate) fn point_segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p[0] - (a[0] + t * dx)).hypot(p[1] - (a[1] + t * dy))
}

/// Distance from `p` to the nearest of `segments`; infinite when there are none.
pub(crate) fn distance_to_segments(p: [f64; 2], segments: &[[[f64; 2]; 2]]) -> f64 {
    segments
        .iter()
        .map(|s| point_segment_distance(p, s[0], s[1]))
        .fold(f64::INFINITY, f64::min)
}

fn orientation(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// Whether the closed segments `p`-`q` and `a`-`b` share a point (touching counts).
pub(crate) fn segments_intersect(p: [f64; 2], q: [f64; 2], a: [f64; 2], b: [f64; 2]) -> bool {
    let d1 = orientation(a, b, p);
    let d2 = orientation(a, b, q);
    let d3 = orientation(p, q, a);
    let d4 = orientation(p, q, b);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    let on = |u: [f64; 2], v: [f64; 2], w: [f64; 2], d: f64| {
        d == 0.0
            && w[0] >= u[0].min(v[0])
            && w[0] <= u[0].max(v[0])
            && w[1] >= u[1].min(v[1])
            && w[1] <= u[1].max(v[1])
    };
    on(a, b, p, d1) || on(a, b, q, d2) || on(p, q, a, d3) || on(p, q, b, d4)
}

/// Even-odd point-in-polygon test; points exactly on an edge may go either way.
pub(crate) fn point_in_polygon(p: [f64; 2], polygon: &[[f64; 2]]) -> bool {
    let mut inside = false;
    let n = polygon.len();
    for i in 0..n {
        let a = polygon[i];
        let b = polygon[(i + 1) % n];
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
            if p[0] < x {
                inside = !inside;
            }
        }
    }
    inside
}

/// Distance along the ray `origin + t * dir` (`dir` unit length) to the circle, if hit at t >= 0.
pub(crate) fn ray_circle(
    origin: [f64; 2],
    dir: [f64; 2],
    center: [f64; 2],
    radius: f64,
) -> Option<f64> {
    let (ox, oy) = (origin[0] - center[0], origin[1] - center[1]);
    let b = ox * dir[0] + oy * dir[1];
    let c = ox * ox + oy * oy - radius * radius;
    if c <= 0.0 {
        return Some(0.0);
    }
    if b > 0.0 {
        return None;
    }
    let disc = b * b - c;
    (disc >= 0.0).then(|| -b - disc.sqrt())
}

/// Distance along the ray `origin + t * dir` to the closed segment `a`-`b`, if hit at t >= 0.
/// A segment lying along the ray counts from its nearest point.
pub(crate) fn ray_segment(
    origin: [f64; 2],
    dir: [f64; 2],
    a: [f64; 2],
    b: [f64; 2],
) -> Option<f64> {
    let e = [b[0] - a[0], b[1] - a[1]];
    let w = [a[0] - origin[0], a[1] - origin[1]];
    let denom = dir[0] * e[1] - dir[1] * e[0];
    if denom == 0.0 {
        // Parallel: a hit only if collinear, at the nearer endpoint ahead.
        if w[0] * dir[1] - w[1] * dir[0] != 0.0 {
            return None;
        }
        let ta = w[0] * dir[0] + w[1] * dir[1];
        let tb = ta + e[0] * dir[0] + e[1] * dir[1];
        let (lo, hi) = (ta.min(tb), ta.max(tb));
        return (hi >= 0.0).then(|| lo.max(0.0));
    }
    let t = (w[0] * e[1] - w[1] * e[0]) / denom;
    let u = (w[0] * dir[1] - w[1] * dir[0]) / denom;
    (t >= 0.0 && (0.0..=1.0).contains(&u)).then_some(t)
}

/// Distance between the closed segments `p`-`q` and `a`-`b` (0 when they touch or cross).
pub(crate) fn segment_segment_distance(p: [f64; 2], q: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    if segments_intersect(p, q, a, b) {
        return 0.0;
    }
    point_segment_distance(p, a, b)
        .min(point_segment_distance(q, a, b))
        .min(point_segment_distance(a, p, q))
        .min(point_segment_distance(b, p, q))
}

/// Distance along the ray `origin + t * dir` (`dir` unit length) to a wall of thickness
/// `2 * half_m` centred on the segment `a`-`b` (a capsule: the points within `half_m` of it),
/// if hit at t >= 0. With `half_m` = 0 this is [`ray_segment`].
pub(crate) fn ray_capsule(
    origin: [f64; 2],
    dir: [f64; 2],
    a: [f64; 2],
    b: [f64; 2],
    half_m: f64,
) -> Option<f64> {
    if half_m <= 0.0 {
        return ray_segment(origin, dir, a, b);
    }
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len = dx.hypot(dy);
    let mut best: Option<f64> = None;
    let mut keep = |t: Option<f64>| {
        if let Some(t) = t {
            best = Some(best.map_or(t, |b: f64| b.min(t)));
        }
    };
    if len > 0.0 {
        // The two faces: the centre line shifted by half the thickness either way.
        let (nx, ny) = (-dy / len * half_m, dx / len * half_m);
        for s in [1.0, -1.0] {
            let (ox, oy) = (s * nx, s * ny);
            keep(ray_segment(
                origin,
                dir,
                [a[0] + ox, a[1] + oy],
                [b[0] + ox, b[1] + oy],
            ));
        }
    }
    // The round ends (and joints, where the next segment's end covers the same circle).
    keep(ray_circle(origin, dir, a, half_m));
    keep(ray_circle(origin, dir, b, half_m));
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_distance_and_intersection() {
        assert!((point_segment_distance([0.0, 1.0], [-1.0, 0.0], [1.0, 0.0]) - 1.0).abs() < 1e-12);
        assert!((point_segment_distance([3.0, 4.0], [0.0, 0.0], [0.0, 0.0]) - 5.0).abs() < 1e-12);
        assert!(segments_intersect(
            [0.0, -1.0],
            [0.0, 1.0],
            [-1.0, 0.0],
            [1.0, 0.0]
        ));
        assert!(segments_intersect(
            [0.0, 0.0],
            [0.0, 1.0],
            [-1.0, 0.0],
            [1.0, 0.0]
        ));
        assert!(!segments_intersect(
            [0.0, 0.1],
            [0.0, 1.0],
            [-1.0, 0.0],
            [1.0, 0.0]
        ));
        assert!(segments_intersect(
            [0.0, 0.0],
            [2.0, 0.0],
            [1.0, 0.0],
            [3.0, 0.0]
        ));
    }

    #[test]
    fn polygon_and_circle() {
        let square = [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]];
        assert!(point_in_polygon([1.0, 1.0], &square));
        assert!(!point_in_polygon([3.0, 1.0], &square));
        let t = ray_circle([0.0, 0.0], [1.0, 0.0], [5.0, 0.0], 1.0);
        assert!(t.is_some_and(|t| (t - 4.0).abs() < 1e-12));
        assert_eq!(ray_circle([0.0, 0.0], [-1.0, 0.0], [5.0, 0.0], 1.0), None);
        assert_eq!(ray_circle([0.0, 0.0], [0.0, 1.0], [5.0, 0.0], 1.0), None);
        let t = ray_segment([0.0, 0.0], [1.0, 0.0], [3.0, -1.0], [3.0, 1.0]);
        assert!(t.is_some_and(|t| (t - 3.0).abs() < 1e-12));
        assert_eq!(
            ray_segment([0.0, 0.0], [-1.0, 0.0], [3.0, -1.0], [3.0, 1.0]),
            None
        );
        assert_eq!(
            ray_segment([0.0, 0.0], [1.0, 0.0], [3.0, 0.5], [3.0, 1.0]),
            None
        );
        assert_eq!(
            ray_segment([0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [5.0, 0.0]),
            Some(2.0)
        );
    }

    #[test]
    fn thick_walls_are_hit_on_their_near_face_and_round_ends() {
        // A wall 0.2 m thick along x = 3, y in [-1, 1].
        let t = ray_capsule([0.0, 0.0], [1.0, 0.0], [3.0, -1.0], [3.0, 1.0], 0.1);
        assert!(t.is_some_and(|t| (t - 2.9).abs() < 1e-12), "{t:?}");
        // Along its face, just outside: no hit; just inside: the round end at (3, -1).
        assert_eq!(
            ray_capsule([3.11, -5.0], [0.0, 1.0], [3.0, -1.0], [3.0, 1.0], 0.1),
            None
        );
        let t = ray_capsule([3.0, -5.0], [0.0, 1.0], [3.0, -1.0], [3.0, 1.0], 0.1);
        assert!(t.is_some_and(|t| (t - 3.9).abs() < 1e-12), "{t:?}");
        // Zero thickness is the bare segment.
        assert_eq!(
            ray_capsule([0.0, 0.0], [1.0, 0.0], [3.0, -1.0], [3.0, 1.0], 0.0),
            ray_segment([0.0, 0.0], [1.0, 0.0], [3.0, -1.0], [3.0, 1.0])
        );
        assert!(
            (segment_segment_distance([0.0, 0.0], [1.0, 0.0], [2.0, -1.0], [2.0, 1.0]) - 1.0).abs()
                < 1e-12
        );
        assert_eq!(
            segment_segment_distance([0.0, 0.0], [3.0, 0.0], [2.0, -1.0], [2.0, 1.0]),
            0.0
        );
    }
}
