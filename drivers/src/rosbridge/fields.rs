//! Reading fields of a ROS message in rosbridge's JSON by dotted path, with errors that
//! name the message type and the field, so an operator can tell which publisher is wrong.

use serde_json::Value;

/// Why a message could not be decoded.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{msg_type}: field `{field}` {problem}")]
pub struct DecodeError {
    pub msg_type: &'static str,
    pub field: String,
    pub problem: String,
}

/// Field reader for one message type.
#[derive(Debug, Clone, Copy)]
pub struct Fields {
    pub msg_type: &'static str,
}

impl Fields {
    pub fn error(&self, field: &str, problem: impl Into<String>) -> DecodeError {
        DecodeError {
            msg_type: self.msg_type,
            field: field.into(),
            problem: problem.into(),
        }
    }

    /// The value at `path` (`a.b.c`), or an error naming the path.
    pub fn get<'v>(&self, root: &'v Value, path: &str) -> Result<&'v Value, DecodeError> {
        path.split('.')
            .try_fold(root, |v, key| v.get(key))
            .ok_or_else(|| self.error(path, "is missing"))
    }

    /// A finite number at `path`.
    pub fn num(&self, root: &Value, path: &str) -> Result<f64, DecodeError> {
        match self.get(root, path)? {
            Value::Number(n) => n
                .as_f64()
                .filter(|x| x.is_finite())
                .ok_or_else(|| self.error(path, "is not a finite number")),
            Value::Null => Err(self.error(path, "is null (NaN or infinite)")),
            _ => Err(self.error(path, "is not a number")),
        }
    }

    pub fn string<'v>(&self, root: &'v Value, path: &str) -> Result<&'v str, DecodeError> {
        self.get(root, path)?
            .as_str()
            .ok_or_else(|| self.error(path, "is not a string"))
    }

    pub fn array<'v>(&self, root: &'v Value, path: &str) -> Result<&'v [Value], DecodeError> {
        self.get(root, path)?
            .as_array()
            .map(Vec::as_slice)
            .ok_or_else(|| self.error(path, "is not an array"))
    }

    /// A `builtin_interfaces/Time` or ROS 1 `time` at `path`, in seconds: `{sec, nanosec}`
    /// (ROS 2) or `{secs, nsecs}` (ROS 1).
    pub fn stamp_s(&self, root: &Value, path: &str) -> Result<f64, DecodeError> {
        let stamp = self.get(root, path)?;
        let (secs, nsecs) = if stamp.get("sec").is_some() {
            ("sec", "nanosec")
        } else {
            ("secs", "nsecs")
        };
        let s = self.num(root, &format!("{path}.{secs}"))?;
        let ns = self.num(root, &format!("{path}.{nsecs}"))?;
        if s < 0.0 || !(0.0..1e9).contains(&ns) {
            return Err(self.error(path, format!("is out of range ({s} s, {ns} ns)")));
        }
        Ok(s + ns * 1e-9)
    }

    /// Heading (yaw, about +z) of the quaternion at `path`. The formula is scale invariant,
    /// so a slightly unnormalised quaternion (common from float32 publishers) is fine.
    pub fn yaw_rad(&self, root: &Value, path: &str) -> Result<f64, DecodeError> {
        let (x, y, z, w) = self.quaternion(root, path)?;
        let sin = 2.0 * (w * z + x * y);
        let cos = w * w + x * x - y * y - z * z;
        if sin == 0.0 && cos == 0.0 {
            return Err(self.error(path, "is not a rotation (zero or pure roll/pitch)"));
        }
        Ok(sin.atan2(cos))
    }

    /// The quaternion at `path` scaled so its largest component is ±1: the formulas are
    /// scale invariant, and squares of components near f64::MAX would overflow to a NaN
    /// heading (or of 1e-200 underflow to "no rotation").
    fn quaternion(&self, root: &Value, path: &str) -> Result<(f64, f64, f64, f64), DecodeError> {
        let [x, y, z, w] = ["x", "y", "z", "w"].map(|c| self.num(root, &format!("{path}.{c}")));
        let (x, y, z, w) = (x?, y?, z?, w?);
        let largest = x.abs().max(y.abs()).max(z.abs()).max(w.abs());
        if largest == 0.0 {
            return Err(self.error(path, "is not a rotation (zero or pure roll/pitch)"));
        }
        Ok((x / largest, y / largest, z / largest, w / largest))
    }

    /// Whether the quaternion at `path` turns +z downwards (a scanner mounted upside down,
    /// whose scan is mirrored in the plane). Scale invariant, as [`Self::yaw_rad`].
    pub fn upside_down(&self, root: &Value, path: &str) -> Result<bool, DecodeError> {
        let (x, y, z, w) = self.quaternion(root, path)?;
        Ok(w * w - x * x - y * y + z * z < 0.0)
    }
}

