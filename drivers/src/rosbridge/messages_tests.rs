use proptest::prelude::*;
use serde_json::json;

use super::*;
use crate::test_support::fuzz;

/// A LaserScan as rosbridge (ROS 1, Noetic) prints it for a SICK on a Pioneer.
const ROS1_SCAN: &str = r#"{"header": {"seq": 4521, "stamp": {"secs": 1700000123, "nsecs": 250000000},
  "frame_id": "laser"}, "angle_min": -1.5707963705062866, "angle_max": 1.5707963705062866,
  "angle_increment": 0.7853981852531433, "time_increment": 0.0, "scan_time": 0.0,
  "range_min": 0.05, "range_max": 8.0, "ranges": [1.5, null, 0.01, 7.25, null],
  "intensities": []}"#;

/// The same from ROS 2 (Humble): `sec`/`nanosec`, no `seq`.
const ROS2_SCAN: &str = r#"{"header": {"stamp": {"sec": 42, "nanosec": 5000000}, "frame_id": "base_scan"},
  "angle_min": 0.0, "angle_max": 6.2657318115234375, "angle_increment": 0.017501922324299812,
  "time_increment": 0.0, "scan_time": 0.0, "range_min": 0.12, "range_max": 3.5,
  "ranges": [0.5, 0.6], "intensities": [0.0, 0.0]}"#;

const ODOM: &str = r#"{"header": {"seq": 9, "stamp": {"secs": 100, "nsecs": 0}, "frame_id": "odom"},
  "child_frame_id": "base_link", "pose": {"pose": {"position": {"x": 1.0, "y": -2.0, "z": 0.0},
  "orientation": {"x": 0.0, "y": 0.0, "z": 0.7071067811865476, "w": 0.7071067811865476}},
  "covariance": [0.0]}, "twist": {"twist": {"linear": {"x": 0.3, "y": 0.0, "z": 0.0},
  "angular": {"x": 0.0, "y": 0.0, "z": -0.5}}, "covariance": [0.0]}}"#;

const TF: &str = r#"{"transforms": [
  {"header": {"stamp": {"sec": 7, "nanosec": 0}, "frame_id": "map"}, "child_frame_id": "odom",
   "transform": {"translation": {"x": 0.0, "y": 0.0, "z": 0.0}, "rotation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}},
  {"header": {"stamp": {"sec": 7, "nanosec": 500000000}, "frame_id": "/odom"}, "child_frame_id": "base_footprint",
   "transform": {"translation": {"x": 2.0, "y": 3.0, "z": 0.0}, "rotation": {"x": 0.0, "y": 0.0, "z": 1.0, "w": 0.0}}}]}"#;

fn value(text: &str) -> Value {
    serde_json::from_str(text).unwrap()
}

#[test]
fn ros1_scan_with_null_ranges() {
    let s = decode_scan(&value(ROS1_SCAN)).unwrap();
    assert_eq!(s.stamp_s, 1_700_000_123.25);
    assert_eq!(s.frame_id, "laser");
    assert_eq!(s.angle_min_rad, -1.5707963705062866);
    assert_eq!(s.range_max_m, 8.0);
    let bits: Vec<bool> = s.ranges_m.iter().map(|r| r.is_nan()).collect();
    assert_eq!(bits, [false, true, true, false, true]);
    assert_eq!((s.ranges_m[0], s.ranges_m[3]), (1.5, 7.25));
}

