//! Going to the chosen goal: following the path, the safety checks in front of the footprint,
//! backing off, replanning, and giving up on a goal (which blacklists its area).

use drivers::{ActuatorCommand, LaserScan, Pose2, VelocityCommand};
use nalgebra::Point2;

use super::{
    events, Engine, EngineEvent, GoalOutcome, Navigation, Purpose, State, VisitOutcome,
    ESCAPE_RADIUS_M,
};
use crate::config::Planner;
use crate::map::geometry::Cell;
use crate::map::grid::Occupancy;
use crate::planning::costmap::Traversal;
use crate::planning::follower::{FollowStep, Follower};
use crate::planning::keepout::{Keepout, MAX_KEEPOUTS};
use crate::planning::path::Path;
use crate::planning::straighten::straightened_points;

/// Obstacles within the footprint's width plus this margin count as in the robot's way. Less
/// than the planner's lethal margin (a wall surface is at least 3.5 cm farther than that from
/// any path), or the safety check would veto paths the planner finds, in narrow doors.
pub(super) const SAFETY_MARGIN_M: f64 = 0.015;
/// Forward speed is limited so the robot could stop within this time before an obstacle.
const SAFETY_STOP_TIME_S: f64 = 0.6;
/// Closer than this to an obstacle ahead, forward motion stops.
const SAFETY_STOP_M: f64 = 0.04;
/// Forward motion blocked this long: back off.
const BACKUP_AFTER_S: f64 = 2.5;
const BACKUP_DURATION_S: f64 = 2.0;
const BACKUP_SPEED_M_S: f64 = 0.1;
/// Forgotten trodden cells kept for [`Engine::restore_forgotten_trodden`], the newest.
const MAX_FORGOTTEN_TRODDEN_CELLS: usize = 4096;
/// Times a mission gives its forgotten trodden cells back at most: each try may end with the
/// laser stop holding the robot in the same doorway again.
const MAX_TRODDEN_RESTORES: u64 = 3;
/// How far ahead of the footprint the map-based safety check looks.
const MAP_SAFETY_LOOKAHEAD_M: f64 = 0.5;
/// How far off a trodden path the follower may drive before the map-based stop holds it.
const TRODDEN_TRACKING_M: f64 = 0.02;
/// After a safety stop, follow the path closely for this long.
const PRECISE_FOR_S: f64 = 6.0;

