//! The operator's zones: polygons in the map frame that bound the exploration (a boundary:
//! frontiers and unseen floor outside it are no goals, coverage counts inside it) or keep the
//! robot out (a keep-out: lethal in the costmap, grown by the robot's footprint like a wall).
//! Validated here, rasterised onto a grid's cells by scanlines (a row's span per pair of edge
//! crossings), so a decision pays one pass over the cells, not one polygon test per cell.

use nalgebra::Point2;

use crate::map::geometry::GridGeometry;

/// At most this many zones at once: an operator's hand-drawn set, not a map layer.
pub const MAX_ZONES: usize = 64;
/// Vertices of one polygon.
pub const MIN_VERTICES: usize = 3;
pub const MAX_VERTICES: usize = 256;
/// Every coordinate lies within this of the map's origin (metres): a building, not a country.
pub const MAX_EXTENT_M: f64 = 10_000.0;
/// A polygon of less area than this (square metres) is a slip of the mouse.
pub const MIN_AREA_M2: f64 = 0.01;

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ZoneKind {
    /// The robot's footprint never enters it.
    KeepOut,
    /// Exploration stays inside it (at most one).
    Boundary,
}

/// One zone: an id the operator names it by, its kind, and its polygon (map frame, metres).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Zone {
    pub id: u32,
    pub kind: ZoneKind,
    pub vertices_in_map: Vec<[f64; 2]>,
}

/// Why a set of zones was refused, naming the zone (its index in the list), the field and
/// the value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ZoneError {
    #[error("{count} zones: at most {MAX_ZONES}")]
    TooMany { count: usize },
    #[error("zones[{zone}].polygon: {count} vertices, need {MIN_VERTICES} to {MAX_VERTICES}")]
    VertexCount { zone: usize, count: usize },
    #[error(
        "zones[{zone}].polygon[{vertex}]: ({x}, {y}) is not a finite coordinate within \
         {MAX_EXTENT_M} m of the origin"
    )]
    BadVertex {
        zone: usize,
        vertex: usize,
        x: f64,
        y: f64,
    },
    #[error(
        "zones[{zone}].polygon: area {area_m2:.4} m² is degenerate (at least {MIN_AREA_M2} m²)"
    )]
    Degenerate { zone: usize, area_m2: f64 },
    #[error("zones[{zone}].kind: a second boundary (zone {first} is one); at most one")]
    SecondBoundary { zone: usize, first: usize },
    #[error("zones[{zone}].id: {id} is used twice")]
    DuplicateId { zone: usize, id: u32 },
}

impl Zone {
    /// The polygon's signed area (shoelace), square metres.
    pub fn area_m2(&self) -> f64 {
        let v = &self.vertices_in_map;
        let n = v.len();
        (0..n)
            .map(|i| {
                let (a, b) = (v[i], v[(i + 1) % n]);
                a[0] * b[1] - b[0] * a[1]
            })
            .sum::<f64>()
            * 0.5
    }

