//! How well the engine knew where it was, against the simulator's true pose: absolute
//! trajectory error (ATE) of its pose estimate and of raw odometry, and the built map's walls
//! against the world's. The aligned and relative figures are `trajectory_metrics`'.

use std::collections::HashSet;

use drivers::{Pose2, World};
use serde::Serialize;

use super::trajectory_metrics::TrajectoryMetrics;

use engine::localization::{
    LocalizationEvent, LocalizationMode, LocalizationStats, MotionFilterStats,
};
use engine::map::geometry::Cell;
use engine::map::grid::{Occupancy, OccupancyGrid};

/// Absolute trajectory error over a run's samples (no alignment: the map frame starts at
/// the true start pose, so the estimate and the truth share their frame).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Ate {
    pub rms_m: f64,
    pub max_m: f64,
    pub rms_rad: f64,
    pub max_rad: f64,
    pub samples: u64,
}

/// Sums for an [`Ate`], one sample at a time.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AteAccumulator {
    sum_sq_m: f64,
    max_m: f64,
    sum_sq_rad: f64,
    max_rad: f64,
    samples: u64,
}

impl AteAccumulator {
    pub fn add(&mut self, estimate: &Pose2, truth: &Pose2) {
        let e_m = estimate.distance_to(truth);
        let e_rad = drivers::wrap_angle(estimate.theta - truth.theta).abs();
        if !(e_m.is_finite() && e_rad.is_finite()) {
            return;
        }
        self.sum_sq_m += e_m * e_m;
        self.sum_sq_rad += e_rad * e_rad;
        self.max_m = self.max_m.max(e_m);
        self.max_rad = self.max_rad.max(e_rad);
        self.samples += 1;
    }

    pub fn report(&self) -> Ate {
        let n = self.samples.max(1) as f64;
        Ate {
            rms_m: (self.sum_sq_m / n).sqrt(),
            max_m: self.max_m,
            rms_rad: (self.sum_sq_rad / n).sqrt(),
            max_rad: self.max_rad,
            samples: self.samples,
        }
    }
}

/// The built map's walls against the true ones (cells at the grid's resolution).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct MapAccuracy {
    /// Occupied cells of the built map.
    pub occupied_cells: usize,
    /// Fraction of them within one cell (8-neighbourhood) of a true wall or object outline.
    pub occupied_near_true_wall: f64,
    /// True wall cells next to space the built map knows as free (seen by the laser).
    pub true_wall_cells_seen: usize,
    /// Fraction of those with an occupied cell of the built map within one cell.
    pub true_walls_matched: f64,
}

/// What the result JSON says about localisation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LocalizationReport {
    pub mode: LocalizationMode,
    /// The engine's pose estimate against the true pose, every simulator step.
    pub ate: Ate,
    /// Raw odometry against the true pose over the same run: what no correction would give.
    pub odometry_ate: Ate,
    /// The engine's pose estimate against the true pose as the SLAM literature measures it
    /// (raw and aligned ATE, relative error over 1 m and 10 m), over samples at most 0.1 s
    /// apart (`trajectory_samples`): its `ate_raw` is `ate` over fewer samples.
    pub trajectory: TrajectoryMetrics,
    /// Raw odometry against the true pose, at the same samples.
    pub odometry_trajectory: TrajectoryMetrics,
    pub map_accuracy: MapAccuracy,
    pub stats: LocalizationStats,
    /// The engine's motion filter: scans let through to the matcher (`stats` counts what
    /// became of them) and scans placed by odometry and the current correction. Zero with
    /// odometry alone.
    pub motion_filter: MotionFilterStats,
    /// The first runs of failed matches (all are counted in `stats.failure_runs`).
    pub events: Vec<LocalizationEvent>,
    /// Under `--localization slam`: the SLAM's counts (docs/carmen-log.md lists them) and
    /// how many times the map was rebuilt at corrected poses.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub slam: Option<SlamReport>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SlamReport {
    #[serde(flatten)]
    pub stats: engine::slam::SlamStats,
    pub map_rebuilds: u64,
}

/// Events listed in the result JSON.
pub const MAX_REPORTED_EVENTS: usize = 50;

/// World cells the walls' surfaces and object outlines pass through (both cells where one
/// lies on a cell edge). A thick wall's surfaces are its two faces and round ends, half its
/// thickness from the centre line: the laser sees those, not the line.
pub fn true_wall_cells(world: &World, resolution_m: f64) -> HashSet<Cell> {
    let mut cells = HashSet::new();
    let step = resolution_m / 4.0;
    let eps = 1e-6;
    let mut mark = |x: f64, y: f64| {
        for (dx, dy) in [(-eps, -eps), (-eps, eps), (eps, -eps), (eps, eps)] {
            cells.insert([
                ((x + dx) / resolution_m).floor() as i64,
                ((y + dy) / resolution_m).floor() as i64,
            ]);
        }
    };
    let circle = |mark: &mut dyn FnMut(f64, f64), x: f64, y: f64, radius: f64| {
        let n = ((std::f64::consts::TAU * radius / step).ceil()).clamp(8.0, 1e6) as usize;
        for k in 0..n {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            mark(x + radius * a.cos(), y + radius * a.sin());
        }
    };
    let half = world.wall_half_thickness_m();
    for [a, b] in &world.walls {
        let length = (b[0] - a[0]).hypot(b[1] - a[1]);
        // A degenerate or absurd segment (bad input) is marked at its ends only.
        let n = if length.is_finite() {
            (length / step).ceil().min(1e7) as usize
        } else {
            0
        };
        let (nx, ny) = if half > 0.0 && length > 0.0 && length.is_finite() {
            ((a[1] - b[1]) / length * half, (b[0] - a[0]) / length * half)
        } else {
            (0.0, 0.0)
        };
        for side in if half > 0.0 { [-1.0, 1.0] } else { [0.0, 0.0] } {
            for k in 0..=n {
                let f = if n == 0 { 0.0 } else { k as f64 / n as f64 };
                mark(
                    a[0] + f * (b[0] - a[0]) + side * nx,
                    a[1] + f * (b[1] - a[1]) + side * ny,
                );
            }
        }
        if half > 0.0 {
            circle(&mut mark, a[0], a[1], half);
            circle(&mut mark, b[0], b[1], half);
        }
    }
    for o in &world.objects {
        circle(&mut mark, o.x, o.y, o.radius);
    }
    cells
}

