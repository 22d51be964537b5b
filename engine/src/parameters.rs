//! The parameters an operator tunes during a mission (issue 22), each with its unit, range
//! and a one-line explanation, so that the page, the API and the docs describe them from one
//! place. The engine applies a change at its next decision (`explorer/tuning.rs`).
//!
//! Ranges depend on the robot: no speed above what its spec allows (the drivers clamp there
//! anyway), no perception band wider than its camera's: the operator can ask the engine to
//! trust a narrower band, not give the camera a longer reach.

use drivers::RobotSpec;
use serde::{Deserialize, Serialize};

use crate::config::SweepPolicy;

/// The lowest coverage goal accepted: below it the mission would end with most of the floor
/// unseen, which no operator means.
pub const MIN_COVERAGE_GOAL: f64 = 0.5;
/// The slowest speed limits accepted: slower and a goal's progress timeout gives up on it.
pub const MIN_LINEAR_M_S: f64 = 0.05;
pub const MIN_ANGULAR_RAD_S: f64 = 0.1;
/// The narrowest perception band accepted, metres.
pub const MIN_BAND_M: f64 = 0.5;

/// The tunable parameters' values, all of them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Parameters {
    pub camera_coverage_goal: f64,
    pub sweep_policy: SweepPolicy,
    pub max_linear_m_s: f64,
    pub max_angular_rad_s: f64,
    pub perception_min_m: f64,
    pub perception_max_m: f64,
}

/// A change of some of them; the others stay as they are.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterChanges {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub camera_coverage_goal: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sweep_policy: Option<SweepPolicy>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_linear_m_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_angular_rad_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub perception_min_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub perception_max_m: Option<f64>,
}

impl ParameterChanges {
    pub fn is_empty(&self) -> bool {
        *self == Self::default()
    }
}

/// How a parameter is given.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ParameterKind {
    Number { min: f64, max: f64, step: f64 },
    Choice { choices: Vec<&'static str> },
}

/// One parameter as the page shows it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParameterInfo {
    pub name: &'static str,
    pub title: &'static str,
    /// SI unit, `""` for a fraction or a choice.
    pub unit: &'static str,
    #[serde(flatten)]
    pub kind: ParameterKind,
    pub explanation: &'static str,
}

/// What the robot allows: the upper bounds of the speeds and the camera's band.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParameterLimits {
    pub max_linear_m_s: f64,
    pub max_angular_rad_s: f64,
    pub perception_min_m: f64,
    pub perception_max_m: f64,
}

impl ParameterLimits {
    pub fn of(spec: &RobotSpec) -> Self {
        Self {
            max_linear_m_s: spec.max_linear_m_s,
            max_angular_rad_s: spec.max_angular_rad_s,
            perception_min_m: spec.camera.perception_min_m,
            perception_max_m: spec.camera.perception_max_m,
        }
    }

    /// The parameters, in the order the page lists them.
    pub fn infos(&self) -> Vec<ParameterInfo> {
        let number = |min: f64, max: f64, step: f64| ParameterKind::Number { min, max, step };
        vec![
            ParameterInfo {
                name: "camera_coverage_goal",
                title: "Coverage goal",
                unit: "",
                kind: number(MIN_COVERAGE_GOAL, 1.0, 0.01),
                explanation: "Exploration ends when the camera has seen this share of the known free floor (paper: 0.95).",
            },
            ParameterInfo {
                name: "sweep_policy",
                title: "Camera sweep",
                unit: "",
                kind: ParameterKind::Choice {
                    choices: vec!["auto", "where-gaining", "when-looking", "always", "never"],
                },
                explanation: "When the camera sweeps at a reached goal: where it still gains unseen floor, at camera goals, always or never.",
            },
            ParameterInfo {
                name: "max_linear_m_s",
                title: "Speed limit",
                unit: "m/s",
                kind: number(MIN_LINEAR_M_S.min(self.max_linear_m_s), self.max_linear_m_s, 0.01),
                explanation: "The fastest the robot drives to a goal; slower sees more per metre and stops shorter.",
            },
            ParameterInfo {
                name: "max_angular_rad_s",
                title: "Turn rate limit",
                unit: "rad/s",
                kind: number(MIN_ANGULAR_RAD_S.min(self.max_angular_rad_s), self.max_angular_rad_s, 0.05),
                explanation: "The fastest the robot turns; slower blurs fewer images.",
            },
            ParameterInfo {
                name: "perception_min_m",
                title: "Perception band, near",
                unit: "m",
                kind: number(self.perception_min_m, self.perception_max_m, 0.05),
                explanation: "Floor and objects nearer than this do not count as seen by the camera.",
            },
            ParameterInfo {
                name: "perception_max_m",
                title: "Perception band, far",
                unit: "m",
                kind: number(self.perception_min_m, self.perception_max_m, 0.05),
                explanation: "Floor and objects farther than this do not count as seen: narrow it where the recogniser is unreliable far away.",
            },
        ]
    }

