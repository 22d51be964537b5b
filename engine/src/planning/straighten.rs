//! Straightens the planner's cell path. An 8-connected Dijkstra path zigzags between straight
//! and diagonal steps wherever it runs at another angle, and wanders with the costmap's
//! proximity band: the follower slows for every kink (a third of a 1,000 m² mission's driving
//! time was below cruising speed for heading errors), and the zigzag is up to 8 % longer
//! than the straight line. Each stretch is replaced by the longest straight segment ahead
//! that comes no closer to an obstacle than the stretch it replaces did, the post-smoothing
//! of grid planners (as in Theta*'s "A* with post-smoothing" baseline).
//!
//! The result is dense again (a point per cell length), so what walks a path's points (the
//! safety check ahead, the passage closing) sees every cell it crosses.

use nalgebra::Point2;

use crate::map::geometry::Cell;
use crate::map::raycast;
use crate::planning::costmap::{Costmap, Traversal};

/// A straight segment replaces at most this many cells of the original path (4 m at 5 cm),
/// which bounds the work per waypoint and keeps the path near the planner's.
const MAX_SHORTCUT_CELLS: usize = 80;

/// Clearance rounding: a segment's cells may be this much less clear than the stretch's
/// least clear cell (clearances are cell-centre distances, in steps of a few millimetres).
const CLEARANCE_SLACK_M: f64 = 1e-4;

/// The path of `cells` (start first, the planner's) as dense points, straightened where the
/// costmap allows; the last point is `goal`. Cells outside the costmap are kept as they are.
pub fn straightened_points(
    costmap: &Costmap,
    cells: &[Cell],
    goal: Point2<f64>,
) -> Vec<Point2<f64>> {
    let g = *costmap.geometry();
    let waypoints = waypoints(costmap, cells);
    let mut points = Vec::with_capacity(cells.len());
    let mut at: Option<Point2<f64>> = None;
    for &k in &waypoints {
        let p = g.center_of(cells[k]);
        if let Some(a) = at {
            let steps = ((p - a).norm() / g.resolution_m).ceil().max(1.0) as usize;
            for s in 1..=steps {
                points.push(a + (p - a) * (s as f64 / steps as f64));
            }
        } else {
            points.push(p);
        }
        at = Some(p);
    }
    match points.last_mut() {
        Some(last) => *last = goal,
        None => points.push(goal),
    }
    points
}

/// Indices into `cells` of the straightened path's corners, first and last included.
fn waypoints(costmap: &Costmap, cells: &[Cell]) -> Vec<usize> {
    let Some(last) = cells.len().checked_sub(1) else {
        return Vec::new();
    };
    let clearance = |c: Cell| costmap.geometry().index(c).map(|i| costmap.clearance_m(i));
    let mut corners = vec![0];
    let mut from = 0;
    while from < last {
        let mut reach = from + 1;
        // The least clear cell of the stretch from..=j, as j grows.
        let mut least = clearance(cells[from])
            .unwrap_or(f64::NEG_INFINITY)
            .min(clearance(cells[from + 1]).unwrap_or(f64::NEG_INFINITY));
        for j in from + 2..=last.min(from + MAX_SHORTCUT_CELLS) {
            let Some(c) = clearance(cells[j]) else {
                break;
            };
            least = least.min(c);
            if !segment_is_as_clear(costmap, cells[from], cells[j], least) {
                break;
            }
            reach = j;
        }
        corners.push(reach);
        from = reach;
    }
    corners
}

