//! The ROS messages we read and write, between rosbridge's JSON and our types:
//! `sensor_msgs/LaserScan`, `nav_msgs/Odometry`, `tf2_msgs/TFMessage` in, `geometry_msgs/Twist`
//! out, and `std_msgs/Float64` both ways for an optional pan head. Stamps stay on the ROS clock here; [`super::clock`] maps them onto the driver's.
//! The encoders of the inbound types serve the simulated peer and the round-trip tests.

use serde_json::{json, Value};

use super::fields::{encode_stamp, encode_yaw, encode_yaw_upside_down, DecodeError, Fields};
use crate::types::{Odometry, Pose2, VelocityCommand};

pub const LASER_SCAN: &str = "sensor_msgs/LaserScan";
pub const ODOMETRY: &str = "nav_msgs/Odometry";
pub const TF_MESSAGE: &str = "tf2_msgs/TFMessage";
pub const TWIST: &str = "geometry_msgs/Twist";
pub const FLOAT64: &str = "std_msgs/Float64";

/// Most beams a scan may have; far above any real scanner, low enough to bound the work.
const MAX_BEAMS: usize = 100_000;
/// Widest span a scan's beams may cover: a turn, and a little for float32 rounding.
const MAX_SPAN_RAD: f64 = std::f64::consts::TAU + 1e-4;
/// Farthest first beam from straight ahead (0 to 2π scanners start at 0, clockwise ones at
/// up to 2π).
const MAX_ANGLE_MIN_RAD: f64 = std::f64::consts::TAU + 1e-4;

/// A `sensor_msgs/LaserScan`, beams counter-clockwise, stamp on the ROS clock.
#[derive(Debug, Clone, PartialEq)]
pub struct RosScan {
    /// `header.stamp`; 0 when the publisher left it unset.
    pub stamp_s: f64,
    pub frame_id: String,
    pub angle_min_rad: f64,
    pub angle_increment_rad: f64,
    pub range_min_m: f64,
    pub range_max_m: f64,
    /// NaN for unknown (`null`, NaN, negative or below `range_min` on the wire: rosbridge
    /// sends NaN, +Inf and −Inf alike as `null`, so a beam too close to measure and one with
    /// no echo cannot be told apart, and neither may clear the map); +Inf for an infinite
    /// value (CBOR and BSON keep it: no echo).
    pub ranges_m: Vec<f32>,
}

/// One transform of a `tf2_msgs/TFMessage`, projected onto the plane.
#[derive(Debug, Clone, PartialEq)]
pub struct RosTransform {
    pub stamp_s: f64,
    /// Frame names without a leading `/` (ROS 1 tf allowed one).
    pub parent_frame: String,
    pub child_frame: String,
    /// `parent_from_child`, the rotation's heading only.
    pub pose: Pose2,
    /// The child's +z points down (rolled by about pi): its plane is mirrored.
    pub upside_down: bool,
}

pub fn decode_scan(msg: &Value) -> Result<RosScan, DecodeError> {
    let f = Fields {
        msg_type: LASER_SCAN,
    };
    let range_min_m = f.num(msg, "range_min")?;
    let range_max_m = f.num(msg, "range_max")?;
    if !(range_min_m >= 0.0 && range_max_m > range_min_m) {
        return Err(f.error(
            "range_max",
            format!("must exceed range_min >= 0 (got {range_min_m} .. {range_max_m})"),
        ));
    }
    let mut angle_min_rad = f.num(msg, "angle_min")?;
    let mut angle_increment_rad = f.num(msg, "angle_increment")?;
    if angle_increment_rad == 0.0 {
        return Err(f.error("angle_increment", "is zero"));
    }
    if angle_min_rad.abs() > MAX_ANGLE_MIN_RAD {
        return Err(f.error("angle_min", format!("{angle_min_rad} rad is beyond ±2π")));
    }
    let raw = f.array(msg, "ranges")?;
    if raw.is_empty() || raw.len() > MAX_BEAMS {
        return Err(f.error("ranges", format!("has {} beams", raw.len())));
    }
    // The engine casts rays across the scan's span: one wider than a turn is no scanner's,
    // and a huge one (1e300 rad) would have it cast rays without end.
    let span_rad = angle_increment_rad.abs() * (raw.len() - 1) as f64;
    if span_rad > MAX_SPAN_RAD {
        return Err(f.error(
            "angle_increment",
            format!(
                "{angle_increment_rad} rad over {} beams spans {span_rad} rad, more than a turn",
                raw.len()
            ),
        ));
    }
    let mut ranges_m = Vec::with_capacity(raw.len());
    for (i, r) in raw.iter().enumerate() {
        let r = match r {
            // rosbridge_suite `message_conversion._from_inst`: "JSON does not support Inf and
            // NaN. They are mapped to None and encoded as null." Too close and no echo alike:
            // unknown.
            Value::Null => f32::NAN,
            Value::Number(n) => match n.as_f64() {
                // Below range_min something may be there, too close to measure (REP 117:
                // not a valid reading): unknown, never free space.
                Some(r) if r.is_finite() && r >= range_min_m => r as f32,
                Some(r) if r == f64::INFINITY => f32::INFINITY,
                _ => f32::NAN,
            },
            _ => return Err(f.error(&format!("ranges[{i}]"), "is not a number or null")),
        };
        ranges_m.push(r);
    }
    // A scanner mounted upside down turns clockwise; our scans are counter-clockwise.
    if angle_increment_rad < 0.0 {
        angle_min_rad += angle_increment_rad * (ranges_m.len() - 1) as f64;
        angle_increment_rad = -angle_increment_rad;
        ranges_m.reverse();
    }
    Ok(RosScan {
        stamp_s: f.stamp_s(msg, "header.stamp")?,
        frame_id: f.string(msg, "header.frame_id")?.to_owned(),
        angle_min_rad,
        angle_increment_rad,
        range_min_m,
        range_max_m,
        ranges_m,
    })
}