/// `{secs, nsecs}` (ROS 1) or `{sec, nanosec}` (ROS 2) for a time in seconds.
pub fn encode_stamp(stamp_s: f64, ros2: bool) -> Value {
    let stamp_s = stamp_s.max(0.0);
    let mut secs = stamp_s.floor();
    let mut nsecs = ((stamp_s - secs) * 1e9).round();
    if nsecs >= 1e9 {
        secs += 1.0;
        nsecs -= 1e9;
    }
    let (secs, nsecs) = (secs as u64, nsecs as u64);
    if ros2 {
        serde_json::json!({"sec": secs, "nanosec": nsecs})
    } else {
        serde_json::json!({"secs": secs, "nsecs": nsecs})
    }
}

/// A quaternion for a roll of pi (upside down), then a rotation of `yaw_rad` about +z.
pub fn encode_yaw_upside_down(yaw_rad: f64) -> Value {
    let half = yaw_rad / 2.0;
    serde_json::json!({"x": half.cos(), "y": half.sin(), "z": 0.0, "w": 0.0})
}

/// A quaternion for a rotation of `yaw_rad` about +z.
pub fn encode_yaw(yaw_rad: f64) -> Value {
    let half = yaw_rad / 2.0;
    serde_json::json!({"x": 0.0, "y": 0.0, "z": half.sin(), "w": half.cos()})
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    const F: Fields = Fields {
        msg_type: "test_msgs/T",
    };

    #[test]
    fn paths_and_errors() {
        let v = json!({"a": {"b": 1.5, "s": "x", "n": null}});
        assert_eq!(F.num(&v, "a.b").unwrap(), 1.5);
        assert_eq!(F.string(&v, "a.s").unwrap(), "x");
        let e = F.num(&v, "a.c").unwrap_err();
        assert_eq!(e.to_string(), "test_msgs/T: field `a.c` is missing");
        assert!(F.num(&v, "a.n").unwrap_err().problem.contains("null"));
        assert!(F.num(&v, "a.s").is_err());
        assert!(F.num(&json!(3), "a").is_err());
    }

    #[test]
    fn stamps_ros1_and_ros2() {
        let ros1 = json!({"stamp": {"secs": 1700000000u64, "nsecs": 500000000u64}});
        let ros2 = json!({"stamp": {"sec": 12, "nanosec": 250000000}});
        assert_eq!(F.stamp_s(&ros1, "stamp").unwrap(), 1_700_000_000.5);
        assert_eq!(F.stamp_s(&ros2, "stamp").unwrap(), 12.25);
        let bad = json!({"stamp": {"sec": 12, "nanosec": 2e9}});
        assert!(F.stamp_s(&bad, "stamp").is_err());
        let missing = json!({"stamp": {"sec": 12}});
        let e = F.stamp_s(&missing, "stamp").unwrap_err();
        assert_eq!(e.field, "stamp.nanosec");
        for (s, ros2) in [(12.25, true), (1_700_000_000.999_999_999_9, false)] {
            let v = json!({ "stamp": encode_stamp(s, ros2) });
            assert!((F.stamp_s(&v, "stamp").unwrap() - s).abs() < 1e-6);
        }
    }

    #[test]
    fn huge_quaternion_gave_a_nan_heading() {
        // Squares of 1e300 overflowed: sin and cos of the heading were inf and inf - inf.
        let huge = json!({"q": {"x": 1e300, "y": 1e300, "z": 1e300, "w": 1e300}});
        let yaw = F.yaw_rad(&huge, "q").unwrap();
        assert!((yaw - std::f64::consts::FRAC_PI_2).abs() < 1e-12, "{yaw}");
        let tiny = json!({"q": {"x": 0.0, "y": 0.0, "z": 1e-200, "w": 1e-200}});
        assert!((F.yaw_rad(&tiny, "q").unwrap() - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn quaternion_to_yaw() {
        for yaw in [0.0, 0.3, -1.2, 3.0, -3.1] {
            let v = json!({ "q": encode_yaw(yaw) });
            assert!((F.yaw_rad(&v, "q").unwrap() - yaw).abs() < 1e-12);
        }
        // Unnormalised, and with a little roll: still the heading.
        let v = json!({"q": {"x": 0.0, "y": 0.0, "z": 2.0, "w": 2.0}});
        let yaw = F.yaw_rad(&v, "q").unwrap();
        assert!((yaw - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        let zero = json!({"q": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 0.0}});
        assert_eq!(F.yaw_rad(&zero, "q").unwrap_err().field, "q");
        assert!(F.yaw_rad(&zero, "q").is_err());
        for yaw in [0.0, 0.7, -2.5] {
            let up = json!({ "q": encode_yaw(yaw) });
            let down = json!({ "q": encode_yaw_upside_down(yaw) });
            assert!(!F.upside_down(&up, "q").unwrap());
            assert!(F.upside_down(&down, "q").unwrap());
            assert!((F.yaw_rad(&down, "q").unwrap() - yaw).abs() < 1e-12);
        }
    }
}
