//! How much of the camera's sweep is worth its time at a reached goal. The view-map says which
//! unseen floor each direction would show; the sweep covers only the directions that still
//! show some, and there is no sweep at all where none does (the camera saw the rest while the
//! robot drove there).

use drivers::{CameraSpec, Pose2};

use crate::map::cellflags::{CellFlags, CAMERA};
use crate::map::visibility::{count_fan, Fan, FanScratch};

/// Rays at most this many cells apart at full range, as the camera gain counts.
const RAY_SPACING_CELLS: f64 = 2.0;

/// The pan angles to sweep between, in the robot's frame; equal when one look is enough.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PanSpan {
    pub first_rad: f64,
    pub last_rad: f64,
}

/// The sectors, half the camera's field of view wide, over everything a sweep could show:
/// the first one's start, their width and their number (directions in the robot's frame).
pub(crate) fn pan_sectors(camera: &CameraSpec) -> (f64, f64, usize) {
    let half_fov = camera.hfov_rad / 2.0;
    let lo = camera.pan_min_rad - half_fov;
    let hi = camera.pan_max_rad + half_fov;
    let sector_rad = half_fov.max(0.05);
    let sectors = (((hi - lo) / sector_rad).ceil() as usize).clamp(1, 64);
    (lo, (hi - lo) / sectors as f64, sectors)
}

/// The first and last pans whose views together show the directions `[a, b]`, within the
/// head's range: the middle one alone when `[a, b]` is narrower than the field of view.
pub(crate) fn pans_showing(camera: &CameraSpec, a: f64, b: f64) -> (f64, f64) {
    // The camera centred at pan p shows [p - half_fov, p + half_fov].
    let half_fov = camera.hfov_rad / 2.0;
    let clamp = |p: f64| p.clamp(camera.pan_min_rad, camera.pan_max_rad);
    let (first, last) = (clamp(a + half_fov), clamp(b - half_fov));
    if first > last {
        let middle = clamp((a + b) / 2.0);
        (middle, middle)
    } else {
        (first, last)
    }
}

/// The span of pan angles whose view still gains: directions are taken in sectors half the
/// camera's field of view wide over everything the sweep could show; a sector gains when it
/// would show at least `min_sector_cells` unseen free cells, and the sweep is worth it when
/// all gaining sectors together show `min_total_cells`. The span starts at the end nearer
/// the head's pan now. `None`: nothing worth a sweep.
pub fn worth_sweeping(
    cells: &CellFlags,
    camera: &CameraSpec,
    pose: &Pose2,
    pan_now_rad: f64,
    min_sector_cells: usize,
    min_total_cells: usize,
) -> Option<PanSpan> {
    let (lo, width, sectors) = pan_sectors(camera);
    let g = cells.geometry();
    let mut scratch = FanScratch::default();
    let mut gaining: Option<(f64, f64)> = None;
    let mut total = 0;
    for s in 0..sectors {
        let from = lo + s as f64 * width;
        let fan = Fan {
            origin: pose.position(),
            start_rad: pose.theta + from,
            end_rad: pose.theta + from + width,
            range_min_m: camera.perception_min_m,
            range_max_m: camera.perception_max_m,
        };
        let step = fan.step_for(g.resolution_m, RAY_SPACING_CELLS);
        let n = count_fan(
            cells,
            cells.camera_blocks(),
            &fan,
            step,
            CAMERA,
            &mut scratch,
        );
        if n >= min_sector_cells.max(1) {
            total += n;
            gaining = Some(match gaining {
                None => (from, from + width),
                Some((a, _)) => (a, from + width),
            });
        }
    }
    let (a, b) = gaining?;
    if total < min_total_cells {
        return None;
    }
    let (mut first, mut last) = pans_showing(camera, a, b);
    if (pan_now_rad - last).abs() < (pan_now_rad - first).abs() {
        std::mem::swap(&mut first, &mut last);
    }
    Some(PanSpan {
        first_rad: first,
        last_rad: last,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::viewmap::ViewMap;
    use crate::planning::blacklist::Blacklist;
    use crate::testgrid::TestGrid;
    use drivers::RobotSpec;

    /// A 6 m x 6 m room at 5 cm, all free, seen by the camera over the bearings `seen_rad`
    /// from its centre (angles in the map frame).
    fn flags(seen_rad: Option<(f64, f64)>) -> CellFlags {
        let mut rows = vec!["#".repeat(122)];
        for _ in 0..120 {
            rows.push(format!("#{}#", ".".repeat(120)));
        }
        rows.push("#".repeat(122));
        let refs: Vec<&str> = rows.iter().map(String::as_str).collect();
        let grid = TestGrid::from_ascii(0.05, &refs).to_occupancy();
        let mut view = ViewMap::new(*grid.geometry());
        if let Some((start_rad, end_rad)) = seen_rad {
            view.observe(
                &grid,
                &Fan {
                    origin: centre(&grid),
                    start_rad,
                    end_rad,
                    range_min_m: 0.0,
                    range_max_m: 10.0,
                },
            );
        }
        let mut cells = CellFlags::default();
        cells.rebuild(&grid, Some(&view), &Blacklist::default());
        cells
    }

    fn centre(grid: &crate::map::grid::OccupancyGrid) -> nalgebra::Point2<f64> {
        let g = grid.geometry();
        let o = g.origin_m();
        nalgebra::Point2::new(
            o[0] + g.width as f64 * g.resolution_m / 2.0,
            o[1] + g.height as f64 * g.resolution_m / 2.0,
        )
    }

    #[test]
    fn nothing_unseen_means_no_sweep_and_one_unseen_side_a_partial_one() {
        let camera = RobotSpec::default().camera;
        let pi = std::f64::consts::PI;
        let all = flags(Some((-pi, pi)));
        let g = all.geometry();
        let o = g.origin_m();
        let half = g.width as f64 * g.resolution_m / 2.0;
        let pose = Pose2::new(o[0] + half, o[1] + half, 0.0);
        assert_eq!(worth_sweeping(&all, &camera, &pose, 0.0, 10, 40), None);
        // Only the floor to the robot's left (y above it) is unseen.
        let left = flags(Some((-pi, 0.1)));
        let span = worth_sweeping(&left, &camera, &pose, 0.0, 10, 40).expect("worth it");
        assert!(span.first_rad.max(span.last_rad) > 0.3, "{span:?}");
        assert!(
            span.first_rad.min(span.last_rad) > camera.pan_min_rad + 0.3,
            "{span:?}"
        );
        // Nothing seen: the whole range, starting from the end nearer the head.
        let none = flags(None);
        let span =
            worth_sweeping(&none, &camera, &pose, camera.pan_max_rad, 10, 40).expect("worth it");
        assert_eq!(span.first_rad, camera.pan_max_rad);
        assert_eq!(span.last_rad, camera.pan_min_rad);
    }
}
