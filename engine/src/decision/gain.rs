//! The two exploration terms of a candidate pose before normalisation (paper, section 4):
//! unseen free cells the camera would see over its whole pan range (S_obj) and frontier cells
//! the laser would see (S_map).

use drivers::{CameraSpec, LaserSpec, Pose2};

use crate::map::cellflags::{CellFlags, CAMERA, LASER};
use crate::map::viewmap::ViewMap;
use crate::map::visibility::{count_fan, Fan, FanScratch};

/// Rays of the laser fan are at most this many cells apart at full range. Frontiers are
/// lines of cells, so a sparser fan than the camera's still counts them well.
const LASER_RAY_SPACING_CELLS: f64 = 3.0;
/// The camera term is a score, not a map update: a fan sparser than the view-map's counts
/// the same areas in proportion, at a third of the cost.
const CAMERA_GAIN_RAY_SPACING_CELLS: f64 = 2.0;

/// Counts cells without counting any twice, reusing its working memory across candidates.
#[derive(Debug)]
pub struct GainEvaluator<'a> {
    /// Which cells each gain counts ([`CAMERA`], [`LASER`]): unseen free cells and frontier
    /// cells of kept regions, neither blacklisted.
    cells: &'a CellFlags,
    camera: &'a CameraSpec,
    laser: &'a LaserSpec,
    scratch: FanScratch,
}

impl<'a> GainEvaluator<'a> {
    pub fn new(cells: &'a CellFlags, camera: &'a CameraSpec, laser: &'a LaserSpec) -> Self {
        Self {
            cells,
            camera,
            laser,
            scratch: FanScratch::default(),
        }
    }

    /// Unseen free cells within the perception distances over the full sweep from `pose`.
    pub fn camera_gain(&mut self, pose: &Pose2) -> usize {
        let (cells, geometry) = (self.cells, self.cells.geometry());
        let blocks = cells.camera_blocks();
        if !blocks.any_around(geometry, pose.position(), self.camera.perception_max_m) {
            return 0;
        }
        let fan = ViewMap::sweep_fan(self.camera, pose);
        let step = fan.step_for(geometry.resolution_m, CAMERA_GAIN_RAY_SPACING_CELLS);
        count_fan(cells, blocks, &fan, step, CAMERA, &mut self.scratch)
    }