/// Every cell the segment between the two cells' centres crosses is passable and at least
/// `least_m` from obstacles.
fn segment_is_as_clear(costmap: &Costmap, a: Cell, b: Cell, least_m: f64) -> bool {
    let g = *costmap.geometry();
    let mut clear = true;
    let mut reached_end = false;
    raycast::walk(&g, g.center_of(a), g.center_of(b), |i, _, last| {
        clear = costmap.traversal(i) != Traversal::Blocked
            && costmap.clearance_m(i) >= least_m - CLEARANCE_SLACK_M;
        reached_end = last;
        clear
    });
    clear && reached_end
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning::costmap::CostmapParams;
    use crate::planning::travel::TravelMap;
    use crate::testgrid::TestGrid;

    fn room(rows: &[&str]) -> Costmap {
        Costmap::build(
            &TestGrid::from_ascii(0.05, rows).to_occupancy(),
            CostmapParams::for_robot(0.2),
        )
    }

    fn length(points: &[Point2<f64>]) -> f64 {
        points.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
    }

    /// Least clearance of the path's points.
    fn least_clearance(costmap: &Costmap, points: &[Point2<f64>]) -> f64 {
        let g = costmap.geometry();
        points
            .iter()
            .filter_map(|p| g.index(g.cell_of(*p)))
            .map(|i| costmap.clearance_m(i))
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn a_diagonal_zigzag_in_open_space_becomes_one_straight_line() {
        let rows = vec![format!("#{}#", ".".repeat(78)); 60];
        let refs: Vec<&str> = rows.iter().map(String::as_str).collect();
        let costmap = room(&refs);
        let g = *costmap.geometry();
        let (start, goal) = (g.center_of([20, 20]), g.center_of([50, 32]));
        let travel = TravelMap::compute(&costmap, start);
        let cells = travel.path_to(goal).expect("reachable");
        let points = straightened_points(&costmap, &cells, goal);
        let straight = (goal - start).norm();
        let raw: Vec<Point2<f64>> = cells.iter().map(|&c| g.center_of(c)).collect();
        assert!(length(&raw) > straight * 1.03, "the raw path zigzags");
        assert!(
            length(&points) <= straight + 1e-9,
            "{} > {straight}",
            length(&points)
        );
        // Dense: no gap longer than a cell.
        assert!(points
            .windows(2)
            .all(|w| (w[1] - w[0]).norm() <= g.resolution_m + 1e-9));
        assert_eq!(*points.last().unwrap(), goal);
    }

    /// A corridor that turns a corner: the straightened path cuts the corner but comes no
    /// closer to the walls than the planner's own path did.
    #[test]
    fn a_corner_is_cut_no_closer_to_the_walls_than_the_planners_path() {
        let mut rows: Vec<String> = vec!["#".repeat(60)];
        rows.extend((0..20).map(|_| format!("#{}{}", ".".repeat(20), "#".repeat(39))));
        rows.extend((0..20).map(|_| format!("#{}#", ".".repeat(58))));
        rows.push("#".repeat(60));
        let refs: Vec<&str> = rows.iter().map(String::as_str).collect();
        let costmap = room(&refs);
        let g = *costmap.geometry();
        // Rows are drawn top first: the vertical leg is at the top, the horizontal at the
        // bottom.
        let (start, goal) = (g.center_of([10, 34]), g.center_of([47, 10]));
        let travel = TravelMap::compute(&costmap, start);
        let cells = travel.path_to(goal).expect("reachable");
        let raw: Vec<Point2<f64>> = cells.iter().map(|&c| g.center_of(c)).collect();
        let points = straightened_points(&costmap, &cells, goal);
        assert!(length(&points) < length(&raw) - 0.05);
        assert!(
            least_clearance(&costmap, &points) >= least_clearance(&costmap, &raw) - 1e-3,
            "{} < {}",
            least_clearance(&costmap, &points),
            least_clearance(&costmap, &raw)
        );
        for p in &points {
            let i = g.index(g.cell_of(*p)).expect("inside");
            assert_ne!(costmap.traversal(i), Traversal::Blocked);
        }
    }

    #[test]
    fn a_path_of_one_or_no_cells_is_the_goal() {
        let costmap = room(&["#....#", "#....#", "#....#"]);
        let g = *costmap.geometry();
        let goal = g.center_of([2, 1]);
        assert_eq!(straightened_points(&costmap, &[], goal), vec![goal]);
        assert_eq!(straightened_points(&costmap, &[[2, 1]], goal), vec![goal]);
    }
}
