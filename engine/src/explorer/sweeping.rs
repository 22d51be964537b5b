//! Turning on the spot at the start, and the camera sweep at a reached goal.

use drivers::{ActuatorCommand, Pose2, VelocityCommand};

use super::{Engine, EngineEvent, State, Sweep};
use crate::config::SweepPolicy;
use crate::decision::sweep_plan::{pan_sectors, pans_showing, worth_sweeping};

/// How long the head takes to pan over its whole range, nominally.
fn full_pan_s(camera: &drivers::CameraSpec) -> f64 {
    (camera.pan_max_rad - camera.pan_min_rad) / camera.pan_rate_rad_s.max(1e-3)
}

impl Engine {
    pub(super) fn spin(
        &mut self,
        theta: f64,
        turned_rad: f64,
        started_s: f64,
        pose: &Pose2,
    ) -> (State, Vec<ActuatorCommand>) {
        // A base that does not turn (fault) must not hold the mission.
        let limit_s = 3.0 * std::f64::consts::TAU / self.setup.spec.max_angular_rad_s.max(0.1);
        if turned_rad >= std::f64::consts::TAU || self.now.now_s - started_s > limit_s {
            let (state, mut commands) = self.next_goal(pose);
            commands.insert(0, ActuatorCommand::Velocity(VelocityCommand::STOP));
            return (state, commands);
        }
        let v = VelocityCommand {
            linear_m_s: 0.0,
            angular_rad_s: self.setup.spec.max_angular_rad_s,
        };
        (
            State::Spinning {
                last_theta: theta,
                turned_rad,
                started_s,
            },
            vec![ActuatorCommand::Velocity(v)],
        )
    }

    pub(super) fn start_sweep(&mut self, goal_index: usize) -> (State, Vec<ActuatorCommand>) {
        // The baselines differ from the paper's method in goal selection only: they sweep at
        // every goal as it does.
        let looking = self.record.goals[goal_index].weights.lambda_obj > 0.0
            || self.setup.config.selection.is_baseline();
        let policy = self.setup.config.sweep_policy();
        let (pan_min_rad, pan_max_rad) = {
            let camera = &self.setup.spec.camera;
            (camera.pan_min_rad, camera.pan_max_rad)
        };
        let pans_rad = match policy {
            SweepPolicy::Always => Some([pan_min_rad, pan_max_rad]),
            SweepPolicy::WhenLooking if looking => Some([pan_min_rad, pan_max_rad]),
            SweepPolicy::WhereGaining if looking => self.gaining_pans(goal_index),
            _ => None,
        };
        let Some(pans_rad) = pans_rad else {
            return (
                State::Deciding,
                vec![ActuatorCommand::Velocity(VelocityCommand::STOP)],
            );
        };
        self.record.stats.sweeps += 1;
        self.events.push(EngineEvent::SweepStarted {
            t_s: self.now.now_s,
        });
        let sweep = Sweep {
            pans_rad,
            second: false,
            stage_started_s: self.now.now_s,
        };
        (
            State::Sweeping(sweep),
            vec![
                ActuatorCommand::Velocity(VelocityCommand::STOP),
                ActuatorCommand::Pan {
                    pan_rad: pans_rad[0],
                },
            ],
        )
    }

    /// Under `where-gaining`, the head scans side to side while the robot drives to an
    /// exploration goal: the camera sees both sides of a corridor and into the rooms it
    /// passes, so fewer goals need a sweep. A pan command when the head reaches one end (or
    /// has taken twice its nominal time, a head that never gets there must not stop it).
    pub(super) fn look_while_driving(&mut self) -> Option<ActuatorCommand> {
        if self.setup.config.sweep_policy() != SweepPolicy::WhereGaining {
            return None;
        }
        let camera = &self.setup.spec.camera;
        let nominal_s = full_pan_s(camera);
        // Looked at again at most every half second: a head held on one pan is not sent it
        // again every step.
        let there = (self.now.pan_rad - self.now.scan_target_rad).abs() < 0.05
            && self.now.now_s - self.now.scan_started_s > 0.5;
        let late = self.now.now_s - self.now.scan_started_s > 2.0 * nominal_s + 1.0;
        if !(there || late) {
            return None;
        }
        let (lo, hi) = self
            .unseen_pan_span()
            .unwrap_or((camera.pan_min_rad, camera.pan_max_rad));
        let next = if (self.now.pan_rad - lo).abs() > (self.now.pan_rad - hi).abs() {
            lo
        } else {
            hi
        };
        let same = (next - self.now.scan_target_rad).abs() < 1e-9;
        self.now.scan_target_rad = next;
        self.now.scan_started_s = self.now.now_s;
        (!same).then_some(ActuatorCommand::Pan { pan_rad: next })
    }

