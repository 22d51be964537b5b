//! Clearance from obstacles and what it means for a circular robot: where it may stand, where it
//! may pass only carefully, and how much each cell costs to cross.

use super::geometry::GridGeometry;
use super::grid::{Occupancy, OccupancyGrid};

/// How the planner may use a cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Traversal {
    /// Occupied, unknown, or so close to an obstacle that the footprint could touch it.
    Blocked,
    /// Closer than the lethal radius but still clear of obstacles: passable at a high cost, so
    /// that a gap the robot could squeeze through (or did) is never a wall to the planner.
    Squeeze,
    /// Passable, but closer to an obstacle than the inflation radius (narrow doors).
    Tight,
    /// Clear of obstacles by at least the inflation radius; goals must be here.
    Clear,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostmapParams {
    /// Closer than this (cell centre to occupied cell centre) the footprint could touch the
    /// obstacle: a wall surface lies anywhere in its cell, up to half a cell diagonal away.
    pub squeeze_radius_m: f64,
    /// Closer than this to an obstacle the planner avoids the cell unless it must.
    pub lethal_radius_m: f64,
    /// Cells farther than this from obstacles are [`Traversal::Clear`].
    pub inflation_radius_m: f64,
    /// Beyond the inflation radius, the cost falls from `1 + proximity_weight` to 1 over
    /// this distance, so paths keep to the middle of corridors.
    pub proximity_band_m: f64,
    pub proximity_weight: f64,
    /// Cost multiplier of [`Traversal::Tight`] cells.
    pub tight_factor: f64,
    /// Cost multiplier of [`Traversal::Squeeze`] cells.
    pub squeeze_factor: f64,
}

impl CostmapParams {
    pub fn for_robot(radius_m: f64) -> Self {
        Self {
            // A wall seen by the laser lies anywhere in its cell: half a cell of margin for
            // that, plus a little for the follower's tracking error.
            squeeze_radius_m: radius_m + 0.036,
            lethal_radius_m: radius_m + 0.06,
            inflation_radius_m: radius_m + 0.17,
            proximity_band_m: 0.3,
            proximity_weight: 1.0,
            tight_factor: 8.0,
            squeeze_factor: 40.0,
        }
    }
}

#[derive(Debug, Clone)]
pub struct Costmap {
    geometry: GridGeometry,
    params: CostmapParams,
    /// Distance from each cell centre to the nearest occupied cell centre.
    clearance_m: Vec<f32>,
    traversal: Vec<Traversal>,
    /// [`Costmap::cost_factor`] per cell, precomputed: the planner reads it 16 times per cell.
    factor: Vec<f32>,
}

impl Costmap {
    pub fn build(grid: &OccupancyGrid, params: CostmapParams) -> Self {
        let geometry = *grid.geometry();
        let occupied: Vec<bool> = (0..geometry.len())
            .map(|i| grid.state_at_index(i) == Occupancy::Occupied)
            .collect();
        let res = geometry.resolution_m;
        let clearance_m: Vec<f32> = distance_transform(&occupied, geometry.width, geometry.height)
            .into_iter()
            .map(|d2| (d2.sqrt() * res) as f32)
            .collect();
        let traversal = (0..geometry.len())
            .map(|i| {
                if grid.state_at_index(i) != Occupancy::Free {
                    Traversal::Blocked
                } else {
                    classify(clearance_m[i] as f64, &params)
                }
            })
            .collect();
        let mut costmap = Self {
            geometry,
            params,
            clearance_m,
            traversal,
            factor: Vec::new(),
        };
        costmap.factor = (0..geometry.len())
            .map(|i| costmap.compute_factor(i) as f32)
            .collect();
        costmap
    }

    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    pub fn params(&self) -> &CostmapParams {
        &self.params
    }

    #[inline]
    pub fn traversal(&self, index: usize) -> Traversal {
        self.traversal[index]
    }

    #[inline]
    pub fn clearance_m(&self, index: usize) -> f64 {
        self.clearance_m[index] as f64
    }