impl Engine {
    pub(super) fn navigate(
        &mut self,
        mut nav: Navigation,
        pose: &Pose2,
    ) -> (State, Vec<ActuatorCommand>) {
        // New zones across the path ahead: replanned, even from inside one (the way out).
        let crosses_new_zone =
            std::mem::take(&mut self.map.zones_changed) && self.crosses_keep_out(&nav);
        if std::mem::take(&mut self.now.path_check_needed) || crosses_new_zone {
            let check = if crosses_new_zone {
                PathCheck::Blocked
            } else {
                self.check_path(&nav, pose)
            };
            match check {
                PathCheck::Fine => {}
                PathCheck::GoalInvalid if nav.purpose == Purpose::Operator => {
                    return self.operator_failed();
                }
                PathCheck::GoalInvalid => {
                    self.goal_failed(&nav, GoalOutcome::Invalidated);
                    return self.next_goal(pose);
                }
                PathCheck::Blocked => match self.replan(&nav, pose) {
                    Some(path) => {
                        nav.best_remaining_m = nav.best_remaining_m.min(path.length_m());
                        self.follow(&mut nav, path);
                    }
                    None => {
                        self.close_passage(&nav);
                        return self.abandon(nav, pose);
                    }
                },
            }
        }
        let remaining = nav.follower.remaining_m();
        if remaining < nav.best_remaining_m - self.setup.config.progress_min_m
            || nav.follower.is_at_position()
        {
            if !nav.follower.is_at_position() || nav.best_remaining_m > 0.0 {
                nav.last_progress_s = self.now.now_s;
            }
            nav.best_remaining_m = nav.best_remaining_m.min(remaining);
        }
        if self.now.now_s - nav.last_progress_s > self.setup.config.progress_timeout_s {
            return self.abandon(nav, pose);
        }
        if let Some(until) = nav.backing_until_s {
            if self.now.now_s < until && self.rear_is_free(pose) {
                let v = VelocityCommand {
                    linear_m_s: -BACKUP_SPEED_M_S,
                    angular_rad_s: 0.0,
                };
                return (State::Navigating(nav), vec![ActuatorCommand::Velocity(v)]);
            }
            nav.backing_until_s = None;
            nav.blocked_since_s = None;
            self.now.path_check_needed = true;
            if let Some(path) = self.replan(&nav, pose) {
                self.follow(&mut nav, path);
            }
        }
        nav.follower
            .set_precise(self.now.now_s < nav.precise_until_s);
        match nav.follower.step(pose) {
            FollowStep::Drive(mut v) => {
                // The latest scan can slip past a wall's very end (no beam hits a corner
                // exactly); the map remembers the corner's cell.
                let clear_m = self
                    .now
                    .clear_ahead_m
                    .min(self.clear_ahead_on_map_m(pose))
                    .min(self.clear_ahead_of_keep_outs_m(pose, MAP_SAFETY_LOOKAHEAD_M));
                let safe_m_s = (clear_m - SAFETY_STOP_M).max(0.0) / SAFETY_STOP_TIME_S;
                if v.linear_m_s > safe_m_s {
                    v.linear_m_s = safe_m_s;
                    if safe_m_s == 0.0 {
                        self.record.stats.safety_stops += u64::from(nav.blocked_since_s.is_none());
                        nav.precise_until_s = self.now.now_s + PRECISE_FOR_S;
                        let since = *nav.blocked_since_s.get_or_insert(self.now.now_s);
                        if self.now.now_s - since > BACKUP_AFTER_S {
                            nav.backing_until_s = Some(self.now.now_s + BACKUP_DURATION_S);
                            self.forget_trodden_ahead(pose);
                        }
                    }
                } else {
                    nav.blocked_since_s = None;
                }
                (State::Navigating(nav), vec![ActuatorCommand::Velocity(v)])
            }
            FollowStep::Arrived => match nav.purpose {
                Purpose::Explore(index) => {
                    self.record.goals[index].outcome = GoalOutcome::Reached;
                    self.events.push(EngineEvent::GoalReached {
                        t_s: self.now.now_s,
                        goal: index,
                    });
                    self.record.stats.goals_reached += 1;
                    self.record.consecutive_failures = 0;
                    self.map.frontier_looks.arrived_at(pose.position());
                    self.start_sweep(index)
                }
                Purpose::Improve(index) => self.start_look(index, pose),
                Purpose::Operator => self.operator_arrived(),
            },
        }
    }

    /// Follows a replanned path to the same goal.
    fn follow(&mut self, nav: &mut Navigation, path: Path) {
        self.record.stats.replans += 1;
        let params = if nav.purpose == Purpose::Operator {
            self.operator_follower_params()
        } else {
            self.setup.follower_params
        };
        nav.follower = Follower::new(params, path, nav.heading_rad);
    }

    fn abandon(&mut self, nav: Navigation, pose: &Pose2) -> (State, Vec<ActuatorCommand>) {
        if nav.purpose == Purpose::Operator {
            return self.operator_failed();
        }
        self.goal_failed(&nav, GoalOutcome::Abandoned);
        let (state, mut commands) = self.next_goal(pose);
        commands.insert(0, ActuatorCommand::Velocity(VelocityCommand::STOP));
        (state, commands)
    }

    /// Records a goal that will not be reached. An exploration goal's area is blacklisted
    /// when abandoned; a viewing position is simply given up.
    fn goal_failed(&mut self, nav: &Navigation, outcome: GoalOutcome) {
        match nav.purpose {
            Purpose::Explore(index) => {
                let goal = &mut self.record.goals[index];
                goal.outcome = outcome;
                let at = goal.candidate.pose.position();
                let t_s = self.now.now_s;
                if outcome == GoalOutcome::Abandoned {
                    self.events
                        .push(EngineEvent::GoalAbandoned { t_s, goal: index });
                    self.blacklist_area(at);
                    self.record.stats.goals_abandoned += 1;
                    self.record.consecutive_failures += 1;
                } else {
                    self.events
                        .push(EngineEvent::GoalInvalidated { t_s, goal: index });
                }
            }
            Purpose::Improve(index) => {
                self.record.visits[index].outcome = VisitOutcome::Unreachable;
                let event = events::visit_done(self.now.now_s, index, &self.record.visits[index]);
                self.events.push(event);
            }
            // Reported by `operator_failed`, which `navigate` calls instead.
            Purpose::Operator => {}
        }
    }

