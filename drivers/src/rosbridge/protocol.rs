//! The rosbridge v2 protocol's operations, as JSON text on the wire: the ones we send
//! (`subscribe`, `unsubscribe`, `advertise`, `unadvertise`, `publish`) and the ones we read
//! (`publish` of a subscribed topic, `status`). Field names as in the rosbridge v2 spec
//! (ROSBRIDGE_PROTOCOL.md of rosbridge_suite).

use serde::Serialize;
use serde_json::Value;

/// One operation we send.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "op", rename_all = "snake_case")]
pub enum Outgoing<'a> {
    Subscribe {
        id: &'a str,
        topic: &'a str,
        #[serde(rename = "type")]
        msg_type: &'a str,
        /// Minimum time between messages, in milliseconds.
        #[serde(skip_serializing_if = "Option::is_none")]
        throttle_rate: Option<u32>,
        /// Messages the server buffers for us; older ones are dropped.
        #[serde(skip_serializing_if = "Option::is_none")]
        queue_length: Option<u32>,
    },
    Unsubscribe {
        id: &'a str,
        topic: &'a str,
    },
    Advertise {
        id: &'a str,
        topic: &'a str,
        #[serde(rename = "type")]
        msg_type: &'a str,
    },
    Unadvertise {
        id: &'a str,
        topic: &'a str,
    },
    Publish {
        #[serde(skip_serializing_if = "Option::is_none")]
        id: Option<&'a str>,
        topic: &'a str,
        msg: Value,
    },
}

impl Outgoing<'_> {
    pub fn to_json(&self) -> String {
        // Serialising this enum cannot fail: every field is a string, an integer or a Value
        // (whose map keys are strings); `null` is never sent in its place.
        serde_json::to_string(self).unwrap_or_else(|_| "null".into())
    }
}

/// What rosbridge sends us.
#[derive(Debug, Clone, PartialEq)]
pub enum Incoming {
    /// A message on a topic we subscribed to; `msg` is decoded by `decode_scan` and the like.
    Publish { topic: String, msg: Value },
    /// A server report: `level` is `info`, `warning`, `error` or `none`.
    Status {
        level: String,
        msg: String,
        id: Option<String>,
    },
    /// One piece of a message cut by the server's `max_message_size` (`fragment`).
    Fragment(super::fragments::Fragment),
    /// An operation we have no use for (`service_response`, `png`, ...).
    Other { op: String },
}

/// Why a text frame was not a rosbridge operation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProtocolError {
    #[error("not JSON: {0}")]
    Json(String),
    #[error("no string field `op`")]
    NoOp,
    #[error("`{op}` without string field `{field}`")]
    MissingField { op: String, field: &'static str },
    #[error("`fragment` field `{field}`: {problem}")]
    BadFragment {
        field: &'static str,
        problem: &'static str,
    },
}

/// A fragment's `id`: rosbridge_suite sends an integer, ROSBRIDGE_PROTOCOL.md a string.
fn fragment_id(v: Option<Value>) -> Result<String, ProtocolError> {
    match v {
        Some(Value::String(s)) => Ok(s),
        Some(Value::Number(n)) => Ok(n.to_string()),
        _ => Err(ProtocolError::BadFragment {
            field: "id",
            problem: "is not a string or a number",
        }),
    }
}

fn fragment_count(v: Option<Value>, field: &'static str) -> Result<u64, ProtocolError> {
    v.and_then(|v| v.as_u64())
        .ok_or(ProtocolError::BadFragment {
            field,
            problem: "is not a non-negative integer",
        })
}

fn take_string(obj: &mut serde_json::Map<String, Value>, field: &str) -> Option<String> {
    match obj.remove(field) {
        Some(Value::String(s)) => Some(s),
        _ => None,
    }
}