    /// Lets the robot leave where it stands when it is closer to something than the planner
    /// allows (after being pushed, or when a wall appears beside it): within `escape_radius_m`
    /// of it, free cells at least as clear as the robot's own cell become passable, and so do
    /// the unknown cells under it. Only as clear, never less: the robot can get out, but can
    /// not creep through a gap narrower than the planner's by escaping step after step.
    pub fn open_escape(
        &mut self,
        grid: &OccupancyGrid,
        center: nalgebra::Point2<f64>,
        robot_radius_m: f64,
        escape_radius_m: f64,
    ) {
        let g = self.geometry;
        let Some(here) = g.index(g.cell_of(center)) else {
            return;
        };
        let own_clearance = (self.clearance_m[here] as f64).min(self.params.squeeze_radius_m);
        let r = escape_radius_m.max(robot_radius_m);
        let lo = g.cell_of(center - nalgebra::Vector2::new(r, r));
        let hi = g.cell_of(center + nalgebra::Vector2::new(r, r));
        for cy in lo[1]..=hi[1] {
            for cx in lo[0]..=hi[0] {
                let Some(i) = g.index([cx, cy]) else { continue };
                let d = (g.center_of([cx, cy]) - center).norm();
                let as_clear = self.clearance_m[i] as f64 >= own_clearance - 1e-6;
                let state = grid.state_at_index(i);
                let usable = (state == Occupancy::Free && as_clear && d <= r)
                    || (state == Occupancy::Unknown && d <= robot_radius_m);
                if usable && self.traversal[i] == Traversal::Blocked {
                    self.traversal[i] = Traversal::Squeeze;
                    self.factor[i] = self.compute_factor(i) as f32;
                }
            }
        }
    }

    /// Cost of crossing a cell, as a multiple of its length; infinite when blocked.
    #[inline]
    pub fn cost_factor(&self, index: usize) -> f64 {
        self.factor[index] as f64
    }

    fn compute_factor(&self, index: usize) -> f64 {
        let p = &self.params;
        match self.traversal[index] {
            Traversal::Blocked => f64::INFINITY,
            Traversal::Tight => p.tight_factor,
            Traversal::Squeeze => p.squeeze_factor,
            Traversal::Clear => {
                let beyond = self.clearance_m[index] as f64 - p.inflation_radius_m;
                if beyond >= p.proximity_band_m {
                    1.0
                } else {
                    1.0 + p.proximity_weight * (1.0 - beyond / p.proximity_band_m)
                }
            }
        }
    }
}

fn classify(clearance_m: f64, p: &CostmapParams) -> Traversal {
    if clearance_m < p.squeeze_radius_m {
        Traversal::Blocked
    } else if clearance_m < p.lethal_radius_m {
        Traversal::Squeeze
    } else if clearance_m < p.inflation_radius_m {
        Traversal::Tight
    } else {
        Traversal::Clear
    }
}

/// Exact squared Euclidean distance (in cells) to the nearest `true` cell, by Felzenszwalb and
/// Huttenlocher's separable lower-envelope algorithm. Infinite where there is none.
pub fn distance_transform(targets: &[bool], width: usize, height: usize) -> Vec<f64> {
    let mut d: Vec<f64> = targets
        .iter()
        .map(|&t| if t { 0.0 } else { f64::INFINITY })
        .collect();
    let n = width.max(height);
    let mut f = vec![0.0; n];
    let mut out = vec![0.0; n];
    let mut v = vec![0usize; n];
    let mut z = vec![0.0; n + 1];
    for x in 0..width {
        for y in 0..height {
            f[y] = d[y * width + x];
        }
        transform_1d(&f[..height], &mut out[..height], &mut v, &mut z);
        for y in 0..height {
            d[y * width + x] = out[y];
        }
    }
    for y in 0..height {
        let row = &mut d[y * width..(y + 1) * width];
        f[..width].copy_from_slice(row);
        transform_1d(&f[..width], &mut out[..width], &mut v, &mut z);
        row.copy_from_slice(&out[..width]);
    }
    d
}

