//! The operator's zones in the engine (map/zones.rs): set at any time, in effect from the next
//! decision (a path crossing a new keep-out is checked at the next step and replanned), a
//! robot inside a keep-out planned out of it by the shortest way, and a boundary applied to
//! the decision's cells.

use std::collections::VecDeque;

use drivers::Pose2;
use nalgebra::Point2;

use super::{Engine, EngineEvent};
use crate::map::grid::Occupancy;
use crate::map::zones::{self, Zone, ZoneCells, ZoneError, ZoneKind};
use crate::planning::costmap::Traversal;

impl Engine {
    /// Replaces the zones (validated as a set: map/zones.rs `validate`). They take effect at
    /// the next decision; the path being followed is checked against them at the next step.
    pub fn set_zones(&mut self, zones: Vec<Zone>) -> Result<(), ZoneError> {
        zones::validate(&zones)?;
        if zones == self.map.zones {
            return Ok(());
        }
        self.map.zones = zones;
        self.map.zones_version += 1;
        self.map.zones_changed = true;
        self.now.path_check_needed = true;
        let keep_out = self
            .map
            .zones
            .iter()
            .filter(|z| z.kind == ZoneKind::KeepOut)
            .count();
        let boundary = self.map.zones.iter().any(|z| z.kind == ZoneKind::Boundary);
        self.events.push(EngineEvent::ZonesChanged {
            t_s: self.now.now_s,
            keep_out,
            boundary,
        });
        Ok(())
    }

    /// The zones in effect.
    pub fn zones(&self) -> &[Zone] {
        &self.map.zones
    }

    /// How far from a keep-out polygon the planner keeps the robot's centre: the lethal
    /// radius (footprint, a wall's half cell, tracking), plus half a cell diagonal, so that
    /// every point of a passable cell (not only its centre) is that far.
    pub(super) fn zone_margin_m(&self) -> f64 {
        let res = self.map.grid.geometry().resolution_m;
        self.setup.costmap_params.lethal_radius_m + res * std::f64::consts::FRAC_1_SQRT_2
    }

    /// The zones' cells on the grid's current geometry, rebuilt when either changed.
    pub(super) fn refresh_zone_cells(&mut self) {
        let g = *self.map.grid.geometry();
        let cells = &self.map.zone_cells;
        if cells.geometry == g && cells.version == self.map.zones_version {
            return;
        }
        self.map.zone_cells = ZoneCells::build(
            &self.map.zones,
            &g,
            self.zone_margin_m(),
            self.map.zones_version,
        );
    }

    /// Takes the cells outside the boundary and those of keep-outs (unreachable by design)
    /// out of the decision's goals and coverage.
    pub(super) fn apply_boundary(&mut self) {
        if self.map.zones.is_empty() {
            return;
        }
        self.refresh_zone_cells();
        let explorable = &self.map.zone_cells.explorable;
        if self.scratch.cells.geometry() == &self.map.zone_cells.geometry {
            self.scratch.cells.bound(explorable);
        }
    }

    /// The keep-out zones blocked in the costmap, and, when the robot stands in one, the way
    /// out opened: the fewest cells (8-connected, none occupied) to the nearest passable cell
    /// outside every zone.
    pub(super) fn apply_zones_to_costmap(&mut self) {
        if self.map.zones.is_empty() && self.map.zone_cells.keep_out.is_empty() {
            return;
        }
        self.refresh_zone_cells();
        self.scratch.costmap.set_zone_cells(&self.map.zone_cells);
    }

    /// After the costmap's update: the way out of a keep-out zone the robot stands in.
    pub(super) fn open_zone_escape(&mut self, pose: &Pose2) {
        let costmap = &self.scratch.costmap;
        let g = *costmap.geometry();
        let Some(start) = g.index(g.cell_of(pose.position())) else {
            return;
        };
        if !costmap.in_zone(start) {
            return;
        }
        let grid = &self.map.grid;
        let n = g.len();
        let mut parent = vec![usize::MAX; n];
        parent[start] = start;
        let mut queue = VecDeque::from([start]);
        let mut exit = None;
        while let Some(i) = queue.pop_front() {
            if !costmap.in_zone(i) && costmap.traversal(i) != Traversal::Blocked {
                exit = Some(i);
                break;
            }
            let [cx, cy] = g.cell_at(i);
            for (dx, dy) in NEIGHBOURS {
                let Some(k) = g.index([cx + dx, cy + dy]) else {
                    continue;
                };
                if parent[k] != usize::MAX || grid.state_at_index(k) == Occupancy::Occupied {
                    continue;
                }
                parent[k] = i;
                queue.push_back(k);
            }
        }
        let Some(mut at) = exit else { return };
        let mut way = Vec::new();
        while at != start {
            at = parent[at];
            way.push(at);
        }
        self.scratch.costmap.open_cells(&way);
    }

    /// The safety check's distance ahead along the heading before the robot's centre would
    /// come within its radius of a keep-out polygon (beside the walls'): the planner keeps
    /// paths farther, so this only holds a robot that strays off its path towards one.
    /// Infinite without one within `lookahead_m`, and from inside one (its way out).
    pub(super) fn clear_ahead_of_keep_outs_m(&self, pose: &Pose2, lookahead_m: f64) -> f64 {
        if self.map.zones.is_empty() {
            return f64::INFINITY;
        }
        let (cos, sin) = (pose.theta.cos(), pose.theta.sin());
        let steps = (lookahead_m / KEEP_OUT_SAFETY_STEP_M).ceil().max(0.0) as usize;
        (0..=steps)
            .map(|k| k as f64 * KEEP_OUT_SAFETY_STEP_M)
            .find(|&s| {
                let p = Point2::new(pose.x + s * cos, pose.y + s * sin);
                self.enters_keep_out(pose, p)
            })
            .unwrap_or(f64::INFINITY)
    }

    /// Whether the path ahead of `nav` touches a keep-out polygon grown by the footprint.
    pub(super) fn crosses_keep_out(&self, nav: &super::Navigation) -> bool {
        let r = self.setup.spec.radius_m;
        let path = nav.follower.path();
        let start = path.index_at(nav.follower.progress_m());
        path.points()[start..].iter().any(|&p| {
            self.map
                .zones
                .iter()
                .any(|z| z.kind == ZoneKind::KeepOut && z.contains_grown(p, r))
        })
    }

    /// Whether `point` lies in a keep-out polygon grown by the footprint that the robot at
    /// `pose` is not itself inside (grown by the planner's margin): a path that leaves a zone
    /// the robot stands in is its way out, not a way in.
    pub(super) fn enters_keep_out(&self, pose: &Pose2, point: Point2<f64>) -> bool {
        let r = self.setup.spec.radius_m;
        let margin = self.zone_margin_m();
        self.map.zones.iter().any(|z| {
            z.kind == ZoneKind::KeepOut
                && z.contains_grown(point, r)
                && !z.contains_grown(pose.position(), margin)
        })
    }
}

/// The keep-out safety check samples the heading this often, metres.
const KEEP_OUT_SAFETY_STEP_M: f64 = 0.02;

const NEIGHBOURS: [(i64, i64); 8] = [
    (1, 0),
    (-1, 0),
    (0, 1),
    (0, -1),
    (1, 1),
    (1, -1),
    (-1, 1),
    (-1, -1),
];
