//! When a beam only grazes an occupied cell, and so says nothing against it.
//!
//! A cell is a 5 cm square, a wall's surface a line through it. A beam that passes through the
//! square without crossing that line ran along the free side of the surface: it is evidence
//! that the part of the square in front of the surface is free, which the map already says
//! for the neighbouring free cells, and none that the surface is gone. Counting it as a miss
//! erased walls seen at shallow angles (most beams along a corridor pass their walls' cells
//! that way, and a wall lying on a cell edge is passed by every beam beside it), and then
//! joined rooms through the gaps. So a beam lowers an occupied cell only if it crosses the
//! surface seen in it: the line through the cell's mean hit point along the wall that the
//! occupied neighbours' hit points trace. A cell with no occupied neighbour (a lone spurious
//! hit, a leg) has no direction: every beam through it counts, as before.
//!
//! This is the occupancy-grid form of what scan matchers do with a beam's incidence angle:
//! beams at grazing incidence carry no information about the surface they run along.

use nalgebra::Point2;

use crate::map::geometry::GridGeometry;

/// Whether the beam `from -> to` (metres) passes the occupied cell at `local` (column and row
/// in the layer, as `raycast::walk` gives them) without crossing the surface its hits and its
/// occupied neighbours' hits trace. `log_odds` and `hit_sums` are the grid's layers.
pub(crate) fn only_grazes(
    geometry: &GridGeometry,
    log_odds: &[f32],
    hit_sums: &[[f32; 3]],
    occupied_threshold: f32,
    local: [i64; 2],
    from: Point2<f64>,
    to: Point2<f64>,
) -> bool {
    let (w, h) = (geometry.width as i64, geometry.height as i64);
    let hit_point = |[x, y]: [i64; 2]| -> Option<Point2<f64>> {
        if x < 0 || y < 0 || x >= w || y >= h {
            return None;
        }
        let index = (y * w + x) as usize;
        let [sx, sy, weight] = *hit_sums.get(index)?;
        if weight <= 0.0 || *log_odds.get(index)? <= occupied_threshold {
            return None;
        }
        let centre = geometry.center_of([x + geometry.origin[0], y + geometry.origin[1]]);
        Some(Point2::new(
            centre.x + f64::from(sx / weight),
            centre.y + f64::from(sy / weight),
        ))
    };
    let Some(own) = hit_point(local) else {
        return false;
    };
    let mut points = [own; 9];
    let mut count = 1;
    for dy in -1..=1 {
        for dx in -1..=1 {
            if (dx, dy) == (0, 0) {
                continue;
            }
            if let Some(p) = hit_point([local[0] + dx, local[1] + dy]) {
                points[count] = p;
                count += 1;
            }
        }
    }
    if count < 2 {
        return false;
    }
    // The surface's direction: the principal axis of the hit points.
    let points = &points[..count];
    let n = count as f64;
    let (mx, my) = (
        points.iter().map(|p| p.x).sum::<f64>() / n,
        points.iter().map(|p| p.y).sum::<f64>() / n,
    );
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for p in points {
        let (dx, dy) = (p.x - mx, p.y - my);
        sxx += dx * dx;
        syy += dy * dy;
        sxy += dx * dy;
    }
    let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let normal = [-angle.sin(), angle.cos()];
    let dot = |v: [f64; 2]| normal[0] * v[0] + normal[1] * v[1];
    let along = dot([to.x - from.x, to.y - from.y]);
    if along.abs() < 1e-12 {
        return true;
    }
    // Where the beam crosses the surface's line; it must be inside the cell and on the beam.
    let t = dot([own.x - from.x, own.y - from.y]) / along;
    if !(0.0..=1.0).contains(&t) {
        return true;
    }
    let crossing = [from.x + t * (to.x - from.x), from.y + t * (to.y - from.y)];
    let res = geometry.resolution_m;
    let low = geometry.center_of([local[0] + geometry.origin[0], local[1] + geometry.origin[1]]);
    let inside = |v: f64, centre: f64| (v - centre).abs() <= res / 2.0 + 1e-9;
    !(inside(crossing[0], low.x) && inside(crossing[1], low.y))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 10 x 10 layer at 5 cm from the origin whose row 4 (y 0.20-0.25) holds a wall seen at
    /// y = 0.2001, occupied and with its hits.
    fn wall_row() -> (GridGeometry, Vec<f32>, Vec<[f32; 3]>) {
        let geometry = GridGeometry {
            resolution_m: 0.05,
            origin: [0, 0],
            width: 10,
            height: 10,
        };
        let mut log_odds = vec![-1.0; 100];
        let mut sums = vec![[0.0; 3]; 100];
        for x in 0..10 {
            log_odds[40 + x] = 2.0;
            // Hit 0.0249 m below the cell centre (y 0.225): at y = 0.2001.
            sums[40 + x] = [0.0, -0.0249, 1.0];
        }
        (geometry, log_odds, sums)
    }

    #[test]
    fn a_beam_along_the_surface_grazes_and_one_across_it_does_not() {
        let (g, lo, sums) = wall_row();
        let grazes = |from: [f64; 2], to: [f64; 2]| {
            only_grazes(
                &g,
                &lo,
                &sums,
                0.4,
                [5, 4],
                Point2::new(from[0], from[1]),
                Point2::new(to[0], to[1]),
            )
        };
        // Above the surface through the cell's upper part, at a shallow angle.
        assert!(grazes([0.0, 0.24], [0.49, 0.21]));
        // Through the surface, steeply or shallowly.
        assert!(!grazes([0.27, 0.45], [0.27, 0.0]));
        assert!(!grazes([0.0, 0.212], [0.49, 0.19]));
        // A lone occupied cell has no surface direction: not grazing.
        let mut lone = lo.clone();
        for x in [4, 6] {
            lone[40 + x] = -1.0;
        }
        assert!(!only_grazes(
            &g,
            &lone,
            &sums,
            0.4,
            [5, 4],
            Point2::new(0.0, 0.24),
            Point2::new(0.49, 0.21),
        ));
    }
}