/// rosbridge_suite serialises NaN, +Inf and -Inf alike as `null`
/// (RobotWebTools/rosbridge_suite, `rosbridge_library/internal/message_conversion.py`,
/// `_from_inst`: "JSON does not support Inf and NaN. They are mapped to None and encoded as
/// null"). The driver read `null` as +inf, no return: an obstacle closer than the scanner's
/// minimum (published as -Inf by REP 117 drivers) became free space up to range_max. A `null`
/// is unknown (NaN, which the engine never clears cells for), as is a finite value below
/// range_min (REP 117: not a valid reading; it was raised to range_min, clearing the cells
/// before it). A real +Inf (CBOR, BSON) stays no return.
#[test]
fn null_range_from_rosbridge_never_clears_free_space() {
    let mut v = value(ROS1_SCAN);
    // What rosbridge publishes for ranges [-inf, nan, inf, 0.01 (below 0.05), 2.0].
    v["ranges"] = json!([null, null, null, 0.01, 2.0]);
    let s = decode_scan(&v).unwrap();
    for (i, r) in s.ranges_m[..4].iter().enumerate() {
        assert!(r.is_nan(), "beam {i}: {r} would clear cells");
    }
    assert_eq!(s.ranges_m[4], 2.0);
    // A negative range is no measurement either.
    v["ranges"] = json!([-1.0, 1e300]);
    let s = decode_scan(&v).unwrap();
    assert!(s.ranges_m[0].is_nan());
    // 1e300 is finite and beyond range_max: no return (as f32 it is +inf).
    assert!(s.ranges_m[1] > 8.0);
}

#[test]
fn ros2_scan() {
    let s = decode_scan(&value(ROS2_SCAN)).unwrap();
    assert!((s.stamp_s - 42.005).abs() < 1e-12);
    assert_eq!(s.ranges_m, vec![0.5, 0.6]);
}

#[test]
fn clockwise_scan_is_turned_counter_clockwise() {
    let mut v = value(ROS2_SCAN);
    v["angle_min"] = json!(1.0);
    v["angle_increment"] = json!(-0.5);
    let s = decode_scan(&v).unwrap();
    assert_eq!((s.angle_min_rad, s.angle_increment_rad), (0.5, 0.5));
    assert_eq!(s.ranges_m, vec![0.6, 0.5]);
}

#[test]
fn scan_errors_name_the_field() {
    let mut v = value(ROS1_SCAN);
    v["ranges"][1] = json!("far");
    assert_eq!(decode_scan(&v).unwrap_err().field, "ranges[1]");
    let mut v = value(ROS1_SCAN);
    v.as_object_mut().unwrap().remove("angle_increment");
    let e = decode_scan(&v).unwrap_err();
    assert_eq!(
        e.to_string(),
        "sensor_msgs/LaserScan: field `angle_increment` is missing"
    );
    let mut v = value(ROS1_SCAN);
    v["range_max"] = json!(0.01);
    assert_eq!(decode_scan(&v).unwrap_err().field, "range_max");
    let mut v = value(ROS1_SCAN);
    v["ranges"] = json!([]);
    assert_eq!(decode_scan(&v).unwrap_err().field, "ranges");
}