    /// The path ahead crosses a cell the costmap now blocks and no other way to the goal is
    /// left: the first such cell is a gap too narrow for the robot that looked wide enough
    /// from afar. Under the tour it is closed to the planner (planning/keepout.rs), so later
    /// decisions do not send the robot back to it; the paper's planner keeps its old
    /// behaviour, goal by goal.
    pub(super) fn close_passage(&mut self, nav: &Navigation) {
        let config = &self.setup.config;
        if config.selection.is_baseline() || config.planner != Planner::Tour {
            return;
        }
        let path = nav.follower.path();
        let costmap = &self.scratch.costmap;
        let g = *costmap.geometry();
        let ahead = &path.points()[path.index_at(nav.follower.progress_m())..];
        let Some(&at) = ahead.iter().find(|p| {
            g.index(g.cell_of(**p))
                .is_some_and(|i| costmap.traversal(i) == Traversal::Blocked)
        }) else {
            return;
        };
        let keepout = Keepout {
            center_in_map: at,
            radius_m: self.setup.spec.radius_m,
        };
        let keepouts = &mut self.map.keepouts;
        if keepouts.len() >= MAX_KEEPOUTS {
            keepouts.remove(0);
        }
        keepouts.push(keepout);
        self.events.push(EngineEvent::PassageClosed {
            t_s: self.now.now_s,
            x: at.x,
            y: at.y,
            radius_m: keepout.radius_m,
        });
    }

    /// No goal may be placed around `at` any more.
    pub(super) fn blacklist_area(&mut self, at: nalgebra::Point2<f64>) {
        self.map
            .blacklist
            .add(at, self.setup.config.blacklist_radius_m);
        if let Some(&area) = self.map.blacklist.areas().last() {
            self.events.push(EngineEvent::AreaBlacklisted {
                t_s: self.now.now_s,
                area,
            });
        }
    }

    /// The next goal of the current phase.
    pub(super) fn next_goal(&mut self, pose: &Pose2) -> (State, Vec<ActuatorCommand>) {
        if let Some(outcome) = self.now.resume_finish.take() {
            return self.finish(outcome);
        }
        if self.record.exploration_end.is_some() {
            self.improve_next(pose)
        } else {
            self.decide_and_go(pose)
        }
    }

    fn check_path(&self, nav: &Navigation, pose: &Pose2) -> PathCheck {
        let g = *self.map.grid.geometry();
        let lethal = self.setup.costmap_params.lethal_radius_m;
        let goal_clear = self.setup.costmap_params.inflation_radius_m;
        let path = nav.follower.path();
        if let Some(goal) = path.goal() {
            if self.occupied_within(goal, goal_clear) || self.enters_keep_out(pose, goal) {
                return PathCheck::GoalInvalid;
            }
        }
        // Only the stretch ahead matters; the robot itself may be close to something.
        let points = path.points();
        let start = path.index_at(nav.follower.progress_m());
        // A keep-out zone drawn across the path, however far ahead: replanned now.
        if !self.map.zones.is_empty()
            && points[start..]
                .iter()
                .any(|&p| self.enters_keep_out(pose, p))
        {
            return PathCheck::Blocked;
        }
        let mut travelled = 0.0;
        for i in start..points.len() {
            if i > start {
                travelled += (points[i] - points[i - 1]).norm();
            }
            if travelled > 3.0 {
                break;
            }
            // Near the robot the planner may use escape cells (see `ESCAPE_RADIUS_M`): there
            // only a footprint that does not fit blocks the path.
            let near = (points[i] - pose.position()).norm() < ESCAPE_RADIUS_M;
            let radius = if near {
                self.setup.spec.radius_m
            } else {
                lethal
            };
            // Where the robot has been, the planner lets the footprint between occupied cell
            // centres (trodden.rs), and so does this check.
            let radius = if self.is_trodden(points[i]) {
                radius.min(self.setup.costmap_params.trodden_radius_m)
            } else {
                radius
            };
            if self.occupied_within(points[i], radius)
                || self.map.grid.state(g.cell_of(points[i])) == Occupancy::Occupied
            {
                return PathCheck::Blocked;
            }
        }
        PathCheck::Fine
    }