/// A `nav_msgs/Odometry`; `stamp_s` on the ROS clock.
pub fn decode_odometry(msg: &Value) -> Result<Odometry, DecodeError> {
    let f = Fields { msg_type: ODOMETRY };
    Ok(Odometry {
        stamp_s: f.stamp_s(msg, "header.stamp")?,
        pose: Pose2::new(
            f.num(msg, "pose.pose.position.x")?,
            f.num(msg, "pose.pose.position.y")?,
            f.yaw_rad(msg, "pose.pose.orientation")?,
        ),
        linear_m_s: f.num(msg, "twist.twist.linear.x")?,
        angular_rad_s: f.num(msg, "twist.twist.angular.z")?,
    })
}

/// Every transform of a `tf2_msgs/TFMessage`.
pub fn decode_tf(msg: &Value) -> Result<Vec<RosTransform>, DecodeError> {
    let f = Fields {
        msg_type: TF_MESSAGE,
    };
    let list = f.array(msg, "transforms")?;
    let mut out = Vec::with_capacity(list.len());
    for (i, t) in list.iter().enumerate() {
        let inner = |e: DecodeError| DecodeError {
            field: format!("transforms[{i}].{}", e.field),
            ..e
        };
        let one = || -> Result<RosTransform, DecodeError> {
            Ok(RosTransform {
                stamp_s: f.stamp_s(t, "header.stamp")?,
                parent_frame: f
                    .string(t, "header.frame_id")?
                    .trim_start_matches('/')
                    .into(),
                child_frame: f
                    .string(t, "child_frame_id")?
                    .trim_start_matches('/')
                    .into(),
                pose: Pose2::new(
                    f.num(t, "transform.translation.x")?,
                    f.num(t, "transform.translation.y")?,
                    f.yaw_rad(t, "transform.rotation")?,
                ),
                upside_down: f.upside_down(t, "transform.rotation")?,
            })
        };
        out.push(one().map_err(inner)?);
    }
    Ok(out)
}

pub fn encode_twist(v: VelocityCommand) -> Value {
    json!({
        "linear": {"x": v.linear_m_s, "y": 0.0, "z": 0.0},
        "angular": {"x": 0.0, "y": 0.0, "z": v.angular_rad_s},
    })
}

/// The planar part of a `geometry_msgs/Twist` (what a differential base obeys).
pub fn decode_twist(msg: &Value) -> Result<VelocityCommand, DecodeError> {
    let f = Fields { msg_type: TWIST };
    Ok(VelocityCommand {
        linear_m_s: f.num(msg, "linear.x")?,
        angular_rad_s: f.num(msg, "angular.z")?,
    })
}

/// A `std_msgs/Float64` (a pan angle in radians, for the head).
pub fn decode_float64(msg: &Value) -> Result<f64, DecodeError> {
    Fields { msg_type: FLOAT64 }.num(msg, "data")
}

pub fn encode_float64(x: f64) -> Value {
    json!({ "data": x })
}

/// A LaserScan as rosbridge sends it (no return as `null`, as rosbridge encodes NaN/inf).
pub fn encode_scan(scan: &RosScan, ros2: bool) -> Value {
    let n = scan.ranges_m.len().max(1);
    let ranges: Vec<Value> = scan
        .ranges_m
        .iter()
        .map(|&r| if r.is_finite() { json!(r) } else { Value::Null })
        .collect();
    json!({
        "header": {"seq": 0, "stamp": encode_stamp(scan.stamp_s, ros2), "frame_id": scan.frame_id},
        "angle_min": scan.angle_min_rad,
        "angle_max": scan.angle_min_rad + scan.angle_increment_rad * (n - 1) as f64,
        "angle_increment": scan.angle_increment_rad,
        "time_increment": 0.0,
        "scan_time": 0.0,
        "range_min": scan.range_min_m,
        "range_max": scan.range_max_m,
        "ranges": ranges,
        "intensities": [],
    })
}

/// A nav_msgs/Odometry with zero covariances.
pub fn encode_odometry(odom: &Odometry, frames: (&str, &str), ros2: bool) -> Value {
    let (odom_frame, base_frame) = frames;
    let p = odom.pose;
    let covariance = vec![0.0; 36];
    json!({
        "header": {"seq": 0, "stamp": encode_stamp(odom.stamp_s, ros2), "frame_id": odom_frame},
        "child_frame_id": base_frame,
        "pose": {
            "pose": {"position": {"x": p.x, "y": p.y, "z": 0.0}, "orientation": encode_yaw(p.theta)},
            "covariance": covariance.clone(),
        },
        "twist": {
            "twist": encode_twist(VelocityCommand {
                linear_m_s: odom.linear_m_s,
                angular_rad_s: odom.angular_rad_s,
            }),
            "covariance": covariance,
        },
    })
}

pub fn encode_tf(transforms: &[RosTransform], ros2: bool) -> Value {
    let list: Vec<Value> = transforms
        .iter()
        .map(|t| {
            let rotation = if t.upside_down {
                encode_yaw_upside_down(t.pose.theta)
            } else {
                encode_yaw(t.pose.theta)
            };
            json!({
                "header": {"seq": 0, "stamp": encode_stamp(t.stamp_s, ros2), "frame_id": t.parent_frame},
                "child_frame_id": t.child_frame,
                "transform": {
                    "translation": {"x": t.pose.x, "y": t.pose.y, "z": 0.0},
                    "rotation": rotation,
                },
            })
        })
        .collect();
    json!({ "transforms": list })
}

#[cfg(test)]
#[path = "messages_tests.rs"]
mod tests;