    /// The part of the pan range that still shows unseen floor from where the robot stands,
    /// on the cells as they are now; `None` when no part is worth the time.
    fn gaining_pans(&mut self, goal_index: usize) -> Option<[f64; 2]> {
        let pose = self
            .now
            .pose
            .unwrap_or(self.record.goals[goal_index].candidate.pose);
        self.scratch
            .cells
            .rebuild(&self.map.grid, Some(&self.map.view), &self.map.blacklist);
        self.apply_boundary();
        let res = self.map.grid.geometry().resolution_m;
        let total_cells = (self.setup.config.tour.sweep_min_gain_m2 / (res * res)).ceil() as usize;
        let span = worth_sweeping(
            &self.scratch.cells,
            &self.setup.spec.camera,
            &pose,
            self.now.pan_rad,
            total_cells.div_ceil(4),
            total_cells,
        )?;
        Some([span.first_rad, span.last_rad])
    }

    pub(super) fn sweep(
        &mut self,
        mut sweep: Sweep,
        pose: &Pose2,
    ) -> (State, Vec<ActuatorCommand>) {
        let camera = &self.setup.spec.camera;
        let target = sweep.pans_rad[usize::from(sweep.second)];
        // A head that never reports reaching its target (hardware fault) must not hold the
        // mission: give each stage twice its nominal time plus a margin.
        let nominal_s = full_pan_s(camera);
        let timed_out = self.now.now_s - sweep.stage_started_s > 2.0 * nominal_s + 2.0;
        let there = (self.now.pan_rad - target).abs() < 0.01;
        if !(there || timed_out) {
            return (
                State::Sweeping(sweep),
                vec![ActuatorCommand::Velocity(VelocityCommand::STOP)],
            );
        }
        if !sweep.second {
            sweep.second = true;
            sweep.stage_started_s = self.now.now_s;
            let cmd = ActuatorCommand::Pan {
                pan_rad: sweep.pans_rad[1],
            };
            return (State::Sweeping(sweep), vec![cmd]);
        }
        self.events.push(EngineEvent::SweepDone {
            t_s: self.now.now_s,
        });
        // Look ahead again while driving to the next goal.
        let (state, mut commands) = self.decide_and_go(pose);
        commands.insert(0, ActuatorCommand::Pan { pan_rad: 0.0 });
        (state, commands)
    }
}

/// Unseen free cells a sector must show for the head to scan over it while driving.
const DRIVE_SECTOR_MIN_CELLS: usize = 6;

impl Engine {
    /// The pans whose view shows unseen free floor from where the robot is, by rays over the
    /// grid and the view-map in sectors half the field of view wide; `None` when none does.
    fn unseen_pan_span(&self) -> Option<(f64, f64)> {
        let pose = self.now.pose?;
        let camera = &self.setup.spec.camera;
        let grid = &self.map.grid;
        let view = &self.map.view;
        let g = *grid.geometry();
        let (lo, width, sectors) = pan_sectors(camera);
        let ray_step_rad = (2.0 * g.resolution_m / camera.perception_max_m).max(1e-3);
        let rays = ((width / ray_step_rad).ceil() as usize).clamp(1, 64);
        let step_m = g.resolution_m * 0.7;
        let mut gaining: Option<(f64, f64)> = None;
        for s in 0..sectors {
            let from = lo + s as f64 * width;
            let mut unseen = 0usize;
            for r in 0..rays {
                let bearing = pose.theta + from + (r as f64 + 0.5) * width / rays as f64;
                let (dx, dy) = (bearing.cos(), bearing.sin());
                let mut last = usize::MAX;
                let mut d = 0.0;
                while d <= camera.perception_max_m {
                    let p = nalgebra::Point2::new(pose.x + d * dx, pose.y + d * dy);
                    let Some(i) = g.index(g.cell_of(p)) else {
                        break;
                    };
                    d += step_m;
                    if i == last {
                        continue;
                    }
                    last = i;
                    if grid.state_at_index(i) != crate::map::grid::Occupancy::Free {
                        break;
                    }
                    if d >= camera.perception_min_m && !view.is_seen_index(i) {
                        unseen += 1;
                    }
                }
            }
            if unseen >= DRIVE_SECTOR_MIN_CELLS {
                gaining = Some(match gaining {
                    None => (from, from + width),
                    Some((a, _)) => (a, from + width),
                });
            }
        }
        let (a, b) = gaining?;
        Some(pans_showing(camera, a, b))
    }
}