#[test]
fn odometry() {
    let o = decode_odometry(&value(ODOM)).unwrap();
    assert_eq!(o.stamp_s, 100.0);
    assert_eq!((o.pose.x, o.pose.y), (1.0, -2.0));
    assert!((o.pose.theta - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    assert_eq!((o.linear_m_s, o.angular_rad_s), (0.3, -0.5));
    let mut v = value(ODOM);
    v["pose"]["pose"]["orientation"]["w"] = Value::Null;
    let e = decode_odometry(&v).unwrap_err();
    assert_eq!(e.field, "pose.pose.orientation.w");
}

#[test]
fn tf_message() {
    let t = decode_tf(&value(TF)).unwrap();
    assert_eq!(t.len(), 2);
    assert_eq!(
        (t[1].parent_frame.as_str(), t[1].child_frame.as_str()),
        ("odom", "base_footprint")
    );
    assert_eq!(t[1].stamp_s, 7.5);
    assert_eq!((t[1].pose.x, t[1].pose.y), (2.0, 3.0));
    assert!((t[1].pose.theta.abs() - std::f64::consts::PI).abs() < 1e-12);
    let mut v = value(TF);
    v["transforms"][1]["transform"]
        .as_object_mut()
        .unwrap()
        .remove("translation");
    let e = decode_tf(&v).unwrap_err();
    assert_eq!(e.field, "transforms[1].transform.translation.x");
}

#[test]
fn twist_on_the_wire() {
    let v = encode_twist(VelocityCommand {
        linear_m_s: 0.25,
        angular_rad_s: -0.5,
    });
    assert_eq!(
        v,
        json!({"linear": {"x": 0.25, "y": 0.0, "z": 0.0}, "angular": {"x": 0.0, "y": 0.0, "z": -0.5}})
    );
}

/// Equal up to the last bits: serde_json (without its `float_roundtrip` feature, which the
/// workspace does not enable) may parse a float 1 ulp off what ryu printed.
fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 4.0 * f64::EPSILON * a.abs().max(b.abs())
}

#[test]
fn float64_both_ways() {
    assert_eq!(decode_float64(&encode_float64(0.5)).unwrap(), 0.5);
    let e = decode_float64(&json!({"data": "left"})).unwrap_err();
    assert_eq!(
        e.to_string(),
        "std_msgs/Float64: field `data` is not a number"
    );
}

fn any_json() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        any::<f64>().prop_map(|x| json!(x)),
        any::<i64>().prop_map(|x| json!(x)),
        "[a-z_.]{0,8}".prop_map(Value::String),
    ];
    leaf.prop_recursive(5, 64, 6, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..6).prop_map(Value::Array),
            prop::collection::btree_map(
                prop_oneof![
                    Just("header".to_string()),
                    Just("stamp".to_string()),
                    Just("secs".to_string()),
                    Just("ranges".to_string()),
                    Just("transforms".to_string()),
                    "[a-z_]{1,8}"
                ],
                inner,
                0..6
            )
            .prop_map(|m| Value::Object(m.into_iter().collect())),
        ]
    })
}

proptest! {
    #[test]
    fn twist_round_trips(linear_m_s in -1e6f64..1e6, angular_rad_s in -1e3f64..1e3) {
        let v = VelocityCommand { linear_m_s, angular_rad_s };
        let text = encode_twist(v).to_string();
        let back = decode_twist(&value(&text)).unwrap();
        prop_assert!(close(back.linear_m_s, linear_m_s) && close(back.angular_rad_s, angular_rad_s));
    }

    #[test]
    fn scan_round_trips(
        stamp_s in 0.0f64..2e9,
        ros2 in any::<bool>(),
        angle_min_rad in -3.2f64..0.0,
        // At most a turn over the 400 beams: a wider span is refused.
        angle_increment_rad in 1e-4f64..0.0157,
        range_min_m in 0.0f64..0.5,
        span_m in 0.5f64..80.0,
        ranges in prop::collection::vec(prop_oneof![Just(f32::INFINITY), 0.0f32..1.0], 1..400),
    ) {
        let range_max_m = range_min_m + span_m;
        let ranges_m: Vec<f32> = ranges
            .iter()
            .map(|&r| if r.is_finite() { (range_min_m + f64::from(r) * span_m) as f32 } else { r })
            .map(|r| r.max(range_min_m as f32))
            .collect();
        let scan = RosScan {
            stamp_s, frame_id: "laser".into(), angle_min_rad, angle_increment_rad,
            range_min_m, range_max_m, ranges_m,
        };
        let text = encode_scan(&scan, ros2).to_string();
        let mut back = decode_scan(&value(&text)).unwrap();
        prop_assert!((back.stamp_s - stamp_s).abs() < 1e-6);
        back.stamp_s = stamp_s;
        for (b, s) in [
            (&mut back.angle_min_rad, scan.angle_min_rad),
            (&mut back.angle_increment_rad, scan.angle_increment_rad),
            (&mut back.range_min_m, scan.range_min_m),
            (&mut back.range_max_m, scan.range_max_m),
        ] {
            prop_assert!(close(*b, s), "{} != {}", b, s);
            *b = s;
        }
        // What rosbridge sends for +inf is `null`: unknown (NaN) on the way back. A range
        // cast to f32 at range_min may sit a hair below the f64 range_min: unknown too.
        for (b, s) in back.ranges_m.iter_mut().zip(&scan.ranges_m) {
            let unknown = !s.is_finite() || f64::from(*s) < range_min_m;
            prop_assert!(*b == *s || (unknown && b.is_nan()), "{} for {}", b, s);
            *b = *s;
        }
        prop_assert_eq!(back, scan);
    }

    #[test]
    fn odometry_round_trips(
        stamp_s in 0.0f64..2e9, ros2 in any::<bool>(),
        x in -1e4f64..1e4, y in -1e4f64..1e4, theta in -std::f64::consts::PI..std::f64::consts::PI,
        linear_m_s in -5.0f64..5.0, angular_rad_s in -5.0f64..5.0,
    ) {
        let odom = Odometry { stamp_s, pose: Pose2::new(x, y, theta), linear_m_s, angular_rad_s };
        let text = encode_odometry(&odom, ("odom", "base_link"), ros2).to_string();
        let back = decode_odometry(&value(&text)).unwrap();
        prop_assert!((back.stamp_s - stamp_s).abs() < 1e-6);
        prop_assert!(close(back.pose.x, x) && close(back.pose.y, y));
        prop_assert!((back.pose.theta - theta).abs() < 1e-9);
        prop_assert!(close(back.linear_m_s, linear_m_s) && close(back.angular_rad_s, angular_rad_s));
    }
}

