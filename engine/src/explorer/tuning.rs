//! The operator's parameters on a running engine (`parameters.rs`): read together, changed
//! together (all of a change or none of it), in force from the next decision on: the
//! coverage goal and the sweep policy are read there, and a goal's path follower takes the
//! speed limits when the goal is chosen.

use super::{Engine, EngineError};
use crate::parameters::{ParameterChanges, ParameterLimits, Parameters};

impl Engine {
    pub fn parameters(&self) -> Parameters {
        let setup = &self.setup;
        Parameters {
            camera_coverage_goal: setup.config.camera_coverage_goal,
            sweep_policy: setup.config.sweep,
            max_linear_m_s: setup.follower_params.max_linear_m_s,
            max_angular_rad_s: setup.follower_params.max_angular_rad_s,
            perception_min_m: setup.spec.camera.perception_min_m,
            perception_max_m: setup.spec.camera.perception_max_m,
        }
    }

    /// What the robot allows the parameters to be.
    pub fn parameter_limits(&self) -> &ParameterLimits {
        &self.setup.limits
    }

    /// Applies `changes`, all or none; `Err` names the first value out of range.
    pub fn set_parameters(
        &mut self,
        changes: &ParameterChanges,
    ) -> Result<Parameters, EngineError> {
        let next = self
            .setup
            .limits
            .apply(&self.parameters(), changes)
            .map_err(EngineError::Config)?;
        let setup = &mut self.setup;
        setup.config.camera_coverage_goal = next.camera_coverage_goal;
        setup.config.sweep = next.sweep_policy;
        setup.follower_params.max_linear_m_s = next.max_linear_m_s;
        setup.follower_params.max_angular_rad_s = next.max_angular_rad_s;
        // The view-map marks, the gains count and the tracks expect detections within this.
        setup.spec.camera.perception_min_m = next.perception_min_m;
        setup.spec.camera.perception_max_m = next.perception_max_m;
        Ok(next)
    }
}

#[cfg(test)]
mod tests {
    use drivers::RobotSpec;

    use super::*;
    use crate::config::{EngineConfig, SweepPolicy};

    #[test]
    fn a_refused_change_leaves_every_parameter_as_it_was() {
        let mut engine = Engine::new(EngineConfig::default(), RobotSpec::default()).unwrap();
        let before = engine.parameters();
        let changes = ParameterChanges {
            camera_coverage_goal: Some(0.8),
            max_linear_m_s: Some(9.0),
            ..Default::default()
        };
        let error = engine.set_parameters(&changes).unwrap_err().to_string();
        assert!(error.contains("max_linear_m_s"), "{error}");
        assert_eq!(engine.parameters(), before);
    }

    #[test]
    fn an_accepted_change_is_what_the_engine_then_uses() {
        let mut engine = Engine::new(EngineConfig::default(), RobotSpec::default()).unwrap();
        let changes = ParameterChanges {
            camera_coverage_goal: Some(0.8),
            sweep_policy: Some(SweepPolicy::Never),
            max_linear_m_s: Some(0.2),
            perception_max_m: Some(2.0),
            ..Default::default()
        };
        let after = engine.set_parameters(&changes).unwrap();
        assert_eq!(engine.parameters(), after);
        assert_eq!(engine.config().camera_coverage_goal, 0.8);
        assert_eq!(engine.config().sweep_policy(), SweepPolicy::Never);
        assert_eq!(engine.setup.follower_params.max_linear_m_s, 0.2);
        assert_eq!(engine.setup.spec.camera.perception_max_m, 2.0);
    }
}