fn any_neighbour(cell: Cell, mut f: impl FnMut(Cell) -> bool) -> bool {
    (-1..=1).any(|dy| (-1..=1).any(|dx| f([cell[0] + dx, cell[1] + dy])))
}

pub fn map_accuracy(truth_walls: &HashSet<Cell>, grid: &OccupancyGrid) -> MapAccuracy {
    let g = *grid.geometry();
    let mut occupied = 0usize;
    let mut near = 0usize;
    for index in 0..g.len() {
        if grid.state_at_index(index) != Occupancy::Occupied {
            continue;
        }
        occupied += 1;
        if any_neighbour(g.cell_at(index), |c| truth_walls.contains(&c)) {
            near += 1;
        }
    }
    let (mut seen, mut matched) = (0usize, 0usize);
    for &wall in truth_walls {
        if !any_neighbour(wall, |c| grid.state(c) == Occupancy::Free) {
            continue;
        }
        seen += 1;
        if any_neighbour(wall, |c| grid.state(c) == Occupancy::Occupied) {
            matched += 1;
        }
    }
    let ratio = |a: usize, b: usize| if b > 0 { a as f64 / b as f64 } else { 0.0 };
    MapAccuracy {
        occupied_cells: occupied,
        occupied_near_true_wall: ratio(near, occupied),
        true_wall_cells_seen: seen,
        true_walls_matched: ratio(matched, seen),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use engine::map::geometry::GridGeometry;
    use engine::map::grid::OccupancyParams;

    #[test]
    fn ate_is_rms_and_max() {
        let mut a = AteAccumulator::default();
        a.add(&Pose2::new(0.3, 0.4, 0.1), &Pose2::default());
        a.add(&Pose2::default(), &Pose2::default());
        let r = a.report();
        assert!((r.max_m - 0.5).abs() < 1e-12);
        assert!((r.rms_m - (0.125f64).sqrt()).abs() < 1e-12);
        assert!((r.max_rad - 0.1).abs() < 1e-12);
        assert_eq!(r.samples, 2);
    }

    #[test]
    fn a_map_shifted_by_two_cells_misses_the_walls() {
        let mut world = World::builtin("pacom").unwrap().unwrap();
        // Thick walls: a perfect map of their faces matches.
        assert!(world.wall_thickness_m > 0.0);
        let exact = perfect_map_accuracy(&world, 0);
        assert!(exact.occupied_near_true_wall > 0.999, "{exact:?}");
        assert!(exact.true_walls_matched > 0.95, "{exact:?}");
        // Bare walls, whose surfaces are not two cells apart as a 0.1 m wall's faces are (a
        // shift of three cells would put one face beside the other).
        world.wall_thickness_m = 0.0;
        let exact = perfect_map_accuracy(&world, 0);
        assert!(exact.occupied_near_true_wall > 0.999, "{exact:?}");
        assert!(exact.true_walls_matched > 0.95, "{exact:?}");
        let shifted = perfect_map_accuracy(&world, 3);
        assert!(shifted.occupied_near_true_wall < 0.6, "{shifted:?}");
    }

    /// The accuracy of a perfect map of `world` (truth free cells free, wall cells occupied)
    /// shifted by `shift` cells along x.
    fn perfect_map_accuracy(world: &World, shift: i64) -> MapAccuracy {
        let res = 0.05;
        let walls = true_wall_cells(world, res);
        let truth = world.truth_grid(res);
        // A perfect map: truth free cells free, wall cells occupied.
        let build = |shift: i64| {
            let (lo, w, h) = (
                truth.origin_cell,
                truth.width as i64 + 8,
                truth.height as i64 + 8,
            );
            let geometry = GridGeometry {
                resolution_m: res,
                origin: [lo[0] - 4, lo[1] - 4],
                width: w as usize,
                height: h as usize,
            };
            let states: Vec<Occupancy> = (0..w * h)
                .map(|i| {
                    let c = [
                        geometry.origin[0] + i % w - shift,
                        geometry.origin[1] + i / w,
                    ];
                    if walls.contains(&c) {
                        Occupancy::Occupied
                    } else if truth.is_free_cell(c) {
                        Occupancy::Free
                    } else {
                        Occupancy::Unknown
                    }
                })
                .collect();
            let mut grid = OccupancyGrid::new(OccupancyParams::default());
            grid.set_from_states(&geometry, &states);
            map_accuracy(&walls, &grid)
        };
        build(shift)
    }
}
