//! The engine's map under SLAM (`localization.mode = slam`): each scan goes through
//! `engine::slam::Slam`, and when an optimisation moves the keyframes the map follows.
//!
//! - the seen cells of the view-map, the object tracks and the path being followed move at
//!   once, each with the keyframe nearest to it (`slam::Corrections`);
//! - the occupancy grid is built again from the keyframes' scans at their new poses, a few
//!   keyframes per scan so that no frame waits on it, and replaces the live grid when
//!   complete; until then the live grid goes on as it was.
//!
//! Frontiers, the tour, the costmap and the rooms are derived from the grid at each decision,
//! so they follow it. The blacklist's areas, the goals and viewing positions recorded so far,
//! the trajectory, home, the operator's goal and the heading wanted at the current goal move
//! too; the pan targets of a sweep or a look are relative to the robot, which moved with the
//! map.

use drivers::{LaserScan, Pose2};

use super::{Engine, State};
use crate::config::EngineConfig;
use crate::map::grid::OccupancyGrid;
use crate::slam::{Corrections, Slam};

/// Keyframes placed again per scan while the grid is rebuilt.
const REBUILD_KEYFRAMES_PER_SCAN: usize = 20;
/// A correction under this (half a cell, a third of a degree) leaves the grid as it is.
const REBUILD_MOVE_M: f64 = 0.025;
const REBUILD_TURN_RAD: f64 = 0.006;

#[derive(Debug, Clone)]
pub(super) struct SlamMapping {
    slam: Slam,
    /// Each keyframe's scan, by node.
    keyframe_scans: Vec<LaserScan>,
    rebuild: Option<Rebuild>,
    /// An optimisation moved the map while a rebuild was under way: another is due.
    dirty: bool,
    radius_m: f64,
    pub(super) rebuilds: u64,
    /// Optimisations that moved what is placed in the map.
    pub(super) moves: u64,
}

#[derive(Debug, Clone)]
struct Rebuild {
    grid: OccupancyGrid,
    next: usize,
}

impl SlamMapping {
    pub(super) fn new(config: &EngineConfig) -> Self {
        Self {
            slam: Slam::new(config.slam, config.localization, config.occupancy),
            keyframe_scans: Vec::new(),
            rebuild: None,
            dirty: false,
            radius_m: 0.0,
            rebuilds: 0,
            moves: 0,
        }
    }

    pub(super) fn slam(&self) -> &Slam {
        &self.slam
    }

    /// Places `REBUILD_KEYFRAMES_PER_SCAN` more keyframes into the grid being rebuilt, or
    /// starts one if due; the rebuilt grid once complete.
    fn advance_rebuild(&mut self, template: &OccupancyGrid) -> Option<OccupancyGrid> {
        if self.rebuild.is_none() && std::mem::take(&mut self.dirty) {
            let mut grid = OccupancyGrid::new(*template.params());
            if let Some(start) = self.slam.graph().nodes().first() {
                // As the live grid did at the first scan: the robot's own disc is free.
                let _ = grid.clear_footprint(start.position(), self.radius_m);
            }
            self.rebuild = Some(Rebuild { grid, next: 0 });
        }
        let rebuild = self.rebuild.as_mut()?;
        let nodes = self.slam.graph().nodes();
        let end = (rebuild.next + REBUILD_KEYFRAMES_PER_SCAN).min(self.keyframe_scans.len());
        for i in rebuild.next..end {
            if let Some(pose) = nodes.get(i) {
                // A keyframe the live grid refused is refused here too: left out.
                let _ = rebuild.grid.integrate_scan(&self.keyframe_scans[i], pose);
                // Where the robot went, at the corrected poses (between keyframes: straight).
                rebuild.grid.tread(pose.position());
            }
        }
        rebuild.next = end;
        if end < self.keyframe_scans.len() {
            return None;
        }
        self.rebuilds += 1;
        self.rebuild.take().map(|r| r.grid)
    }
}

impl Engine {
    /// `integrate_scan` under SLAM.
    pub(super) fn integrate_scan_with_slam(&mut self, scan: &LaserScan) {
        let Some(mapping) = self.map.slam.as_mut() else {
            return;
        };
        mapping.radius_m = self.setup.spec.radius_m;
        let step = mapping.slam.add_scan(scan);
        if step.node == Some(mapping.keyframe_scans.len()) {
            mapping.keyframe_scans.push(scan.clone());
        }
        self.map.localizer.observe_odometry(&scan.pose_in_odom);
        self.map
            .localizer
            .set_map_from_odom(mapping.slam.map_from_odom());
        // What the sightings' gates read: without it the covariance grew with every metre of
        // odometry (nothing here matches), and after a kilometre a sighting's gate held the
        // tracks of its label metres away (willow.json: 9 of 40 objects found).
        self.map.localizer.set_covariance(mapping.slam.covariance());
        let moved = mapping
            .slam
            .take_moved_from()
            .map(|before| Corrections::new(&before, mapping.slam.graph().nodes()));
        if let Some(corrections) = moved {
            self.follow_corrections(&corrections);
        }
        let pose = step.pose_in_map;
        self.place_scan(scan, &pose);
        let rebuilt = match self.map.slam.as_mut() {
            Some(mapping) => mapping.advance_rebuild(&self.map.grid),
            None => None,
        };
        if let Some(grid) = rebuilt {
            // The scans since the rebuild began that were not keyframes are not in it; the
            // latest one goes in so the robot's surroundings are current.
            let mut grid = grid;
            let _ = grid.integrate_scan(scan, &pose);
            grid.tread(pose.position());
            self.map.grid.adopt(grid);
            self.map.view.fit(self.map.grid.geometry());
            self.now.path_check_needed = true;
        }
    }

