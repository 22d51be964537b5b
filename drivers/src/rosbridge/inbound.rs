//! What the client thread hands the driver: our subscriptions, and each message on them
//! decoded into an [`Inbound`] (stamps still on the ROS clock).

use serde_json::Value;

use super::config::{OdomSource, RosbridgeConfig};
use super::fields::{DecodeError, Fields};
use super::laser_mount::StaticTf;
use super::link_report::TopicKind;
use super::messages::{self, RosScan};
use super::tf_odom::TfOdometry;
use crate::types::{Odometry, Pose2};

/// A decoded message; `arrival_s` on the driver clock.
#[derive(Debug, Clone)]
pub enum Inbound {
    /// `laser_in_robot` from the config, or from static TF (the scan then made upright).
    Scan {
        scan: RosScan,
        laser_in_robot: Pose2,
        arrival_s: f64,
    },
    Odom {
        odom: Odometry,
        arrival_s: f64,
    },
    /// The head's pan angle (a Float64 has no stamp: its arrival is its time).
    Pan {
        pan_rad: f64,
        arrival_s: f64,
    },
}

#[derive(Debug, Clone)]
pub struct Subscription {
    pub topic: String,
    pub msg_type: &'static str,
    pub kind: TopicKind,
}

/// Our subscriptions and the state decoding needs (the previous TF pose).
#[derive(Debug, Clone)]
pub struct Decoder {
    pub subscriptions: Vec<Subscription>,
    tf: TfOdometry,
    laser_in_robot: Pose2,
    /// With `laser_from_tf`: the static transforms, for the scanner's mount.
    static_tf: Option<StaticTf>,
}

impl Decoder {
    pub fn new(c: &RosbridgeConfig) -> Self {
        let sub = |topic: &str, msg_type, kind| Subscription {
            topic: topic.into(),
            msg_type,
            kind,
        };
        let mut subscriptions = vec![sub(&c.scan_topic, messages::LASER_SCAN, TopicKind::Scan)];
        subscriptions.push(match c.odom_source {
            OdomSource::Odometry => sub(&c.odom_topic, messages::ODOMETRY, TopicKind::Odom),
            OdomSource::Tf => sub(&c.tf_topic, messages::TF_MESSAGE, TopicKind::Odom),
        });
        if let Some(topic) = &c.pan_topic {
            subscriptions.push(sub(topic, messages::FLOAT64, TopicKind::Pan));
        }
        if c.laser_from_tf {
            let topic = &c.tf_static_topic;
            subscriptions.push(sub(topic, messages::TF_MESSAGE, TopicKind::StaticTf));
        }
        Self {
            subscriptions,
            tf: TfOdometry::new(&c.odom_frame, &c.base_frame),
            laser_in_robot: c.laser_in_robot,
            static_tf: c.laser_from_tf.then(|| StaticTf::new(&c.base_frame)),
        }
    }

    /// `None` when `topic` is none of ours; else its kind and the decoded message, where
    /// `Ok(None)` is a message with nothing for us (a TF message without our transform).
    pub fn decode(
        &mut self,
        topic: &str,
        msg: &Value,
        arrival_s: f64,
    ) -> Option<(TopicKind, Result<Option<Inbound>, DecodeError>)> {
        let s = self.subscriptions.iter().find(|s| s.topic == topic)?;
        let kind = s.kind;
        let decoded = match (kind, s.msg_type) {
            (TopicKind::Scan, _) => messages::decode_scan(msg)
                .and_then(|scan| self.mount(scan))
                .map(|(scan, laser_in_robot)| {
                    Some(Inbound::Scan {
                        scan,
                        laser_in_robot,
                        arrival_s,
                    })
                }),
            (TopicKind::Odom, messages::TF_MESSAGE) => messages::decode_tf(msg).map(|list| {
                let odom = self.tf.accept(&list)?;
                Some(Inbound::Odom { odom, arrival_s })
            }),
            (TopicKind::Odom, _) => {
                messages::decode_odometry(msg).map(|odom| Some(Inbound::Odom { odom, arrival_s }))
            }
            (TopicKind::Pan, _) => messages::decode_float64(msg)
                .map(|pan_rad| Some(Inbound::Pan { pan_rad, arrival_s })),
            (TopicKind::StaticTf, _) => messages::decode_tf(msg).map(|list| {
                if let Some(t) = &mut self.static_tf {
                    t.add(&list);
                }
                None
            }),
        };
        Some((kind, decoded))
    }