    /// Frontier cells in the laser's field of view from `pose`.
    pub fn laser_gain(&mut self, pose: &Pose2) -> usize {
        let (cells, geometry) = (self.cells, self.cells.geometry());
        let blocks = cells.laser_blocks();
        let laser_in_map = pose.compose(&self.laser.laser_in_robot);
        if !blocks.any_around(geometry, laser_in_map.position(), self.laser.range_max_m) {
            return 0;
        }
        let fan = Fan {
            origin: laser_in_map.position(),
            start_rad: laser_in_map.theta - self.laser.fov_rad / 2.0,
            end_rad: laser_in_map.theta + self.laser.fov_rad / 2.0,
            range_min_m: 0.0,
            range_max_m: self.laser.range_max_m,
        };
        let step = fan.step_for(geometry.resolution_m, LASER_RAY_SPACING_CELLS);
        count_fan(cells, blocks, &fan, step, LASER, &mut self.scratch)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::grid::OccupancyGrid;
    use crate::planning::blacklist::Blacklist;
    use crate::testgrid::TestGrid;
    use drivers::RobotSpec;
    use nalgebra::Point2;

    /// A 4 m x 2 m room at 5 cm whose right wall has a 1 m opening to unknown space.
    fn room_with_opening() -> OccupancyGrid {
        let mut rows = vec!["#".repeat(82)];
        for r in 0..40 {
            let right = if (10..30).contains(&r) { '?' } else { '#' };
            rows.push(format!("#{}{right}", ".".repeat(80)));
        }
        rows.push("#".repeat(82));
        let refs: Vec<&str> = rows.iter().map(String::as_str).collect();
        TestGrid::from_ascii(0.05, &refs).to_occupancy()
    }

    fn cells(grid: &OccupancyGrid, view: &ViewMap, blacklist: &Blacklist) -> CellFlags {
        let mut cells = CellFlags::default();
        cells.rebuild(grid, Some(view), blacklist);
        cells.frontier_regions(1);
        cells
    }

    #[test]
    fn laser_gain_counts_visible_frontier_only_when_facing_it() {
        let grid = room_with_opening();
        let view = ViewMap::new(*grid.geometry());
        let cells = cells(&grid, &view, &Blacklist::default());
        assert_eq!(cells.frontier_count(), 20);
        let spec = RobotSpec::default();
        let mut gains = GainEvaluator::new(&cells, &spec.camera, &spec.laser);
        let facing = gains.laser_gain(&Pose2::new(1.0, 1.05, 0.0));
        let away = gains.laser_gain(&Pose2::new(1.0, 1.05, std::f64::consts::PI));
        assert!(facing >= 18, "facing the opening saw {facing} of 20");
        assert_eq!(away, 0);
    }

    #[test]
    fn camera_gain_drops_once_the_area_is_seen_and_for_excluded_cells() {
        let grid = room_with_opening();
        let mut view = ViewMap::new(*grid.geometry());
        let spec = RobotSpec::default();
        let pose = Pose2::new(2.0, 1.05, 0.0);
        let none = Blacklist::default();
        let mut all = Blacklist::default();
        all.add(Point2::new(2.0, 1.0), 10.0);
        let gain = |view: &ViewMap, blacklist: &Blacklist| {
            let cells = cells(&grid, view, blacklist);
            GainEvaluator::new(&cells, &spec.camera, &spec.laser).camera_gain(&pose)
        };
        let before = gain(&view, &none);
        assert_eq!(gain(&view, &all), 0);
        let newly = view.observe(&grid, &ViewMap::sweep_fan(&spec.camera, &pose));
        // The gain's sparser fan counts most of what a sweep then marks.
        assert!(
            before > 0 && before <= newly && before as f64 > 0.7 * newly as f64,
            "{before} vs {newly}"
        );
        let after = gain(&view, &none);
        assert!(after * 100 <= before, "{after} left after the sweep");
    }

    /// The gains as first written: every cell `cast_fan` visits, counted once if it counts.
    fn reference(cells: &CellFlags, grid: &OccupancyGrid, fan: &Fan, step: f64, bit: u8) -> usize {
        let mut counted = std::collections::HashSet::new();
        crate::map::visibility::cast_fan(grid, fan, step, |i, _, _| {
            if cells.flags()[i] & bit != 0 {
                counted.insert(i);
            }
        });
        counted.len()
    }

    #[test]
    fn gains_count_what_every_ray_of_the_fan_reaches() {
        // Rooms, a door, unknown pockets and gaps; part seen, part blacklisted.
        let mut rows = Vec::new();
        for r in 0..60 {
            let row: String = (0..90)
                .map(|c| match (r, c) {
                    (0 | 59, _) | (_, 0 | 89) => '#',
                    (_, 45) if !(25..32).contains(&r) => '#',
                    (10..14, 60..66) => '?',
                    (40, 20..70) if c % 7 == 0 => '?',
                    (30, 5..30) if c % 9 == 0 => '#',
                    (50..53, 80..89) => '?',
                    _ => '.',
                })
                .collect();
            rows.push(row);
        }
        let refs: Vec<&str> = rows.iter().map(String::as_str).collect();
        let grid = TestGrid::from_ascii(0.05, &refs).to_occupancy();
        let spec = RobotSpec::default();
        let mut view = ViewMap::new(*grid.geometry());
        view.observe(
            &grid,
            &ViewMap::sweep_fan(&spec.camera, &Pose2::new(1.0, 1.0, 0.5)),
        );
        let mut blacklist = Blacklist::default();
        blacklist.add(Point2::new(3.5, 0.6), 0.4);
        let cells = cells(&grid, &view, &blacklist);
        let mut gains = GainEvaluator::new(&cells, &spec.camera, &spec.laser);
        let mut nonzero = (0, 0);
        for k in 0..200 {
            let t = k as f64;
            let pose = Pose2::new(
                0.1 + (t * 0.37) % 4.3,
                0.1 + (t * 0.53) % 2.8,
                (t * 0.91) % std::f64::consts::TAU - std::f64::consts::PI,
            );
            let fan = ViewMap::sweep_fan(&spec.camera, &pose);
            let step = fan.step_for(0.05, CAMERA_GAIN_RAY_SPACING_CELLS);
            let camera = gains.camera_gain(&pose);
            assert_eq!(
                camera,
                reference(&cells, &grid, &fan, step, CAMERA),
                "{pose:?}"
            );
            let laser_fan = Fan {
                origin: pose.position(),
                start_rad: pose.theta - spec.laser.fov_rad / 2.0,
                end_rad: pose.theta + spec.laser.fov_rad / 2.0,
                range_min_m: 0.0,
                range_max_m: spec.laser.range_max_m,
            };
            let step = laser_fan.step_for(0.05, LASER_RAY_SPACING_CELLS);
            let laser = gains.laser_gain(&pose);
            assert_eq!(
                laser,
                reference(&cells, &grid, &laser_fan, step, LASER),
                "{pose:?}"
            );
            nonzero.0 += usize::from(camera > 0);
            nonzero.1 += usize::from(laser > 0);
        }
        assert!(nonzero.0 > 50 && nonzero.1 > 50, "{nonzero:?}");
    }
}
