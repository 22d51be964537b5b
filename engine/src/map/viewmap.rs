//! The view-map (paper, section 4): the free cells the camera has already seen, within its
//! perception distances and line of sight.

use drivers::{CameraSpec, Pose2};

use crate::map::geometry::{GridGeometry, Layer};
use crate::map::grid::{Occupancy, OccupancyGrid};
use crate::map::visibility::{cast_fan, Fan};

/// Rays of a camera fan are at most this many cells apart at the far perception distance.
const CAMERA_RAY_SPACING_CELLS: f64 = 0.7;

#[derive(Debug, Clone)]
pub struct ViewMap {
    seen: Layer<bool>,
    seen_count: usize,
}

impl ViewMap {
    pub fn new(geometry: GridGeometry) -> Self {
        Self {
            seen: Layer::new(geometry, false),
            seen_count: 0,
        }
    }

    /// The view-map of a saved mission: `seen` on `geometry`, or `None` when the counts differ.
    pub fn from_seen(geometry: GridGeometry, seen: Vec<bool>) -> Option<Self> {
        let seen_count = seen.iter().filter(|&&s| s).count();
        Some(Self {
            seen: Layer::from_cells(geometry, seen, false)?,
            seen_count,
        })
    }

    /// Moves every seen cell's centre by `f` (the map moved under it) onto `geometry`.
    pub fn move_cells(
        &mut self,
        geometry: &GridGeometry,
        f: impl Fn(&nalgebra::Point2<f64>) -> nalgebra::Point2<f64>,
    ) {
        let old = std::mem::replace(&mut self.seen, Layer::new(*geometry, false));
        let from = *old.geometry();
        self.seen_count = 0;
        for (index, &seen) in old.as_slice().iter().enumerate() {
            if !seen {
                continue;
            }
            let moved = f(&from.center_of(from.cell_at(index)));
            if let Some(slot) = self.seen.get_mut(geometry.cell_of(moved)) {
                if !*slot {
                    *slot = true;
                    self.seen_count += 1;
                }
            }
        }
    }

    /// Follows the occupancy grid when it grows.
    pub fn fit(&mut self, geometry: &GridGeometry) {
        self.seen.resize_to(*geometry);
    }

    pub fn layer(&self) -> &Layer<bool> {
        &self.seen
    }

    #[inline]
    pub fn is_seen_index(&self, index: usize) -> bool {
        self.seen.as_slice()[index]
    }

    /// Cells ever marked seen.
    pub fn seen_count(&self) -> usize {
        self.seen_count
    }

    /// The fan of a camera at `robot_pose` panned to `pan_rad`, with its whole field of view.
    pub fn camera_fan(camera: &CameraSpec, robot_pose: &Pose2, pan_rad: f64) -> Fan {
        let direction = robot_pose.theta + pan_rad;
        Fan {
            origin: robot_pose.position(),
            start_rad: direction - camera.hfov_rad / 2.0,
            end_rad: direction + camera.hfov_rad / 2.0,
            range_min_m: camera.perception_min_m,
            range_max_m: camera.perception_max_m,
        }
    }

    /// The fan covered by a whole left-to-right sweep from `robot_pose`.
    pub fn sweep_fan(camera: &CameraSpec, robot_pose: &Pose2) -> Fan {
        Fan {
            origin: robot_pose.position(),
            start_rad: robot_pose.theta + camera.pan_min_rad - camera.hfov_rad / 2.0,
            end_rad: robot_pose.theta + camera.pan_max_rad + camera.hfov_rad / 2.0,
            range_min_m: camera.perception_min_m,
            range_max_m: camera.perception_max_m,
        }
    }

    /// Marks what the fan sees on `grid` (whose geometry this view-map must follow).
    /// Returns the number of newly seen cells.
    pub fn observe(&mut self, grid: &OccupancyGrid, fan: &Fan) -> usize {
        self.fit(grid.geometry());
        let step = fan.step_for(grid.geometry().resolution_m, CAMERA_RAY_SPACING_CELLS);
        let cells = self.seen.as_mut_slice();
        let mut newly = 0;
        cast_fan(grid, fan, step, |index, _, _| {
            if !cells[index] {
                cells[index] = true;
                newly += 1;
            }
        });
        self.seen_count += newly;
        newly
    }