    /// The scan's mount: the config's, or with `laser_from_tf` the static TF's (a scan
    /// whose chain to the base is not known yet is refused, never guessed).
    fn mount(&self, mut scan: RosScan) -> Result<(RosScan, Pose2), DecodeError> {
        let Some(static_tf) = &self.static_tf else {
            return Ok((scan, self.laser_in_robot));
        };
        let Some(mount) = static_tf.lookup(&scan.frame_id) else {
            let f = Fields {
                msg_type: messages::LASER_SCAN,
            };
            let problem = format!(
                "{:?} has no static TF to the base frame yet (laser_from_tf)",
                scan.frame_id
            );
            return Err(f.error("header.frame_id", problem));
        };
        mount.apply(&mut scan);
        Ok((scan, mount.pose))
    }
}

#[cfg(test)]
mod tests {
    use serde_json::json;

    use super::*;
    use crate::rosbridge::messages::{encode_scan, encode_tf, RosTransform};

    #[test]
    fn with_laser_from_tf_scans_wait_for_the_mount() {
        let config = RosbridgeConfig {
            laser_from_tf: true,
            ..RosbridgeConfig::default()
        };
        let mut d = Decoder::new(&config);
        assert!(d.subscriptions.iter().any(|s| s.topic == "/tf_static"));
        let scan = RosScan {
            stamp_s: 1.0,
            frame_id: "base_scan".into(),
            angle_min_rad: 0.0,
            angle_increment_rad: 0.1,
            range_min_m: 0.1,
            range_max_m: 4.0,
            ranges_m: vec![1.0, 2.0],
        };
        let msg = encode_scan(&scan, true);
        let (kind, e) = d.decode("/scan", &msg, 0.0).unwrap();
        assert_eq!(kind, TopicKind::Scan);
        let e = e.unwrap_err();
        assert_eq!(e.field, "header.frame_id");
        assert!(e.problem.contains("\"base_scan\""), "{e}");
        let mount = RosTransform {
            stamp_s: 0.0,
            parent_frame: "base_link".into(),
            child_frame: "base_scan".into(),
            pose: Pose2::new(-0.05, 0.0, 0.0),
            upside_down: false,
        };
        let (_, none) = d
            .decode("/tf_static", &encode_tf(&[mount], true), 0.0)
            .unwrap();
        assert!(matches!(none, Ok(None)));
        let (_, ok) = d.decode("/scan", &msg, 0.0).unwrap();
        let Ok(Some(Inbound::Scan { laser_in_robot, .. })) = ok else {
            panic!("no scan: {ok:?}");
        };
        assert_eq!(laser_in_robot, Pose2::new(-0.05, 0.0, 0.0));
        assert!(d.decode("/elsewhere", &json!({}), 0.0).is_none());
    }

    mod fuzz_tests {
        use proptest::prelude::*;
        use serde_json::Value;

        use super::super::*;
        use crate::rosbridge::messages::{
            encode_float64, encode_odometry, encode_scan, encode_tf, RosTransform,
        };
        use crate::test_support::fuzz;

        /// Numbers a publisher may send: ordinary ones, and extremes (encoded NaN and
        /// infinities are null on the wire).
        fn number() -> impl Strategy<Value = f64> {
            prop_oneof![
                4 => -10.0f64..10.0,
                1 => prop_oneof![Just(0.0), Just(1e-300), Just(-1e-300), Just(1e300), Just(-1e300),
                    Just(f64::MAX), Just(f64::MIN), Just(f64::NAN), Just(f64::INFINITY), Just(1e9)],
            ]
        }

        fn frame() -> impl Strategy<Value = String> {
            // Mostly our frames, so that TF odometry and the laser mount are reached.
            prop_oneof![3 => Just("odom".to_string()), 3 => Just("base_link".to_string()),
                1 => Just("laser".to_string()), 1 => Just("/odom".to_string()), 1 => "[a-z]{0,4}"]
        }

        fn pose() -> impl Strategy<Value = Pose2> {
            (number(), number(), number()).prop_map(|(x, y, theta)| Pose2 { x, y, theta })
        }