#[test]
fn scan_spanning_more_than_a_turn_is_refused_not_a_hung_gain() {
    // angle_increment 1e300 over two beams was accepted: the scan's field of view (1e300 rad)
    // became the laser's, and the engine's laser gain cast rays across it without end.
    let mut v = value(ROS2_SCAN);
    v["angle_increment"] = json!(1e300);
    let e = decode_scan(&v).unwrap_err();
    assert_eq!(e.field, "angle_increment");
    assert!(e.problem.contains("more than a turn"), "{e}");
    v["angle_increment"] = json!(0.1);
    v["angle_min"] = json!(-1e300);
    assert_eq!(decode_scan(&v).unwrap_err().field, "angle_min");
    // A whole turn, as 360° scanners publish it, stays accepted.
    let mut full = value(ROS1_SCAN);
    full["angle_min"] = json!(-std::f64::consts::PI);
    full["angle_increment"] = json!(std::f64::consts::TAU / 4.0);
    assert!(decode_scan(&full).is_ok());
}

/// A decoded scan the engine can use: finite angles within a turn, beams within the cap,
/// every range at least range_min, "no return" (+inf) or unknown (NaN).
fn check_usable(s: &RosScan) -> Result<(), TestCaseError> {
    let n = s.ranges_m.len();
    prop_assert!((1..=MAX_BEAMS).contains(&n));
    prop_assert!(s.angle_min_rad.is_finite() && s.angle_increment_rad.is_finite());
    prop_assert!(s.angle_increment_rad > 0.0);
    prop_assert!(s.angle_increment_rad * (n - 1) as f64 <= MAX_SPAN_RAD);
    prop_assert!(s.angle_min_rad.abs() <= 2.0 * MAX_ANGLE_MIN_RAD);
    prop_assert!(
        s.range_min_m >= 0.0 && s.range_max_m > s.range_min_m && s.range_max_m.is_finite()
    );
    // Compared as the f32 the ranges are: a range_min of 1e-300 is 0 there.
    prop_assert!(s
        .ranges_m
        .iter()
        .all(|r| r.is_nan() || *r == f32::INFINITY || *r >= s.range_min_m as f32));
    prop_assert!(s.stamp_s.is_finite() && s.stamp_s >= 0.0);
    Ok(())
}

/// An error names a field that is in the message type, in its text as well.
fn check_named(e: &DecodeError) -> Result<(), TestCaseError> {
    prop_assert!(!e.field.is_empty() && !e.problem.is_empty());
    let text = e.to_string();
    let wanted = format!("field `{}`", e.field);
    prop_assert!(text.contains(&wanted), "{}", text);
    Ok(())
}