    /// Whether `p` lies inside the polygon (even-odd rule).
    pub fn contains(&self, p: Point2<f64>) -> bool {
        let v = &self.vertices_in_map;
        let n = v.len();
        let mut inside = false;
        for i in 0..n {
            let (a, b) = (v[i], v[(i + 1) % n]);
            if (a[1] > p.y) != (b[1] > p.y) {
                let x = a[0] + (p.y - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
                if p.x < x {
                    inside = !inside;
                }
            }
        }
        inside
    }

    /// Distance from `p` to the polygon's outline, metres.
    pub fn distance_to_edge_m(&self, p: Point2<f64>) -> f64 {
        let v = &self.vertices_in_map;
        let n = v.len();
        (0..n)
            .map(|i| segment_distance(p, v[i], v[(i + 1) % n]))
            .fold(f64::INFINITY, f64::min)
    }

    /// Whether `p` lies inside the polygon grown by `margin_m`.
    pub fn contains_grown(&self, p: Point2<f64>, margin_m: f64) -> bool {
        self.contains(p) || self.distance_to_edge_m(p) <= margin_m
    }

    /// Marks in `mask` (dense over `g`) the cells whose centres lie inside the polygon grown
    /// by `margin_m` (0: the polygon itself).
    pub fn rasterise_into(&self, g: &GridGeometry, margin_m: f64, mask: &mut [bool]) {
        if g.is_empty() || mask.len() != g.len() {
            return;
        }
        let res = g.resolution_m;
        let v = &self.vertices_in_map;
        let n = v.len();
        let mut crossings: Vec<f64> = Vec::with_capacity(n);
        for y in 0..g.height {
            let cy = (g.origin[1] as f64 + y as f64 + 0.5) * res;
            crossings.clear();
            for i in 0..n {
                let (a, b) = (v[i], v[(i + 1) % n]);
                if (a[1] > cy) != (b[1] > cy) {
                    crossings.push(a[0] + (cy - a[1]) / (b[1] - a[1]) * (b[0] - a[0]));
                }
            }
            crossings.sort_by(f64::total_cmp);
            for pair in crossings.chunks_exact(2) {
                // Cells whose centre x lies in [pair[0], pair[1]).
                let x0 = ((pair[0] / res - 0.5).ceil() as i64 - g.origin[0]).max(0);
                let x1 = ((pair[1] / res - 0.5).ceil() as i64 - g.origin[0]).min(g.width as i64);
                for x in x0..x1 {
                    mask[y * g.width + x as usize] = true;
                }
            }
        }
        if margin_m > 0.0 {
            // The band along each edge: the cells of the edge's box grown by the margin.
            for i in 0..n {
                let (a, b) = (v[i], v[(i + 1) % n]);
                let lo = g.cell_of(Point2::new(
                    a[0].min(b[0]) - margin_m,
                    a[1].min(b[1]) - margin_m,
                ));
                let hi = g.cell_of(Point2::new(
                    a[0].max(b[0]) + margin_m,
                    a[1].max(b[1]) + margin_m,
                ));
                let ys = lo[1].max(g.origin[1])..=hi[1].min(g.origin[1] + g.height as i64 - 1);
                for cy in ys {
                    // Only the x-range the band covers on this row, not the edge's whole box:
                    // a long diagonal edge's box is the whole map.
                    let Some((x0, x1)) = band_on_row(a, b, (cy as f64 + 0.5) * res, margin_m)
                    else {
                        continue;
                    };
                    let x_lo = ((x0 / res).floor() as i64).max(g.origin[0]);
                    let x_hi = ((x1 / res).floor() as i64).min(g.origin[0] + g.width as i64 - 1);
                    for cx in x_lo..=x_hi {
                        if segment_distance(g.center_of([cx, cy]), a, b) <= margin_m {
                            if let Some(k) = g.index([cx, cy]) {
                                mask[k] = true;
                            }
                        }
                    }
                }
            }
        }
    }
}

/// The x-range (metres) of the points within `margin_m` of segment `a`-`b` on the line
/// y = `y`: the segment's part whose y lies within the margin of the line, widened by it.
fn band_on_row(a: [f64; 2], b: [f64; 2], y: f64, margin_m: f64) -> Option<(f64, f64)> {
    let dy = b[1] - a[1];
    let (t0, t1) = if dy.abs() < 1e-12 {
        if (a[1] - y).abs() > margin_m {
            return None;
        }
        (0.0, 1.0)
    } else {
        let ta = (y - margin_m - a[1]) / dy;
        let tb = (y + margin_m - a[1]) / dy;
        let (lo, hi) = (ta.min(tb).max(0.0), ta.max(tb).min(1.0));
        if lo > hi {
            return None;
        }
        (lo, hi)
    };
    let xa = a[0] + t0 * (b[0] - a[0]);
    let xb = a[0] + t1 * (b[0] - a[0]);
    Some((xa.min(xb) - margin_m, xa.max(xb) + margin_m))
}

fn segment_distance(p: Point2<f64>, a: [f64; 2], b: [f64; 2]) -> f64 {
    let (ax, ay, bx, by) = (a[0], a[1], b[0], b[1]);
    let (dx, dy) = (bx - ax, by - ay);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p.x - ax) * dx + (p.y - ay) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (qx, qy) = (ax + t * dx, ay + t * dy);
    ((p.x - qx).powi(2) + (p.y - qy).powi(2)).sqrt()
}