    /// Moves what is placed in the map with the keyframes (see the module's comment).
    fn follow_corrections(&mut self, corrections: &Corrections) {
        if corrections.is_empty() {
            return;
        }
        if let Some(mapping) = self.map.slam.as_mut() {
            mapping.moves += 1;
        }
        self.map.objects.move_tracks(|p| corrections.move_at(p));
        self.map.blacklist.move_areas(|p| corrections.apply(p));
        for k in &mut self.map.keepouts {
            k.center_in_map = corrections.apply(&k.center_in_map);
        }
        for p in &mut self.map.forgotten_trodden {
            *p = corrections.apply(p);
        }
        let move_pose = |pose: &Pose2| {
            let m = corrections.move_at(&pose.position());
            let p = m.compose(pose);
            Pose2::new(p.x, p.y, drivers::wrap_angle(p.theta))
        };
        for goal in &mut self.record.goals {
            goal.candidate.pose = move_pose(&goal.candidate.pose);
        }
        for visit in &mut self.record.visits {
            visit.pose = move_pose(&visit.pose);
        }
        // Home and the operator's goal are places in the building: they move with the map.
        let operator = &mut self.operator;
        for pose in [&mut operator.start, &mut operator.dock]
            .into_iter()
            .flatten()
        {
            *pose = move_pose(pose);
        }
        if let Some(goal) = &mut operator.goal {
            let moved = move_pose(&Pose2::new(goal.x, goal.y, goal.theta.unwrap_or(0.0)));
            (goal.x, goal.y) = (moved.x, moved.y);
            goal.theta = goal.theta.map(|_| moved.theta);
        }
        for point in &mut self.record.trajectory {
            let moved = move_pose(&Pose2::new(point.x, point.y, point.theta));
            (point.x, point.y, point.theta) = (moved.x, moved.y, moved.theta);
        }
        if let State::Navigating(nav) = &mut self.state {
            let robot = self.now.pose.map(|p| p.position()).unwrap_or_default();
            let turn = corrections.move_at(&robot).theta;
            // The heading wanted at the goal turns with the goal, as the path's end moves.
            let goal = nav
                .follower
                .path()
                .points()
                .last()
                .copied()
                .unwrap_or(robot);
            nav.heading_rad =
                drivers::wrap_angle(nav.heading_rad + corrections.move_at(&goal).theta);
            nav.follower.move_path(|p| corrections.apply(p), turn);
            self.now.path_check_needed = true;
        }
        let (m, rad) = corrections.largest();
        if m < REBUILD_MOVE_M && rad < REBUILD_TURN_RAD {
            return;
        }
        let geometry = *self.map.grid.geometry();
        self.map
            .view
            .move_cells(&geometry, |p| corrections.apply(p));
        if let Some(mapping) = self.map.slam.as_mut() {
            mapping.dirty = true;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::decision::scoring::{Candidate, CandidateSource, Dominant};
    use crate::explorer::records::{GoalOutcome, GoalRecord, TrajectoryPoint};
    use crate::localization::LocalizationMode;
    use drivers::RobotSpec;

    #[test]
    fn a_correction_moves_the_recorded_goals_the_dock_and_the_trajectory_with_the_map() {
        let mut config = EngineConfig::default();
        config.localization.mode = LocalizationMode::Slam;
        let weights = config.weights;
        let mut engine = Engine::new(config, RobotSpec::default()).expect("engine");
        engine.record.goals.push(GoalRecord {
            decided_at_s: 1.0,
            candidate: Candidate {
                pose: Pose2::new(5.0, 0.0, 0.0),
                source: CandidateSource::Local,
                obj_cells: 0,
                map_cells: 0,
                travel_m: 5.0,
                s_obj: 0.0,
                s_map: 0.0,
                s_dist: 0.0,
                score: 0.0,
            },
            dominant: Dominant::Frontier,
            weights,
            candidates_evaluated: 1,
            outcome: GoalOutcome::Reached,
        });
        engine.record.trajectory.push(TrajectoryPoint {
            t: 0.0,
            x: 0.0,
            y: 0.0,
            theta: 0.0,
        });
        engine.record.trajectory.push(TrajectoryPoint {
            t: 1.0,
            x: 5.0,
            y: 0.0,
            theta: 0.0,
        });
        // Two keyframes: the first stays, the second (beside the goal) moves 0.2 m in y and
        // turns 0.05 rad.
        let before = [Pose2::new(0.0, 0.0, 0.0), Pose2::new(5.0, 0.0, 0.0)];
        let after = [Pose2::new(0.0, 0.0, 0.0), Pose2::new(5.0, 0.2, 0.05)];
        // The operator's dock beside the second keyframe.
        engine.operator.dock = Some(Pose2::new(5.0, 0.0, 0.0));
        assert_eq!(engine.map_moves(), 0);
        engine.follow_corrections(&Corrections::new(&before, &after));
        let dock = engine.home().expect("the dock");
        assert!(
            dock.distance_to(&Pose2::new(5.0, 0.2, 0.05)) < 1e-9,
            "{dock:?}"
        );
        assert_eq!(engine.map_moves(), 1);
        let goal = engine.goals()[0].candidate.pose;
        assert!(
            goal.distance_to(&Pose2::new(5.0, 0.2, 0.05)) < 1e-9,
            "{goal:?}"
        );
        assert!((goal.theta - 0.05).abs() < 1e-9);
        let t = engine.trajectory();
        assert!(t[0].x.abs() < 1e-9 && t[0].y.abs() < 1e-9);
        assert!((t[1].y - 0.2).abs() < 1e-9 && (t[1].theta - 0.05).abs() < 1e-9);
    }
}