    /// (seen free cells, free cells) on `grid`: the camera's coverage of the known free area.
    pub fn coverage_of(&self, grid: &OccupancyGrid) -> (usize, usize) {
        debug_assert_eq!(self.seen.geometry(), grid.geometry());
        let mut free = 0;
        let mut seen = 0;
        for (i, &s) in self.seen.as_slice().iter().enumerate() {
            if grid.state_at_index(i) == Occupancy::Free {
                free += 1;
                seen += usize::from(s);
            }
        }
        (seen, free)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testgrid::TestGrid;
    use drivers::RobotSpec;

    fn room() -> OccupancyGrid {
        let mut rows = vec!["#".repeat(82)];
        for _ in 0..40 {
            rows.push(format!("#{}#", ".".repeat(80)));
        }
        rows.push("#".repeat(82));
        let refs: Vec<&str> = rows.iter().map(String::as_str).collect();
        TestGrid::from_ascii(0.05, &refs).to_occupancy()
    }

    #[test]
    fn camera_ahead_sees_a_wedge_within_perception_distances() {
        let grid = room();
        let mut view = ViewMap::new(*grid.geometry());
        let camera = RobotSpec::default().camera;
        let pose = Pose2::new(0.5, 1.05, 0.0);
        let newly = view.observe(&grid, &ViewMap::camera_fan(&camera, &pose, 0.0));
        assert!(newly > 0);
        let g = *grid.geometry();
        let seen = |x: f64, y: f64| view.layer().get(g.cell_of(nalgebra::Point2::new(x, y)));
        assert_eq!(seen(2.0, 1.05), Some(true), "ahead, 1.5 m");
        assert_eq!(seen(0.8, 1.05), Some(false), "closer than perception_min");
        assert_eq!(
            seen(1.5, 1.9),
            Some(false),
            "outside the 50 degree field of view"
        );
        // A wedge of 50 degrees between 0.5 m and 3 m covers about 3.8 m2, less the wall clipping.
        let area = newly as f64 * 0.05 * 0.05;
        assert!((1.5..4.0).contains(&area), "area {area}");
    }

    #[test]
    fn a_sweep_sees_more_than_looking_ahead_and_never_twice() {
        let grid = room();
        let camera = RobotSpec::default().camera;
        let pose = Pose2::new(2.0, 1.0, 0.0);
        let mut ahead = ViewMap::new(*grid.geometry());
        let a = ahead.observe(&grid, &ViewMap::camera_fan(&camera, &pose, 0.0));
        let mut swept = ViewMap::new(*grid.geometry());
        let s = swept.observe(&grid, &ViewMap::sweep_fan(&camera, &pose));
        assert!(s > 2 * a, "sweep {s} vs ahead {a}");
        assert_eq!(swept.observe(&grid, &ViewMap::sweep_fan(&camera, &pose)), 0);
        let (seen, free) = swept.coverage_of(&grid);
        assert_eq!(seen, s);
        assert_eq!(free, 80 * 40);
    }

    #[test]
    fn seen_cells_move_with_the_map() {
        let geometry = GridGeometry {
            resolution_m: 0.05,
            origin: [0, 0],
            width: 20,
            height: 20,
        };
        let mut view = ViewMap::new(geometry);
        *view.seen.get_mut([2, 3]).expect("inside") = true;
        view.seen_count = 1;
        view.move_cells(&geometry, |p| nalgebra::Point2::new(p.x + 0.1, p.y));
        assert_eq!(view.seen_count(), 1);
        assert_eq!(view.layer().get([4, 3]), Some(true));
        assert_eq!(view.layer().get([2, 3]), Some(false));
        // Moved off the map: dropped, not counted.
        view.move_cells(&geometry, |p| nalgebra::Point2::new(p.x + 5.0, p.y));
        assert_eq!(view.seen_count(), 0);
    }
}