/// Checks a set of zones: count, vertices, coordinates, area, one boundary, distinct ids.
pub fn validate(zones: &[Zone]) -> Result<(), ZoneError> {
    if zones.len() > MAX_ZONES {
        return Err(ZoneError::TooMany { count: zones.len() });
    }
    let mut boundary: Option<usize> = None;
    for (zone, z) in zones.iter().enumerate() {
        let count = z.vertices_in_map.len();
        if !(MIN_VERTICES..=MAX_VERTICES).contains(&count) {
            return Err(ZoneError::VertexCount { zone, count });
        }
        for (vertex, v) in z.vertices_in_map.iter().enumerate() {
            let ok = v.iter().all(|c| c.is_finite() && c.abs() <= MAX_EXTENT_M);
            if !ok {
                return Err(ZoneError::BadVertex {
                    zone,
                    vertex,
                    x: v[0],
                    y: v[1],
                });
            }
        }
        let area_m2 = z.area_m2().abs();
        if area_m2 < MIN_AREA_M2 {
            return Err(ZoneError::Degenerate { zone, area_m2 });
        }
        if z.kind == ZoneKind::Boundary {
            if let Some(first) = boundary {
                return Err(ZoneError::SecondBoundary { zone, first });
            }
            boundary = Some(zone);
        }
        if let Some(k) = zones[..zone].iter().position(|o| o.id == z.id) {
            let _ = k;
            return Err(ZoneError::DuplicateId { zone, id: z.id });
        }
    }
    Ok(())
}

/// The zones rasterised onto one grid geometry: what the costmap blocks and what the
/// decision counts. Rebuilt when the zones or the geometry change.
#[derive(Debug, Clone, Default)]
pub struct ZoneCells {
    pub geometry: GridGeometry,
    /// Cells whose centre lies in a keep-out grown by the margin (the costmap's lethal cells).
    pub keep_out: Vec<bool>,
    /// Cells whose centre lies inside the boundary; empty when there is none.
    pub inside_boundary: Vec<bool>,
    /// Cells exploration may count (goals, coverage): inside the boundary and outside every
    /// keep-out (whose floor the robot can not reach); empty without zones.
    pub explorable: Vec<bool>,
    /// The zones' version these cells were built from.
    pub version: u64,
}

impl ZoneCells {
    pub fn build(zones: &[Zone], g: &GridGeometry, margin_m: f64, version: u64) -> Self {
        let mut keep_out = vec![false; g.len()];
        let mut inside_boundary = Vec::new();
        for z in zones {
            match z.kind {
                ZoneKind::KeepOut => z.rasterise_into(g, margin_m, &mut keep_out),
                ZoneKind::Boundary => {
                    inside_boundary = vec![false; g.len()];
                    z.rasterise_into(g, 0.0, &mut inside_boundary);
                }
            }
        }
        let explorable = if zones.is_empty() {
            Vec::new()
        } else {
            (0..g.len())
                .map(|i| !keep_out[i] && inside_boundary.get(i).copied().unwrap_or(true))
                .collect()
        };
        Self {
            geometry: *g,
            keep_out,
            inside_boundary,
            explorable,
            version,
        }
    }