/// Every decoder; what they accept must be usable, what they refuse named.
fn decode_checked(v: &Value) -> Result<(), TestCaseError> {
    match decode_scan(v) {
        Ok(s) => check_usable(&s)?,
        Err(e) => check_named(&e)?,
    }
    match decode_odometry(v) {
        Ok(o) => prop_assert!(
            o.stamp_s.is_finite()
                && o.pose.x.is_finite()
                && o.pose.y.is_finite()
                && o.pose.theta.is_finite()
                && o.linear_m_s.is_finite()
                && o.angular_rad_s.is_finite()
        ),
        Err(e) => check_named(&e)?,
    }
    match decode_tf(v) {
        Ok(list) => {
            for t in list {
                prop_assert!(
                    t.stamp_s.is_finite() && t.pose.x.is_finite() && t.pose.theta.is_finite()
                );
            }
        }
        Err(e) => check_named(&e)?,
    }
    match decode_twist(v) {
        Ok(t) => prop_assert!(t.linear_m_s.is_finite() && t.angular_rad_s.is_finite()),
        Err(e) => check_named(&e)?,
    }
    match decode_float64(v) {
        Ok(x) => prop_assert!(x.is_finite()),
        Err(e) => check_named(&e)?,
    }
    Ok(())
}

/// Values a publisher may put where a number belongs: extremes, zeros, NaN as rosbridge
/// writes it (null), wrong types.
fn arb_lying_value() -> impl Strategy<Value = Value> {
    prop_oneof![
        Just(Value::Null),
        Just(json!(0.0)),
        Just(json!(-0.0)),
        Just(json!(1e-300)),
        Just(json!(-1e-300)),
        Just(json!(1e300)),
        Just(json!(-1e300)),
        Just(json!(f64::MAX)),
        Just(json!(f64::MIN)),
        Just(json!(f64::MIN_POSITIVE)),
        Just(json!(u64::MAX)),
        Just(json!(i64::MIN)),
        Just(json!(1e9)),
        Just(json!(-1)),
        Just(json!("1.5")),
        Just(json!([])),
        Just(json!({})),
        Just(json!(true)),
        (-10.0f64..10.0).prop_map(|x| json!(x)),
        any::<f64>().prop_map(|x| json!(x)),
    ]
}

/// The dotted paths of every field our decoders read.
const PATHS: &[&str] = &[
    "angle_min",
    "angle_increment",
    "range_min",
    "range_max",
    "ranges",
    "header",
    "header.stamp",
    "header.stamp.secs",
    "header.stamp.nsecs",
    "header.stamp.sec",
    "header.stamp.nanosec",
    "header.frame_id",
    "pose.pose.position.x",
    "pose.pose.orientation.z",
    "pose.pose.orientation.w",
    "twist.twist.linear.x",
    "twist.twist.angular.z",
    "transforms",
    "linear.x",
    "angular.z",
    "data",
];

/// Replaces (or, with `None`, removes) the field at a dotted path, where its parent exists.
fn set_path(root: &mut Value, path: &str, v: Option<Value>) {
    let mut keys: Vec<&str> = path.split('.').collect();
    let Some(last) = keys.pop() else { return };
    let mut at = root;
    for k in keys {
        match at.get_mut(k) {
            Some(next) => at = next,
            None => return,
        }
    }
    if let Some(obj) = at.as_object_mut() {
        match v {
            Some(v) => obj.insert(last.to_owned(), v),
            None => obj.remove(last),
        };
    }
}

/// A valid message of each type, for mutating.
fn arb_base() -> impl Strategy<Value = Value> {
    prop_oneof![
        Just(value(ROS1_SCAN)),
        Just(value(ROS2_SCAN)),
        Just(value(ODOM)),
        Just(value(TF)),
        Just(encode_twist(VelocityCommand {
            linear_m_s: 0.2,
            angular_rad_s: -0.1
        })),
        Just(encode_float64(0.5)),
    ]
}

