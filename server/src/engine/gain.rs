//! The two exploration terms of a candidate pose before normalisation (paper, section 4):
//! unseen free cells the camera would see over its whole pan range (S_obj) and frontier cells
//! the laser would see (S_map).

use drivers::{CameraSpec, LaserSpec, Pose2};

use super::grid::{Occupancy, OccupancyGrid};
use super::integral::SummedArea;
use super::viewmap::ViewMap;
use super::visibility::{cast_fan, Fan};

/// Rays of the laser fan are at most this many cells apart at full range. Frontiers are
/// lines of cells, so a sparser fan than the camera's still counts them well.
const LASER_RAY_SPACING_CELLS: f64 = 3.0;
/// The camera term is a score, not a map update: a fan sparser than the view-map's counts
/// the same areas in proportion, at a third of the cost.
const CAMERA_GAIN_RAY_SPACING_CELLS: f64 = 2.0;

/// Counts cells without counting any twice, reusing one stamp buffer across candidates.
#[derive(Debug)]
pub struct GainEvaluator<'a> {
    grid: &'a OccupancyGrid,
    view: &'a ViewMap,
    is_frontier: &'a [bool],
    excluded: &'a [bool],
    camera: &'a CameraSpec,
    laser: &'a LaserSpec,
    stamp: Vec<u32>,
    epoch: u32,
    /// Unseen free cells and countable frontier cells, for skipping poses with nothing around.
    unseen_table: SummedArea,
    frontier_table: SummedArea,
}

impl<'a> GainEvaluator<'a> {
    /// `excluded` marks cells that add nothing (blacklisted areas).
    pub fn new(
        grid: &'a OccupancyGrid,
        view: &'a ViewMap,
        is_frontier: &'a [bool],
        excluded: &'a [bool],
        camera: &'a CameraSpec,
        laser: &'a LaserSpec,
    ) -> Self {
        let geometry = grid.geometry();
        let unseen_table = SummedArea::new(geometry, |i| {
            !excluded[i] && !view.is_seen_index(i) && grid.state_at_index(i) == Occupancy::Free
        });
        let frontier_table = SummedArea::new(geometry, |i| is_frontier[i] && !excluded[i]);
        Self {
            grid,
            view,
            is_frontier,
            excluded,
            camera,
            laser,
            stamp: vec![0; geometry.len()],
            epoch: 0,
            unseen_table,
            frontier_table,
        }
    }

    fn next_epoch(&mut self) -> u32 {
        if self.epoch == u32::MAX {
            self.stamp.fill(0);
            self.epoch = 0;
        }
        self.epoch += 1;
        self.epoch
    }

    /// Unseen free cells within the perception distances over the full sweep from `pose`.
    pub fn camera_gain(&mut self, pose: &Pose2) -> usize {
        if self
            .unseen_table
            .count_around(pose.position(), self.camera.perception_max_m)
            == 0
        {
            return 0;
        }
        let fan = ViewMap::sweep_fan(self.camera, pose);
        let step = fan.step_for(
            self.grid.geometry().resolution_m,
            CAMERA_GAIN_RAY_SPACING_CELLS,
        );
        let epoch = self.next_epoch();
        let (view, excluded, stamp) = (self.view, self.excluded, &mut self.stamp);
        let mut count = 0;
        cast_fan(self.grid, &fan, step, |i, _, _| {
            if stamp[i] != epoch {
                stamp[i] = epoch;
                if !view.is_seen_index(i) && !excluded[i] {
                    count += 1;
                }
            }
        });
        count
    }

    /// Frontier cells in the laser's field of view from `pose`.
    pub fn laser_gain(&mut self, pose: &Pose2) -> usize {
        let laser_pose = pose.compose(&self.laser.laser_in_robot);
        if self
            .frontier_table
            .count_around(laser_pose.position(), self.laser.range_max_m)
            == 0
        {
            return 0;
        }
        let fan = Fan {
            origin: laser_pose.position(),
            start_rad: laser_pose.theta - self.laser.fov_rad / 2.0,
            end_rad: laser_pose.theta + self.laser.fov_rad / 2.0,
            range_min_m: 0.0,
            range_max_m: self.laser.range_max_m,
        };
        let step = fan.step_for(self.grid.geometry().resolution_m, LASER_RAY_SPACING_CELLS);
        let epoch = self.next_epoch();
        let (frontier, excluded, stamp) = (self.is_frontier, self.excluded, &mut self.stamp);
        let mut count = 0;
        cast_fan(self.grid, &fan, step, |i, _, _| {
            if stamp[i] != epoch {
                stamp[i] = epoch;
                if frontier[i] && !excluded[i] {
                    count += 1;
                }
            }
        });
        count
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::frontier::find_frontiers;
    use crate::engine::testgrid::TestGrid;
    use drivers::RobotSpec;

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

    #[test]
    fn laser_gain_counts_visible_frontier_only_when_facing_it() {
        let grid = room_with_opening();
        let f = find_frontiers(&grid, 1);
        assert_eq!(f.count, 20);
        let view = ViewMap::new(*grid.geometry());
        let excluded = vec![false; grid.geometry().len()];
        let spec = RobotSpec::default();
        let mut gains = GainEvaluator::new(
            &grid,
            &view,
            &f.is_frontier,
            &excluded,
            &spec.camera,
            &spec.laser,
        );
        let facing = gains.laser_gain(&Pose2::new(1.0, 1.05, 0.0));
        let away = gains.laser_gain(&Pose2::new(1.0, 1.05, std::f64::consts::PI));
        assert!(facing >= 18, "facing the opening saw {facing} of 20");
        assert_eq!(away, 0);
    }

    #[test]
    fn camera_gain_drops_once_the_area_is_seen_and_for_excluded_cells() {
        let grid = room_with_opening();
        let f = find_frontiers(&grid, 1);
        let mut view = ViewMap::new(*grid.geometry());
        let spec = RobotSpec::default();
        let pose = Pose2::new(2.0, 1.05, 0.0);
        let none = vec![false; grid.geometry().len()];
        let all = vec![true; grid.geometry().len()];
        let before = GainEvaluator::new(
            &grid,
            &view,
            &f.is_frontier,
            &none,
            &spec.camera,
            &spec.laser,
        )
        .camera_gain(&pose);
        let blacklisted = GainEvaluator::new(
            &grid,
            &view,
            &f.is_frontier,
            &all,
            &spec.camera,
            &spec.laser,
        )
        .camera_gain(&pose);
        assert_eq!(blacklisted, 0);
        let newly = view.observe(&grid, &ViewMap::sweep_fan(&spec.camera, &pose));
        // The gain's sparser fan counts most of what a sweep then marks.
        assert!(
            before > 0 && before <= newly && before as f64 > 0.7 * newly as f64,
            "{before} vs {newly}"
        );
        let after = GainEvaluator::new(
            &grid,
            &view,
            &f.is_frontier,
            &none,
            &spec.camera,
            &spec.laser,
        )
        .camera_gain(&pose);
        assert!(after * 100 <= before, "{after} left after the sweep");
    }
}