    /// Whether any keep-out cell is set.
    pub fn any_keep_out(&self) -> bool {
        self.keep_out.iter().any(|&b| b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(id: u32, kind: ZoneKind, x0: f64, y0: f64, side: f64) -> Zone {
        Zone {
            id,
            kind,
            vertices_in_map: vec![
                [x0, y0],
                [x0 + side, y0],
                [x0 + side, y0 + side],
                [x0, y0 + side],
            ],
        }
    }

    #[test]
    fn validation_names_the_zone_and_field() {
        let ok = square(1, ZoneKind::KeepOut, 0.0, 0.0, 1.0);
        assert_eq!(validate(std::slice::from_ref(&ok)), Ok(()));
        let mut two = ok.clone();
        two.vertices_in_map.truncate(2);
        assert_eq!(
            validate(&[two]),
            Err(ZoneError::VertexCount { zone: 0, count: 2 })
        );
        let mut nan = ok.clone();
        nan.vertices_in_map[2] = [f64::NAN, 1.0];
        let err = validate(&[ok.clone(), Zone { id: 2, ..nan }]).unwrap_err();
        assert!(err.to_string().contains("zones[1].polygon[2]"), "{err}");
        let flat = Zone {
            id: 3,
            kind: ZoneKind::KeepOut,
            vertices_in_map: vec![[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]],
        };
        assert!(matches!(
            validate(&[flat]),
            Err(ZoneError::Degenerate { zone: 0, .. })
        ));
        let far = square(4, ZoneKind::KeepOut, 1e6, 0.0, 1.0);
        assert!(matches!(validate(&[far]), Err(ZoneError::BadVertex { .. })));
        let b1 = square(5, ZoneKind::Boundary, 0.0, 0.0, 5.0);
        let b2 = square(6, ZoneKind::Boundary, 0.0, 0.0, 6.0);
        assert_eq!(
            validate(&[b1, b2]),
            Err(ZoneError::SecondBoundary { zone: 1, first: 0 })
        );
        assert_eq!(
            validate(&[ok.clone(), ok.clone()]),
            Err(ZoneError::DuplicateId { zone: 1, id: 1 })
        );
        let many: Vec<Zone> = (0..65)
            .map(|i| square(i, ZoneKind::KeepOut, 0.0, 0.0, 1.0))
            .collect();
        assert_eq!(validate(&many), Err(ZoneError::TooMany { count: 65 }));
    }

    #[test]
    fn rasterising_a_square_marks_the_cells_whose_centres_are_inside() {
        let g = GridGeometry {
            resolution_m: 0.1,
            origin: [-10, -10],
            width: 40,
            height: 40,
        };
        let z = square(1, ZoneKind::KeepOut, 0.0, 0.0, 1.0);
        let mut mask = vec![false; g.len()];
        z.rasterise_into(&g, 0.0, &mut mask);
        assert_eq!(mask.iter().filter(|&&b| b).count(), 100);
        for (i, &m) in mask.iter().enumerate() {
            assert_eq!(m, z.contains(g.center_of(g.cell_at(i))), "cell {i}");
        }
        let mut grown = vec![false; g.len()];
        z.rasterise_into(&g, 0.25, &mut grown);
        for (i, &m) in grown.iter().enumerate() {
            let c = g.center_of(g.cell_at(i));
            assert_eq!(m, z.contains_grown(c, 0.25), "cell {i}");
        }
        assert!(grown.iter().filter(|&&b| b).count() > 150);
    }

    #[test]
    fn a_concave_polygon_and_one_off_the_grid() {
        let g = GridGeometry {
            resolution_m: 0.1,
            origin: [0, 0],
            width: 30,
            height: 30,
        };
        // An L.
        let l = Zone {
            id: 1,
            kind: ZoneKind::Boundary,
            vertices_in_map: vec![
                [0.0, 0.0],
                [2.0, 0.0],
                [2.0, 1.0],
                [1.0, 1.0],
                [1.0, 2.0],
                [0.0, 2.0],
            ],
        };
        let mut mask = vec![false; g.len()];
        l.rasterise_into(&g, 0.0, &mut mask);
        assert_eq!(mask.iter().filter(|&&b| b).count(), 300);
        assert!(!mask[g.index([15, 15]).unwrap()]);
        let off = square(2, ZoneKind::KeepOut, 100.0, 100.0, 1.0);
        let mut none = vec![false; g.len()];
        off.rasterise_into(&g, 0.3, &mut none);
        assert!(none.iter().all(|&b| !b));
    }
}

#[cfg(test)]
mod band_tests {
    use super::*;

    /// A long diagonal polygon on a large grid: the band is found row by row (a box per edge
    /// would be the whole map), the same cells as the point test.
    #[test]
    fn a_long_diagonal_zone_rasterises_like_the_point_test() {
        let g = GridGeometry {
            resolution_m: 0.1,
            origin: [0, 0],
            width: 300,
            height: 300,
        };
        let z = Zone {
            id: 1,
            kind: ZoneKind::KeepOut,
            vertices_in_map: vec![[0.5, 0.2], [29.5, 28.7], [28.9, 29.6], [0.1, 1.3]],
        };
        let mut mask = vec![false; g.len()];
        z.rasterise_into(&g, 0.35, &mut mask);
        for (i, &m) in mask.iter().enumerate() {
            assert_eq!(
                m,
                z.contains_grown(g.center_of(g.cell_at(i)), 0.35),
                "cell {i}"
            );
        }
    }
}