fn transform_1d(f: &[f64], out: &mut [f64], v: &mut [usize], z: &mut [f64]) {
    let n = f.len();
    if n == 0 {
        return;
    }
    // Skip leading infinite samples: parabolas rooted at infinity never form the envelope.
    let Some(first) = f.iter().position(|x| x.is_finite()) else {
        out.fill(f64::INFINITY);
        return;
    };
    let mut k = 0;
    v[0] = first;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    for q in first + 1..n {
        if !f[q].is_finite() {
            continue;
        }
        loop {
            let p = v[k];
            let s =
                ((f[q] + (q * q) as f64) - (f[p] + (p * p) as f64)) / (2.0 * (q as f64 - p as f64));
            if s <= z[k] && k > 0 {
                k -= 1;
                continue;
            }
            if s <= z[k] {
                // k == 0 and the new parabola dominates everywhere.
                v[0] = q;
                z[1] = f64::INFINITY;
                break;
            }
            k += 1;
            v[k] = q;
            z[k] = s;
            z[k + 1] = f64::INFINITY;
            break;
        }
    }
    let mut k = 0;
    for (q, o) in out.iter_mut().enumerate() {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let p = v[k];
        let dq = q as f64 - p as f64;
        *o = dq * dq + f[p];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::testgrid::TestGrid;

    #[test]
    fn distance_transform_matches_brute_force() {
        let (w, h) = (13, 9);
        let mut targets = vec![false; w * h];
        for &(x, y) in &[(0, 0), (7, 3), (12, 8), (5, 8), (6, 3)] {
            targets[y * w + x] = true;
        }
        let d = distance_transform(&targets, w, h);
        for y in 0..h {
            for x in 0..w {
                let brute = targets
                    .iter()
                    .enumerate()
                    .filter(|(_, &t)| t)
                    .map(|(i, _)| {
                        let (tx, ty) = ((i % w) as f64, (i / w) as f64);
                        (tx - x as f64).powi(2) + (ty - y as f64).powi(2)
                    })
                    .fold(f64::INFINITY, f64::min);
                assert_eq!(d[y * w + x], brute, "at ({x}, {y})");
            }
        }
    }

    #[test]
    fn distance_transform_without_targets_is_infinite() {
        assert!(distance_transform(&[false; 6], 3, 2)
            .iter()
            .all(|d| d.is_infinite()));
    }

    #[test]
    fn cells_near_walls_are_blocked_then_tight_then_clear() {
        let mut rows = vec!["#".repeat(30)];
        for _ in 0..40 {
            rows.push(format!("#{}", ".".repeat(29)));
        }
        let refs: Vec<&str> = rows.iter().map(String::as_str).collect();
        let grid = TestGrid::from_ascii(0.05, &refs).to_occupancy();
        let cm = Costmap::build(&grid, CostmapParams::for_robot(0.25));
        let g = *cm.geometry();
        let at = |x_cells: i64| g.index([x_cells, 20]).expect("inside");
        assert_eq!(cm.traversal(at(0)), Traversal::Blocked);
        assert_eq!(
            cm.traversal(at(5)),
            Traversal::Blocked,
            "0.25 m < squeeze 0.286 m"
        );
        assert_eq!(
            cm.traversal(at(6)),
            Traversal::Squeeze,
            "0.30 m < lethal 0.31 m"
        );
        assert_eq!(cm.traversal(at(7)), Traversal::Tight, "0.35 m");
        assert_eq!(cm.traversal(at(9)), Traversal::Clear, "0.45 m");
        assert!(cm.cost_factor(at(9)) > cm.cost_factor(at(20)));
        assert_eq!(cm.cost_factor(at(20)), 1.0);
        assert!(cm.cost_factor(at(0)).is_infinite());
    }

    #[test]
    fn escape_opens_only_cells_at_least_as_clear_as_the_robot() {
        let mut rows = vec!["#".repeat(30)];
        for _ in 0..40 {
            rows.push(format!("#{}", ".".repeat(29)));
        }
        let refs: Vec<&str> = rows.iter().map(String::as_str).collect();
        let grid = TestGrid::from_ascii(0.05, &refs).to_occupancy();
        let mut cm = Costmap::build(&grid, CostmapParams::for_robot(0.25));
        let g = *cm.geometry();
        let at = |x_cells: i64| g.index([x_cells, 20]).expect("inside");
        // Robot pushed to 0.20 m from the left wall (cell 4): it may go right, not left.
        let robot = g.center_of([4, 20]);
        cm.open_escape(&grid, robot, 0.25, 0.6);
        assert_eq!(cm.traversal(at(4)), Traversal::Squeeze);
        assert_eq!(cm.traversal(at(5)), Traversal::Squeeze);
        assert_eq!(cm.traversal(at(3)), Traversal::Blocked);
    }

    #[test]
    fn unknown_cells_are_blocked() {
        let grid = TestGrid::from_ascii(0.05, &["????", "...."]).to_occupancy();
        let cm = Costmap::build(&grid, CostmapParams::for_robot(0.0));
        let top = cm.geometry().index([1, 1]).expect("inside");
        let bottom = cm.geometry().index([1, 0]).expect("inside");
        assert_eq!(cm.traversal(top), Traversal::Blocked);
        assert_eq!(cm.traversal(bottom), Traversal::Clear);
    }
}
