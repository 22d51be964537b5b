//! Areas where goals failed: no candidate is placed there and their cells add no gain, so the
//! robot does not keep returning to a frontier it cannot reach.

use nalgebra::Point2;
use serde::Serialize;

use crate::map::geometry::GridGeometry;

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BlacklistedArea {
    pub x: f64,
    pub y: f64,
    pub radius_m: f64,
}

#[derive(Debug, Clone, Default)]
pub struct Blacklist {
    areas: Vec<BlacklistedArea>,
}

impl Blacklist {
    pub fn add(&mut self, center: Point2<f64>, radius_m: f64) {
        self.areas.push(BlacklistedArea {
            x: center.x,
            y: center.y,
            radius_m,
        });
    }

    /// Moves every area's centre by `f` (the map moved under it).
    pub fn move_areas(&mut self, f: impl Fn(&Point2<f64>) -> Point2<f64>) {
        for a in &mut self.areas {
            let moved = f(&Point2::new(a.x, a.y));
            (a.x, a.y) = (moved.x, moved.y);
        }
    }

    pub fn areas(&self) -> &[BlacklistedArea] {
        &self.areas
    }

    pub fn contains(&self, point: Point2<f64>) -> bool {
        self.areas
            .iter()
            .any(|a| (point.x - a.x).powi(2) + (point.y - a.y).powi(2) <= a.radius_m * a.radius_m)
    }

    /// Per-cell mask of blacklisted cells over `geometry`.
    pub fn mask(&self, geometry: &GridGeometry) -> Vec<bool> {
        let mut mask = vec![false; geometry.len()];
        self.for_each_cell(geometry, |i| mask[i] = true);
        mask
    }

    /// Calls `f(dense index)` for each cell of `geometry` whose centre is in a blacklisted
    /// area (once per area that holds it).
    pub fn for_each_cell(&self, geometry: &GridGeometry, mut f: impl FnMut(usize)) {
        for a in &self.areas {
            let c = Point2::new(a.x, a.y);
            let r = nalgebra::Vector2::new(a.radius_m, a.radius_m);
            let (lo, hi) = (geometry.cell_of(c - r), geometry.cell_of(c + r));
            for cy in lo[1]..=hi[1] {
                for cx in lo[0]..=hi[0] {
                    if let Some(i) = geometry.index([cx, cy]) {
                        if (geometry.center_of([cx, cy]) - c).norm() <= a.radius_m {
                            f(i);
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mask_covers_the_disc_only() {
        let g = GridGeometry {
            resolution_m: 0.1,
            origin: [0, 0],
            width: 20,
            height: 20,
        };
        let mut b = Blacklist::default();
        b.add(Point2::new(1.0, 1.0), 0.3);
        let mask = b.mask(&g);
        let n = mask.iter().filter(|&&m| m).count();
        // pi * 3^2 = 28 cells, give or take the boundary.
        assert!((24..=32).contains(&n), "{n}");
        assert!(b.contains(Point2::new(1.2, 1.0)));
        assert!(!b.contains(Point2::new(1.4, 1.0)));
    }

    #[test]
    fn areas_move_with_the_map() {
        let mut b = Blacklist::default();
        b.add(Point2::new(1.0, 2.0), 0.5);
        b.move_areas(|p| Point2::new(p.x + 0.3, p.y - 0.1));
        assert!(b.contains(Point2::new(1.3, 1.9)));
        assert!(!b.contains(Point2::new(0.6, 2.0)));
        assert_eq!(b.areas()[0].radius_m, 0.5);
    }
}
