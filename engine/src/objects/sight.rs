//! Whether the camera should see a point: in its field of view, within the perception
//! distances, and in line of sight on the occupancy grid.

use drivers::{CameraSpec, Pose2};
use nalgebra::Point2;

use crate::map::grid::{Occupancy, OccupancyGrid};
use crate::map::raycast::walk;

/// Margins that keep "should have seen it" conservative: an object at the edge of the image or
/// of the perception band may well be missed by a good detector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SightMargins {
    pub fov_margin_rad: f64,
    pub range_margin_m: f64,
    /// The line of sight is checked up to this far short of the point (the object's own
    /// cells are occupied on the map).
    pub stop_short_m: f64,
}

/// Bearing of `point` in the camera frame and its distance from the camera (at the robot's
/// centre, pointing along heading + pan).
pub fn bearing_and_range(pose: &Pose2, pan_rad: f64, point: Point2<f64>) -> (f64, f64) {
    let d = point - pose.position();
    let bearing = drivers::wrap_angle(d.y.atan2(d.x) - pose.theta - pan_rad);
    (bearing, d.norm())
}

/// The point `stop_short_m` before `to` on the way from `from`; `None` when `to` is closer.
fn stop_short(from: Point2<f64>, to: Point2<f64>, stop_short_m: f64) -> Option<Point2<f64>> {
    let d = to - from;
    let length = d.norm();
    (length > stop_short_m).then(|| from + d * ((length - stop_short_m) / length))
}

/// Whether every cell on the way from `from` to `stop_short_m` before `to` is known free.
pub fn line_of_sight_free(
    grid: &OccupancyGrid,
    from: Point2<f64>,
    to: Point2<f64>,
    stop_short_m: f64,
) -> bool {
    let Some(end) = stop_short(from, to, stop_short_m) else {
        return true;
    };
    let geometry = grid.geometry();
    let mut free = true;
    let mut reached = false;
    walk(geometry, from, end, |index, _, last| {
        if grid.state_at_index(index) != Occupancy::Free {
            free = false;
            return false;
        }
        reached |= last;
        true
    });
    free && reached
}

/// Whether any cell on the way from `from` to `stop_short_m` before `to` is occupied (the
/// camera cannot see through what the laser saw as a wall).
pub fn blocked_by_wall(
    grid: &OccupancyGrid,
    from: Point2<f64>,
    to: Point2<f64>,
    stop_short_m: f64,
) -> bool {
    let Some(end) = stop_short(from, to, stop_short_m) else {
        return false;
    };
    let mut blocked = false;
    walk(grid.geometry(), from, end, |index, _, _| {
        blocked = grid.state_at_index(index) == Occupancy::Occupied;
        !blocked
    });
    blocked
}

/// Whether the camera at `pose` with the head at `pan_rad` should see an object at `point`.
pub fn should_see(
    grid: &OccupancyGrid,
    camera: &CameraSpec,
    margins: &SightMargins,
    pose: &Pose2,
    pan_rad: f64,
    point: Point2<f64>,
) -> bool {
    let (bearing, range) = bearing_and_range(pose, pan_rad, point);
    bearing.abs() <= camera.hfov_rad / 2.0 - margins.fov_margin_rad
        && range >= camera.perception_min_m + margins.range_margin_m
        && range <= camera.perception_max_m - margins.range_margin_m
        && line_of_sight_free(grid, pose.position(), point, margins.stop_short_m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testgrid::TestGrid;

    fn grid() -> OccupancyGrid {
        // 0.1 m cells; a wall at x = 0.5 m in the lower half.
        TestGrid::from_ascii(
            0.1,
            &[
                "..........",
                "..........",
                "..........",
                ".....#....",
                ".....#....",
                ".....#....",
            ],
        )
        .to_occupancy()
    }

    #[test]
    fn sight_is_blocked_by_walls_and_limited_by_fov_and_range() {
        let g = grid();
        let camera = CameraSpec {
            perception_min_m: 0.1,
            perception_max_m: 3.0,
            ..drivers::RobotSpec::default().camera
        };
        let m = SightMargins {
            fov_margin_rad: 0.0,
            range_margin_m: 0.0,
            stop_short_m: 0.05,
        };
        let pose = Pose2::new(0.15, 0.15, 0.0);
        let behind_wall = Point2::new(0.85, 0.15);
        let above_wall = Point2::new(0.85, 0.55);
        assert!(!should_see(&g, &camera, &m, &pose, 0.0, behind_wall));
        assert!(blocked_by_wall(&g, pose.position(), behind_wall, 0.05));
        let high = Pose2::new(0.15, 0.55, 0.0);
        assert!(should_see(&g, &camera, &m, &high, 0.0, above_wall));
        // Looking away (pan 90 degrees): out of the field of view.
        assert!(!should_see(&g, &camera, &m, &high, 1.57, above_wall));
        let (b, r) = bearing_and_range(&high, 0.3, above_wall);
        assert!((b + 0.3).abs() < 1e-9 && (r - 0.7).abs() < 1e-9);
    }
}
