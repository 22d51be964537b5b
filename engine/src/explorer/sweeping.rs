//! Turning on the spot at the start, and the camera sweep at a reached goal.

use drivers::{ActuatorCommand, Pose2, VelocityCommand};

use super::{Engine, EngineEvent, State, Sweep};
use crate::config::SweepPolicy;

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
            let (state, mut commands) = self.decide_and_go(pose);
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
        let sweep = match self.setup.config.sweep {
            SweepPolicy::Always => true,
            SweepPolicy::WhenLooking => looking,
            SweepPolicy::Never => false,
        };
        if !sweep {
            return (
                State::Deciding,
                vec![ActuatorCommand::Velocity(VelocityCommand::STOP)],
            );
        }
        self.record.stats.sweeps += 1;
        self.events.push(EngineEvent::SweepStarted {
            t_s: self.now.now_s,
        });
        let sweep = Sweep {
            to_max: false,
            stage_started_s: self.now.now_s,
        };
        (
            State::Sweeping(sweep),
            vec![
                ActuatorCommand::Velocity(VelocityCommand::STOP),
                ActuatorCommand::Pan {
                    pan_rad: self.setup.spec.camera.pan_min_rad,
                },
            ],
        )
    }

    pub(super) fn sweep(
        &mut self,
        mut sweep: Sweep,
        pose: &Pose2,
    ) -> (State, Vec<ActuatorCommand>) {
        let camera = &self.setup.spec.camera;
        let target = if sweep.to_max {
            camera.pan_max_rad
        } else {
            camera.pan_min_rad
        };
        // A head that never reports reaching its target (hardware fault) must not hold the
        // mission: give each stage twice its nominal time plus a margin.
        let nominal_s = (camera.pan_max_rad - camera.pan_min_rad) / camera.pan_rate_rad_s.max(1e-3);
        let timed_out = self.now.now_s - sweep.stage_started_s > 2.0 * nominal_s + 2.0;
        let there = (self.now.pan_rad - target).abs() < 0.01;
        if !(there || timed_out) {
            return (
                State::Sweeping(sweep),
                vec![ActuatorCommand::Velocity(VelocityCommand::STOP)],
            );
        }
        if !sweep.to_max {
            sweep.to_max = true;
            sweep.stage_started_s = self.now.now_s;
            let cmd = ActuatorCommand::Pan {
                pan_rad: camera.pan_max_rad,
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