/// Reads one text frame.
pub fn parse_incoming(text: &str) -> Result<Incoming, ProtocolError> {
    let value: Value = match serde_json::from_str(text) {
        Ok(v) => v,
        Err(e) => {
            // Python's json module, which rosbridge uses, writes NaN and infinities as bare
            // `NaN` / `Infinity` unless they were turned into null first: not JSON, but meant.
            let lenient =
                non_finite_to_null(text).ok_or_else(|| ProtocolError::Json(e.to_string()))?;
            serde_json::from_str(&lenient).map_err(|e| ProtocolError::Json(e.to_string()))?
        }
    };
    let Value::Object(mut obj) = value else {
        return Err(ProtocolError::Json("not a JSON object".into()));
    };
    let op = take_string(&mut obj, "op").ok_or(ProtocolError::NoOp)?;
    let missing = |field| ProtocolError::MissingField {
        op: op.clone(),
        field,
    };
    match op.as_str() {
        "publish" => Ok(Incoming::Publish {
            topic: take_string(&mut obj, "topic").ok_or_else(|| missing("topic"))?,
            msg: obj.remove("msg").ok_or_else(|| missing("msg"))?,
        }),
        "status" => Ok(Incoming::Status {
            level: take_string(&mut obj, "level").unwrap_or_else(|| "none".into()),
            msg: match obj.remove("msg") {
                Some(Value::String(s)) => s,
                Some(other) => other.to_string(),
                None => String::new(),
            },
            id: take_string(&mut obj, "id"),
        }),
        "fragment" => Ok(Incoming::Fragment(super::fragments::Fragment {
            id: fragment_id(obj.remove("id"))?,
            data: take_string(&mut obj, "data").ok_or_else(|| missing("data"))?,
            num: fragment_count(obj.remove("num"), "num")?,
            total: fragment_count(obj.remove("total"), "total")?,
        })),
        _ => Ok(Incoming::Other { op }),
    }
}