    /// The robot is held where it once passed: what it passed then is no longer there for it
    /// (the map has drifted since, or something moved in). The cells ahead lose their
    /// trodden marks, so the planner holds them to its usual clearance again.
    pub(super) fn forget_trodden_ahead(&mut self, pose: &Pose2) {
        // Where the centre would have to be for the footprint to reach the return that holds
        // it: a disc of the robot's radius about that return, straight ahead. Nothing behind
        // the robot: that is the way it came, and its way back.
        let r = self.setup.spec.radius_m;
        let reach_m = r + self.now.clear_ahead_m.clamp(0.0, r);
        let contact = Point2::new(
            pose.x + reach_m * pose.theta.cos(),
            pose.y + reach_m * pose.theta.sin(),
        );
        let forgotten = self.map.grid.untread_within(contact, r);
        if !forgotten.is_empty() {
            self.record.stats.trodden_forgotten += 1;
            let kept = &mut self.map.forgotten_trodden;
            kept.extend(forgotten);
            if kept.len() > MAX_FORGOTTEN_TRODDEN_CELLS {
                kept.drain(..kept.len() - MAX_FORGOTTEN_TRODDEN_CELLS);
            }
        }
    }

    /// Gives the trodden marks forgotten since the last time back, at most
    /// [`MAX_TRODDEN_RESTORES`] times a mission; whether it did. For a robot that would end
    /// shut in: the marks it forgot where the laser stop held it may have been its only way
    /// out (willow.json seed 2: a doorway the map had drawn 0.5 m wide, forgotten as the
    /// robot tried to leave, ended the mission at 48 % of the floor).
    pub(super) fn restore_forgotten_trodden(&mut self) -> bool {
        if self.map.forgotten_trodden.is_empty()
            || self.record.stats.trodden_restored >= MAX_TRODDEN_RESTORES
        {
            return false;
        }
        let cells = std::mem::take(&mut self.map.forgotten_trodden);
        self.map.grid.retread(&cells);
        self.record.stats.trodden_restored += 1;
        true
    }

    fn is_trodden(&self, p: Point2<f64>) -> bool {
        let g = self.map.grid.geometry();
        g.index(g.cell_of(p))
            .is_some_and(|i| self.map.grid.is_trodden_index(i))
    }

    pub(super) fn occupied_within(&self, p: Point2<f64>, radius_m: f64) -> bool {
        let g = *self.map.grid.geometry();
        let r = nalgebra::Vector2::new(radius_m, radius_m);
        let (lo, hi): (Cell, Cell) = (g.cell_of(p - r), g.cell_of(p + r));
        for cy in lo[1]..=hi[1] {
            for cx in lo[0]..=hi[0] {
                if self.map.grid.state([cx, cy]) == Occupancy::Occupied
                    && (g.center_of([cx, cy]) - p).norm() < radius_m
                {
                    return true;
                }
            }
        }
        false
    }

