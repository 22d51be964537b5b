//! Checking configuration values, one rule per field: an error names the section, the
//! field, the rule and the bad value (`hardware config: backoff.max_s must be positive and
//! finite, got -1`). Shared by every driver's configuration.

/// A bad setting.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{section}: {field} must be {rule}, got {value}")]
pub struct FieldError {
    /// `hardware config`, `rosbridge config`, `camera`.
    pub section: &'static str,
    pub field: &'static str,
    pub rule: &'static str,
    pub value: String,
}

impl FieldError {
    pub fn new(
        section: &'static str,
        field: &'static str,
        rule: &'static str,
        value: impl std::fmt::Display,
    ) -> Self {
        Self {
            section,
            field,
            rule,
            value: value.to_string(),
        }
    }
}

/// `Ok` when `ok` holds and `value` is finite.
pub fn check(
    section: &'static str,
    field: &'static str,
    value: f64,
    rule: &'static str,
    ok: bool,
) -> Result<(), FieldError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(FieldError::new(section, field, rule, value))
    }
}

/// `Ok` when every number of `pose` is finite.
pub fn check_pose(
    section: &'static str,
    field: &'static str,
    pose: &crate::types::Pose2,
) -> Result<(), FieldError> {
    if pose.is_finite() {
        Ok(())
    } else {
        Err(FieldError::new(
            section,
            field,
            "finite",
            format!("{{x: {}, y: {}, theta: {}}}", pose.x, pose.y, pose.theta),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_section_field_rule_and_value() {
        let e = check("hardware config", "backoff.max_s", -1.0, "positive", false).unwrap_err();
        assert_eq!(
            e.to_string(),
            "hardware config: backoff.max_s must be positive, got -1"
        );
        assert!(check("s", "f", f64::NAN, "finite", true).is_err());
        assert!(check("s", "f", 1.0, "positive", true).is_ok());
        let p = crate::types::Pose2::new(0.0, f64::INFINITY, 0.0);
        let e = check_pose("camera", "head_in_robot", &p)
            .unwrap_err()
            .to_string();
        assert!(e.contains("head_in_robot") && e.contains("inf"), "{e}");
    }
}