/// `text` with the bare tokens `NaN`, `Infinity` and `-Infinity` outside strings replaced
/// by `null`; `None` when there were none.
fn non_finite_to_null(text: &str) -> Option<String> {
    let bytes = text.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let (mut i, mut in_string, mut replaced) = (0, false, false);
    while let Some(&b) = bytes.get(i) {
        if in_string {
            // Copy an escape and the byte it escapes as one, so `\"` does not end the string.
            let n = if b == b'\\' { 2 } else { 1 };
            in_string = b != b'"';
            out.extend_from_slice(bytes.get(i..i + n).unwrap_or(&bytes[i..]));
            i += n;
            continue;
        }
        let rest = &bytes[i..];
        let token = [&b"-Infinity"[..], b"Infinity", b"NaN"]
            .into_iter()
            .find(|t| rest.starts_with(t));
        if let Some(t) = token {
            out.extend_from_slice(b"null");
            i += t.len();
            replaced = true;
        } else {
            in_string = b == b'"';
            out.push(b);
            i += 1;
        }
    }
    // Only ASCII was replaced by ASCII, so the text is still UTF-8.
    replaced.then(|| String::from_utf8(out).ok()).flatten()
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn wire(op: Outgoing) -> Value {
        serde_json::from_str(&op.to_json()).unwrap()
    }

    #[test]
    fn subscribe_is_as_the_spec_shows() {
        let op = Outgoing::Subscribe {
            id: "subscribe:/scan:1",
            topic: "/scan",
            msg_type: "sensor_msgs/LaserScan",
            throttle_rate: Some(0),
            queue_length: Some(1),
        };
        assert_eq!(
            wire(op),
            json!({"op": "subscribe", "id": "subscribe:/scan:1", "topic": "/scan",
                   "type": "sensor_msgs/LaserScan", "throttle_rate": 0, "queue_length": 1})
        );
        let bare = Outgoing::Subscribe {
            id: "s",
            topic: "/odom",
            msg_type: "nav_msgs/Odometry",
            throttle_rate: None,
            queue_length: None,
        };
        assert_eq!(
            wire(bare),
            json!({"op": "subscribe", "id": "s", "topic": "/odom", "type": "nav_msgs/Odometry"})
        );
    }

    #[test]
    fn advertise_publish_unsubscribe_are_as_the_spec_shows() {
        let adv = Outgoing::Advertise {
            id: "a",
            topic: "/cmd_vel",
            msg_type: "geometry_msgs/Twist",
        };
        assert_eq!(
            wire(adv),
            json!({"op": "advertise", "id": "a", "topic": "/cmd_vel", "type": "geometry_msgs/Twist"})
        );
        let msg = json!({"linear": {"x": 0.1, "y": 0.0, "z": 0.0},
                         "angular": {"x": 0.0, "y": 0.0, "z": 0.2}});
        let publish = Outgoing::Publish {
            id: None,
            topic: "/cmd_vel",
            msg: msg.clone(),
        };
        assert_eq!(
            wire(publish),
            json!({"op": "publish", "topic": "/cmd_vel", "msg": msg})
        );
        let un = Outgoing::Unsubscribe {
            id: "s",
            topic: "/scan",
        };
        assert_eq!(
            wire(un),
            json!({"op": "unsubscribe", "id": "s", "topic": "/scan"})
        );
        let unadv = Outgoing::Unadvertise {
            id: "a",
            topic: "/cmd_vel",
        };
        assert_eq!(
            wire(unadv),
            json!({"op": "unadvertise", "id": "a", "topic": "/cmd_vel"})
        );
    }

    #[test]
    fn incoming_publish_and_status() {
        let p = parse_incoming(r#"{"op":"publish","topic":"/odom","msg":{"a":1}}"#).unwrap();
        assert_eq!(
            p,
            Incoming::Publish {
                topic: "/odom".into(),
                msg: json!({"a": 1})
            }
        );
        let s = parse_incoming(
            r#"{"op":"status","level":"error","msg":"Unknown topic /x","id":"subscribe:/x:1"}"#,
        )
        .unwrap();
        assert_eq!(
            s,
            Incoming::Status {
                level: "error".into(),
                msg: "Unknown topic /x".into(),
                id: Some("subscribe:/x:1".into())
            }
        );
        let o = parse_incoming(r#"{"op":"service_response","values":{}}"#).unwrap();
        assert_eq!(
            o,
            Incoming::Other {
                op: "service_response".into()
            }
        );
    }

    #[test]
    fn python_non_finite_floats_read_as_null() {
        let text = r#"{"op":"publish","topic":"/scan","msg":{"ranges":[1.5,Infinity,-Infinity,NaN],"s":"NaN \" Infinity"}}"#;
        let Incoming::Publish { msg, .. } = parse_incoming(text).unwrap() else {
            panic!("not a publish");
        };
        assert_eq!(
            msg,
            json!({"ranges": [1.5, null, null, null], "s": "NaN \" Infinity"})
        );
        assert_eq!(non_finite_to_null(r#"{"a":"NaN"}"#), None);
        assert!(matches!(
            parse_incoming("[NaN"),
            Err(ProtocolError::Json(_))
        ));
    }

    #[test]
    fn bad_frames_are_errors() {
        assert!(matches!(parse_incoming("{"), Err(ProtocolError::Json(_))));
        assert!(matches!(parse_incoming("[1]"), Err(ProtocolError::Json(_))));
        assert_eq!(parse_incoming(r#"{"op":3}"#), Err(ProtocolError::NoOp));
        let e = parse_incoming(r#"{"op":"publish","msg":{}}"#).unwrap_err();
        assert_eq!(e.to_string(), "`publish` without string field `topic`");
    }

    /// The `fragment` op as ROSBRIDGE_PROTOCOL.md gives it (`id` a string) and as
    /// rosbridge_suite's `_create_fragment` sends it (`id` an integer).
    #[test]
    fn fragment_op_is_read_with_either_id() {
        use super::super::fragments::Fragment;
        let spec = r#"{"op": "fragment", "id": "m1", "data": "{\"op\"", "num": 0, "total": 2}"#;
        assert_eq!(
            parse_incoming(spec),
            Ok(Incoming::Fragment(Fragment {
                id: "m1".into(),
                data: "{\"op\"".into(),
                num: 0,
                total: 2
            }))
        );
        let suite = r#"{"op": "fragment", "id": 7, "data": "x", "num": 1, "total": 2}"#;
        assert!(matches!(parse_incoming(suite), Ok(Incoming::Fragment(f)) if f.id == "7"));
        let bad = r#"{"op": "fragment", "id": 7, "data": "x", "num": -1, "total": 2}"#;
        assert_eq!(
            parse_incoming(bad),
            Err(ProtocolError::BadFragment {
                field: "num",
                problem: "is not a non-negative integer"
            })
        );
    }

    mod fuzz_tests {
        use proptest::prelude::*;
        use serde_json::{json, Value};

        use super::super::*;
        use crate::test_support::fuzz;

        /// What a field of an operation may hold: the right type, a wrong one, or absent.
        fn arb_field() -> impl Strategy<Value = Option<Value>> {
            prop::option::weighted(
                0.8,
                prop_oneof![
                    // No `l`, `n` or `u`: replacing null by NaN must not touch strings.
                    "[a-k/_]{0,10}".prop_map(Value::String),
                    Just(json!("publish")),
                    Just(json!("status")),
                    Just(json!("error")),
                    Just(Value::Null),
                    Just(json!(3)),
                    Just(json!(1e300)),
                    Just(json!([])),
                    Just(json!({"data": 1.0})),
                    Just(json!(true)),
                ],
            )
        }

        proptest! {
            #![proptest_config(fuzz::config())]

            #[test]
            fn fuzz_rosbridge_protocol_ops_with_fields_of_any_type(
                op in arb_field(), topic in arb_field(), msg in arb_field(),
                level in arb_field(), id in arb_field(), extra in arb_field(),
                python_nan in any::<bool>(),
            ) {
                fuzz::within("rosbridge protocol ops", move || -> Result<(), TestCaseError> {
                    let mut obj = serde_json::Map::new();
                    for (k, v) in [("op", op), ("topic", topic), ("msg", msg), ("level", level),
                        ("id", id), ("values", extra)] {
                        if let Some(v) = v {
                            obj.insert(k.into(), v);
                        }
                    }
                    let mut text = Value::Object(obj.clone()).to_string();
                    if python_nan {
                        text = text.replace("null", "NaN");
                    }
                    match parse_incoming(&text) {
                        Ok(Incoming::Publish { topic, .. }) => {
                            prop_assert_eq!(obj.get("op"), Some(&json!("publish")));
                            prop_assert_eq!(obj.get("topic"), Some(&Value::String(topic)));
                        }
                        Ok(Incoming::Status { .. }) => prop_assert_eq!(obj.get("op"), Some(&json!("status"))),
                        Ok(Incoming::Other { op }) => prop_assert_eq!(obj.get("op"), Some(&Value::String(op))),
                        Ok(Incoming::Fragment(_)) => prop_assert_eq!(obj.get("op"), Some(&json!("fragment"))),
                        Err(ProtocolError::BadFragment { .. }) => prop_assert_eq!(obj.get("op"), Some(&json!("fragment"))),
                        Err(ProtocolError::NoOp) => prop_assert!(!matches!(obj.get("op"), Some(Value::String(_)))),
                        Err(ProtocolError::MissingField { op, field }) => {
                            prop_assert!(op == "publish" || (op == "fragment" && field == "data"));
                            prop_assert!(field == "topic" || field == "msg" || field == "data");
                            prop_assert!(!matches!(obj.get(field), Some(Value::String(_))) || field == "msg");
                        }
                        Err(ProtocolError::Json(e)) => prop_assert!(false, "valid JSON refused: {}", e),
                    }
                    Ok(())
                })?;
            }
        }
    }
}