/// Ranges as publishers send them, mixed: finite, negative, zero, null, wrong types.
fn arb_ranges() -> impl Strategy<Value = Value> {
    let one = prop_oneof![
        4 => (0.0f64..10.0).prop_map(|x| json!(x)),
        1 => arb_lying_value(),
    ];
    prop_oneof![
        proptest::collection::vec(one, 0..40).prop_map(Value::Array),
        // Many beams of one value: the count is real JSON, never a claim to allocate for.
        (0usize..3000).prop_map(|n| Value::Array(vec![json!(1.0); n])),
    ]
}

proptest! {
    #![proptest_config(fuzz::config())]

    #[test]
    fn fuzz_rosbridge_any_text_never_panics(text in any::<String>()) {
        fuzz::within("rosbridge any text", move || -> Result<(), TestCaseError> {
            if let Ok(super::super::protocol::Incoming::Publish { msg, .. }) =
                super::super::protocol::parse_incoming(&text)
            {
                decode_checked(&msg)?;
            }
            if let Ok(v) = serde_json::from_str::<Value>(&text) {
                decode_checked(&v)?;
            }
            Ok(())
        })?;
    }

    #[test]
    fn fuzz_rosbridge_lenient_json_tokens(parts in prop::collection::vec(prop_oneof![
        Just("\""), Just("\\"), Just("NaN"), Just("-Infinity"), Just("Infinity"), Just("["),
        Just("]"), Just("{\"op\":\"publish\",\"topic\":\"/scan\",\"msg\":"), Just(","),
        Just("é"), Just("1.5"), Just("}"), Just("\"ranges\":"), Just("{"), Just(":"), Just("Na"),
    ], 0..40)) {
        fuzz::within("rosbridge lenient json", move || {
            let _ = super::super::protocol::parse_incoming(&parts.concat());
        });
    }

    #[test]
    fn fuzz_rosbridge_messages_any_json(v in any_json()) {
        fuzz::within("rosbridge any json", move || -> Result<(), TestCaseError> {
            decode_checked(&v)?;
            let mut scan = value(ROS1_SCAN);
            scan["header"] = v.clone();
            decode_checked(&scan)?;
            scan["ranges"] = v;
            decode_checked(&scan)
        })?;
    }

    #[test]
    fn fuzz_rosbridge_messages_fields_that_lie(
        base in arb_base(),
        edits in prop::collection::vec((0..PATHS.len(), prop::option::weighted(0.9, arb_lying_value())), 1..5),
        ranges in prop::option::of(arb_ranges()),
        as_text in any::<bool>(),
    ) {
        fuzz::within("rosbridge lying fields", move || -> Result<(), TestCaseError> {
            let mut v = base;
            for (i, value) in edits {
                set_path(&mut v, PATHS[i], value);
            }
            if let Some(r) = ranges {
                set_path(&mut v, "ranges", Some(r));
            }
            if as_text {
                // Through the wire, nulls as Python writes NaN: the lenient path.
                let text = format!(r#"{{"op":"publish","topic":"/x","msg":{v}}}"#).replace("null", "NaN");
                if let Ok(super::super::protocol::Incoming::Publish { msg, .. }) =
                    super::super::protocol::parse_incoming(&text)
                {
                    decode_checked(&msg)?;
                }
            }
            decode_checked(&v)
        })?;
    }

    #[test]
    fn fuzz_rosbridge_deep_json_is_an_error_not_a_stack_overflow(
        depth in 1usize..5000,
        open in prop_oneof![Just("["), Just("{\"msg\":"), Just("{\"op\":\"publish\",\"topic\":\"/t\",\"msg\":")],
        nan in any::<bool>(),
        closed in any::<bool>(),
    ) {
        fuzz::within("rosbridge deep json", move || {
            let close = if open == "[" { "]" } else { "}" };
            let leaf = if nan { "NaN" } else { "1" };
            let mut text = open.repeat(depth) + leaf;
            if closed {
                text += &close.repeat(depth);
            }
            // serde_json refuses nesting past 128: an error, whatever the depth.
            let r = super::super::protocol::parse_incoming(&text);
            if depth > 200 {
                assert!(r.is_err(), "depth {depth} accepted");
            }
        });
    }
}