        fn arb_message() -> impl Strategy<Value = (usize, Value)> {
            let transform = (number(), frame(), frame(), pose(), any::<bool>()).prop_map(
                |(stamp_s, parent_frame, child_frame, pose, upside_down)| RosTransform {
                    stamp_s,
                    parent_frame,
                    child_frame,
                    pose,
                    upside_down,
                },
            );
            prop_oneof![
                (
                    number(),
                    frame(),
                    number(),
                    number(),
                    number(),
                    number(),
                    prop::collection::vec(number().prop_map(|r| r as f32), 0..30),
                    any::<bool>()
                )
                    .prop_map(
                        |(
                            stamp_s,
                            frame_id,
                            angle_min_rad,
                            angle_increment_rad,
                            range_min_m,
                            range_max_m,
                            ranges_m,
                            ros2,
                        )| {
                            (
                                0,
                                encode_scan(
                                    &RosScan {
                                        stamp_s,
                                        frame_id,
                                        angle_min_rad,
                                        angle_increment_rad,
                                        range_min_m,
                                        range_max_m,
                                        ranges_m,
                                    },
                                    ros2,
                                ),
                            )
                        }
                    ),
                (number(), pose(), number(), number(), any::<bool>()).prop_map(
                    |(stamp_s, pose, linear_m_s, angular_rad_s, ros2)| {
                        (
                            1,
                            encode_odometry(
                                &Odometry {
                                    stamp_s,
                                    pose,
                                    linear_m_s,
                                    angular_rad_s,
                                },
                                ("odom", "base_link"),
                                ros2,
                            ),
                        )
                    }
                ),
                (
                    prop::collection::vec(transform, 0..4),
                    any::<bool>(),
                    1usize..4
                )
                    .prop_map(|(list, ros2, topic)| (topic, encode_tf(&list, ros2))),
                number().prop_map(|x| (4, encode_float64(x))),
            ]
        }

        proptest! {
            #![proptest_config(fuzz::config())]

            /// A stream of messages on our topics, any field extreme: what reaches the driver
            /// is finite (a scan's ranges: NaN only for unknown) and a scan's span within a
            /// turn.
            #[test]
            fn fuzz_rosbridge_inbound_decoder_gives_only_finite_frames(
                tf_odom in any::<bool>(),
                messages in prop::collection::vec(arb_message(), 1..12),
            ) {
                fuzz::within("rosbridge inbound", move || -> Result<(), TestCaseError> {
                    let config = RosbridgeConfig {
                        laser_from_tf: true,
                        odom_source: if tf_odom { OdomSource::Tf } else { OdomSource::Odometry },
                        pan_topic: Some("/pan".into()),
                        ..RosbridgeConfig::default()
                    };
                    let mut d = Decoder::new(&config);
                    let topics = ["/scan", "/odom", "/tf", "/tf_static", "/pan"];
                    for (k, (topic, msg)) in messages.into_iter().enumerate() {
                        // Text on the wire and back, as the client thread reads it.
                        let msg: Value = serde_json::from_str(&msg.to_string()).unwrap();
                        let Some((_, decoded)) = d.decode(topics[topic], &msg, k as f64) else {
                            continue;
                        };
                        match decoded {
                            Ok(Some(Inbound::Scan { scan, laser_in_robot, .. })) => {
                                let n = scan.ranges_m.len();
                                prop_assert!(scan.angle_min_rad.is_finite() && scan.angle_increment_rad > 0.0);
                                prop_assert!(scan.angle_increment_rad * (n - 1) as f64 <= std::f64::consts::TAU + 1e-3);
                                // NaN is "unknown" (a `null`); anything else is a range or no return.
                                prop_assert!(scan.ranges_m.iter().all(|r| r.is_nan() || *r >= 0.0));
                                prop_assert!(laser_in_robot.x.is_finite() && laser_in_robot.theta.is_finite());
                            }
                            Ok(Some(Inbound::Odom { odom, .. })) => {
                                prop_assert!(odom.stamp_s.is_finite() && odom.pose.x.is_finite()
                                    && odom.pose.y.is_finite() && odom.pose.theta.is_finite(), "{:?}", odom);
                                prop_assert!(odom.linear_m_s.is_finite() && odom.angular_rad_s.is_finite(), "{:?}", odom);
                            }
                            Ok(Some(Inbound::Pan { pan_rad, .. })) => prop_assert!(pan_rad.is_finite()),
                            Ok(None) => {}
                            Err(e) => prop_assert!(!e.field.is_empty() && e.to_string().contains(&e.field)),
                        }
                    }
                    Ok(())
                })?;
            }
        }
    }
}