    /// Like [`clear_ahead_m`] but against the occupancy grid's occupied cells near the robot,
    /// each taken as a disc of half a cell diagonal (a wall's surface lies anywhere in its cell).
    fn clear_ahead_on_map_m(&self, pose: &Pose2) -> f64 {
        let g = *self.map.grid.geometry();
        let half_diagonal_m = g.resolution_m * std::f64::consts::FRAC_1_SQRT_2;
        // Exactly the contact bound, no margin: the planner's squeeze class lets paths pass
        // occupied cell centres at just over this, and the check must not veto them. Where
        // the robot has been, the planner lets it pass them closer (trodden.rs): the check
        // then allows the follower's tracking error inside that, and the laser guards.
        let half_width_m = if self.is_trodden(pose.position()) {
            self.setup.costmap_params.trodden_radius_m - TRODDEN_TRACKING_M
        } else {
            self.setup.spec.radius_m + half_diagonal_m
        };
        let reach_m = half_width_m + MAP_SAFETY_LOOKAHEAD_M;
        let (cos, sin) = (pose.theta.cos(), pose.theta.sin());
        let r = nalgebra::Vector2::new(reach_m, reach_m);
        let (lo, hi) = (
            g.cell_of(pose.position() - r),
            g.cell_of(pose.position() + r),
        );
        let mut clear = f64::INFINITY;
        for cy in lo[1]..=hi[1] {
            for cx in lo[0]..=hi[0] {
                if self.map.grid.state([cx, cy]) != Occupancy::Occupied {
                    continue;
                }
                let c = g.center_of([cx, cy]);
                let (dx, dy) = (c.x - pose.x, c.y - pose.y);
                let (ahead, lateral) = (dx * cos + dy * sin, -dx * sin + dy * cos);
                if let Some(d) = distance_to_contact(ahead, lateral, half_width_m) {
                    clear = clear.min(d);
                }
            }
        }
        clear
    }

    /// Nothing known to be occupied in the strip the footprint would sweep backing off 0.3 m.
    fn rear_is_free(&self, pose: &Pose2) -> bool {
        let back = Point2::new(
            pose.x - 0.3 * pose.theta.cos(),
            pose.y - 0.3 * pose.theta.sin(),
        );
        !self.occupied_within(back, self.setup.spec.radius_m + 0.02)
    }

    fn replan(&mut self, nav: &Navigation, pose: &Pose2) -> Option<Path> {
        let goal = nav.follower.path().goal()?;
        self.prepare_costmap(pose);
        let costmap = &self.scratch.costmap;
        let g = *costmap.geometry();
        if costmap.traversal(g.index(g.cell_of(goal))?) != Traversal::Clear {
            return None;
        }
        self.scratch
            .travel
            .recompute_to(costmap, pose.position(), goal);
        let cells = self.scratch.travel.path_to(goal)?;
        Some(self.path_along(&cells, goal))
    }

    /// The path along the planner's `cells` to `goal`: straightened for the tour
    /// (planning/straighten.rs); the paper's planner and the baselines drive the cells as
    /// they always did, so their missions stay as they were.
    pub(super) fn path_along(&self, cells: &[Cell], goal: Point2<f64>) -> Path {
        let config = &self.setup.config;
        if config.planner == Planner::Tour && !config.selection.is_baseline() {
            Path::from_points(straightened_points(&self.scratch.costmap, cells, goal))
        } else {
            Path::from_cells(self.scratch.costmap.geometry(), cells, goal)
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum PathCheck {
    Fine,
    Blocked,
    GoalInvalid,
}

/// How far the robot can drive straight ahead before its footprint (widened to
/// `half_width_m`) meets a laser return.
pub(super) fn clear_ahead_m(scan: &LaserScan, half_width_m: f64) -> f64 {
    let mount = scan.laser_in_robot.to_isometry();
    let mut clear = f64::INFINITY;
    for (i, &r) in scan.ranges_m.iter().enumerate() {
        let r = r as f64;
        if !(r.is_finite() && r >= scan.range_min_m && r < scan.range_max_m) {
            continue;
        }
        let a = scan.beam_angle_rad(i);
        let p = mount * Point2::new(r * a.cos(), r * a.sin());
        if let Some(d) = distance_to_contact(p.x, p.y, half_width_m) {
            clear = clear.min(d);
        }
    }
    clear
}

/// How far a disc of radius `half_width_m` at the origin drives along +x before its front
/// edge reaches the point (`ahead`, `lateral`) in its frame; `None` if it never does.
fn distance_to_contact(ahead: f64, lateral: f64, half_width_m: f64) -> Option<f64> {
    (ahead > 0.0 && lateral.abs() < half_width_m)
        .then(|| (ahead - (half_width_m * half_width_m - lateral * lateral).sqrt()).max(0.0))
}