    /// `current` with `changes` applied, or the first change out of range, named.
    pub fn apply(
        &self,
        current: &Parameters,
        changes: &ParameterChanges,
    ) -> Result<Parameters, String> {
        let mut next = *current;
        let ranged = |name: &str, value: f64, min: f64, max: f64| {
            if value.is_finite() && (min..=max).contains(&value) {
                Ok(value)
            } else {
                Err(format!("{name} must be in [{min}, {max}], got {value}"))
            }
        };
        if let Some(v) = changes.camera_coverage_goal {
            next.camera_coverage_goal = ranged("camera_coverage_goal", v, MIN_COVERAGE_GOAL, 1.0)?;
        }
        if let Some(v) = changes.sweep_policy {
            next.sweep_policy = v;
        }
        if let Some(v) = changes.max_linear_m_s {
            let min = MIN_LINEAR_M_S.min(self.max_linear_m_s);
            next.max_linear_m_s = ranged("max_linear_m_s", v, min, self.max_linear_m_s)?;
        }
        if let Some(v) = changes.max_angular_rad_s {
            let min = MIN_ANGULAR_RAD_S.min(self.max_angular_rad_s);
            next.max_angular_rad_s = ranged("max_angular_rad_s", v, min, self.max_angular_rad_s)?;
        }
        let (lo, hi) = (self.perception_min_m, self.perception_max_m);
        if let Some(v) = changes.perception_min_m {
            next.perception_min_m = ranged("perception_min_m", v, lo, hi)?;
        }
        if let Some(v) = changes.perception_max_m {
            next.perception_max_m = ranged("perception_max_m", v, lo, hi)?;
        }
        let band_m = next.perception_max_m - next.perception_min_m;
        if band_m < MIN_BAND_M.min(hi - lo) {
            return Err(format!(
                "perception band: perception_max_m - perception_min_m must be at least {} m, got {band_m:.2} m",
                MIN_BAND_M.min(hi - lo)
            ));
        }
        Ok(next)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> ParameterLimits {
        ParameterLimits::of(&RobotSpec::default())
    }

    fn current() -> Parameters {
        Parameters {
            camera_coverage_goal: 0.95,
            sweep_policy: SweepPolicy::Auto,
            max_linear_m_s: 0.4,
            max_angular_rad_s: 1.0,
            perception_min_m: 0.5,
            perception_max_m: 3.0,
        }
    }

    #[test]
    fn a_change_in_range_is_applied_and_the_rest_kept() {
        let changes = ParameterChanges {
            camera_coverage_goal: Some(0.9),
            max_linear_m_s: Some(0.25),
            ..Default::default()
        };
        let next = limits().apply(&current(), &changes).unwrap();
        assert_eq!(next.camera_coverage_goal, 0.9);
        assert_eq!(next.max_linear_m_s, 0.25);
        assert_eq!(next.perception_max_m, 3.0);
    }

    #[test]
    fn out_of_range_values_are_refused_by_name() {
        for (changes, name) in [
            (
                ParameterChanges {
                    max_linear_m_s: Some(0.6),
                    ..Default::default()
                },
                "max_linear_m_s",
            ),
            (
                ParameterChanges {
                    camera_coverage_goal: Some(f64::NAN),
                    ..Default::default()
                },
                "camera_coverage_goal",
            ),
            (
                ParameterChanges {
                    perception_max_m: Some(3.5),
                    ..Default::default()
                },
                "perception_max_m",
            ),
            (
                ParameterChanges {
                    perception_min_m: Some(2.8),
                    ..Default::default()
                },
                "perception band",
            ),
        ] {
            let error = limits().apply(&current(), &changes).unwrap_err();
            assert!(error.starts_with(name), "{error}");
        }
    }

    #[test]
    fn every_parameter_has_a_description_and_the_ranges_hold_the_defaults() {
        let infos = limits().infos();
        assert_eq!(infos.len(), 6);
        let values = current();
        for info in &infos {
            assert!(!info.explanation.is_empty() && !info.title.is_empty());
            let value = match info.name {
                "camera_coverage_goal" => values.camera_coverage_goal,
                "max_linear_m_s" => values.max_linear_m_s,
                "max_angular_rad_s" => values.max_angular_rad_s,
                "perception_min_m" => values.perception_min_m,
                "perception_max_m" => values.perception_max_m,
                _ => continue,
            };
            let ParameterKind::Number { min, max, .. } = info.kind else {
                panic!("{} is a number", info.name);
            };
            assert!((min..=max).contains(&value), "{}", info.name);
        }
    }
}
