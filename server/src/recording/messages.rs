//! The recorded messages, as JSON (docs/mcap.md): each sensor frame the engine received,
//! tagged with its sequence number, the commands one frame made, and each decision's digest.
//! JSON has no NaN or infinity, so a laser's ranges carry them as strings (`"inf"`, `"nan"`);
//! the other numbers of a frame the engine accepts are finite.

use drivers::{ActuatorCommand, CameraState, Detections, LaserScan, Odometry, Pose2, SensorFrame};
use serde::{Deserialize, Serialize};

/// A frame as recorded: `seq` counts the frames the engine received, from 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameMsg<T> {
    pub seq: u64,
    #[serde(flatten)]
    pub frame: T,
}

/// [`LaserScan`] with ranges that survive JSON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LaserMsg {
    pub stamp_s: f64,
    pub pose_in_odom: Pose2,
    pub laser_in_robot: Pose2,
    pub angle_min_rad: f64,
    pub angle_increment_rad: f64,
    pub range_min_m: f64,
    pub range_max_m: f64,
    #[serde(with = "ranges")]
    pub ranges_m: Vec<f32>,
}

impl From<&LaserScan> for LaserMsg {
    fn from(l: &LaserScan) -> Self {
        Self {
            stamp_s: l.stamp_s,
            pose_in_odom: l.pose_in_odom,
            laser_in_robot: l.laser_in_robot,
            angle_min_rad: l.angle_min_rad,
            angle_increment_rad: l.angle_increment_rad,
            range_min_m: l.range_min_m,
            range_max_m: l.range_max_m,
            ranges_m: l.ranges_m.clone(),
        }
    }
}

impl From<LaserMsg> for LaserScan {
    fn from(l: LaserMsg) -> Self {
        Self {
            stamp_s: l.stamp_s,
            pose_in_odom: l.pose_in_odom,
            laser_in_robot: l.laser_in_robot,
            angle_min_rad: l.angle_min_rad,
            angle_increment_rad: l.angle_increment_rad,
            range_min_m: l.range_min_m,
            range_max_m: l.range_max_m,
            ranges_m: l.ranges_m,
        }
    }
}

/// The commands the engine returned for frame `seq` (recorded only when there were any).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CommandsMsg {
    pub seq: u64,
    pub t_s: f64,
    pub commands: Vec<ActuatorCommand>,
}

/// The operator's weights, in force from frame `seq` (the next the engine handles) on.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WeightsMsg {
    pub seq: u64,
    pub t_s: f64,
    pub weights: engine::Weights,
}

/// One decision, as much as replay compares: which frame made it, and the goal it chose.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DecisionMsg {
    pub seq: u64,
    pub t_s: f64,
    pub number: u64,
    pub candidates: usize,
    /// The chosen candidate's pose and score, when one was chosen.
    pub chosen: Option<Pose2>,
    pub score: Option<f64>,
}

impl DecisionMsg {
    pub fn new(seq: u64, d: &engine::Decision) -> Self {
        let chosen = d.chosen.and_then(|i| d.candidates.get(i));
        Self {
            seq,
            t_s: d.t_s,
            number: d.number,
            candidates: d.candidates.len(),
            chosen: chosen.map(|c| c.pose),
            score: chosen.map(|c| c.score).filter(|s| s.is_finite()),
        }
    }
}

/// A frame as JSON bytes: the channel's message.
pub fn encode_frame(seq: u64, frame: &SensorFrame) -> serde_json::Result<Vec<u8>> {
    match frame {
        SensorFrame::Odometry(o) => serde_json::to_vec(&FrameMsg { seq, frame: o }),
        SensorFrame::Laser(l) => serde_json::to_vec(&FrameMsg {
            seq,
            frame: LaserMsg::from(l),
        }),
        SensorFrame::Camera(c) => serde_json::to_vec(&FrameMsg { seq, frame: c }),
        SensorFrame::Detections(d) => serde_json::to_vec(&FrameMsg { seq, frame: d }),
    }
}

/// Which frame type a frame channel holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameKind {
    Odometry,
    Laser,
    Camera,
    Detections,
}

impl FrameKind {
    pub fn of(frame: &SensorFrame) -> Self {
        match frame {
            SensorFrame::Odometry(_) => Self::Odometry,
            SensorFrame::Laser(_) => Self::Laser,
            SensorFrame::Camera(_) => Self::Camera,
            SensorFrame::Detections(_) => Self::Detections,
        }
    }

    /// The frame of a message on this kind's channel, and its sequence number.
    pub fn decode(self, data: &[u8]) -> serde_json::Result<(u64, SensorFrame)> {
        Ok(match self {
            Self::Odometry => {
                let m: FrameMsg<Odometry> = serde_json::from_slice(data)?;
                (m.seq, SensorFrame::Odometry(m.frame))
            }
            Self::Laser => {
                let m: FrameMsg<LaserMsg> = serde_json::from_slice(data)?;
                (m.seq, SensorFrame::Laser(m.frame.into()))
            }
            Self::Camera => {
                let m: FrameMsg<CameraState> = serde_json::from_slice(data)?;
                (m.seq, SensorFrame::Camera(m.frame))
            }
            Self::Detections => {
                let m: FrameMsg<Detections> = serde_json::from_slice(data)?;
                (m.seq, SensorFrame::Detections(m.frame))
            }
        })
    }
}

/// Ranges as JSON numbers, and the non-finite ones as the strings `inf`, `-inf`, `nan`.
mod ranges {
    use serde::de::{self, SeqAccess, Visitor};
    use serde::ser::SerializeSeq;
    use serde::{Deserializer, Serializer};

    pub fn serialize<S: Serializer>(ranges: &[f32], s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(ranges.len()))?;
        for &r in ranges {
            if r.is_finite() {
                seq.serialize_element(&r)?;
            } else if r.is_nan() {
                seq.serialize_element("nan")?;
            } else if r > 0.0 {
                seq.serialize_element("inf")?;
            } else {
                seq.serialize_element("-inf")?;
            }
        }
        seq.end()
    }

    #[derive(serde::Deserialize)]
    #[serde(untagged)]
    enum Range {
        Number(f32),
        Word(String),
    }

    struct RangesVisitor;

    impl<'de> Visitor<'de> for RangesVisitor {
        type Value = Vec<f32>;

        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("an array of ranges (numbers, or \"inf\", \"-inf\", \"nan\")")
        }

        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<f32>, A::Error> {
            // The hint comes from the file: never trusted for an allocation.
            let mut out = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(4096));
            while let Some(r) = seq.next_element::<Range>()? {
                out.push(match r {
                    Range::Number(v) => v,
                    Range::Word(w) => match w.as_str() {
                        "inf" => f32::INFINITY,
                        "-inf" => f32::NEG_INFINITY,
                        "nan" => f32::NAN,
                        other => {
                            return Err(de::Error::custom(format!(
                                "range {other:?} is neither a number nor inf, -inf, nan"
                            )))
                        }
                    },
                });
            }
            Ok(out)
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f32>, D::Error> {
        d.deserialize_seq(RangesVisitor)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn scan(ranges_m: Vec<f32>) -> SensorFrame {
        SensorFrame::Laser(LaserScan {
            stamp_s: 12.25,
            pose_in_odom: Pose2::new(1.0 / 3.0, -2.0, 0.1),
            laser_in_robot: Pose2::new(0.1, 0.0, 0.0),
            angle_min_rad: -std::f64::consts::FRAC_PI_2,
            angle_increment_rad: std::f64::consts::PI / 180.0,
            range_min_m: 0.02,
            range_max_m: 8.0,
            ranges_m,
        })
    }

    #[test]
    fn frames_read_back_bit_for_bit_with_infinite_and_unknown_ranges() {
        let frame = scan(vec![
            1.5,
            f32::INFINITY,
            f32::NAN,
            0.1 + 0.2,
            f32::NEG_INFINITY,
        ]);
        let bytes = encode_frame(7, &frame).unwrap();
        let text = String::from_utf8(bytes.clone()).unwrap();
        assert!(text.contains("\"inf\"") && text.contains("\"nan\"") && text.contains("\"seq\":7"));
        let (seq, back) = FrameKind::Laser.decode(&bytes).unwrap();
        assert_eq!(seq, 7);
        let (SensorFrame::Laser(a), SensorFrame::Laser(b)) = (&frame, &back) else {
            panic!("not a scan");
        };
        let bits = |v: &[f32]| v.iter().map(|r| r.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a.ranges_m), bits(&b.ranges_m));
        assert_eq!(a.pose_in_odom, b.pose_in_odom);
        let bad = text.replace("\"nan\"", "\"far\"");
        let e = FrameKind::Laser
            .decode(bad.as_bytes())
            .unwrap_err()
            .to_string();
        assert!(e.contains("far"), "{e}");
    }

    /// Replay needs every number back exactly (serde_json's `float_roundtrip`).
    #[test]
    fn random_numbers_round_trip_exactly() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let ranges: Vec<f32> = (0..20_000)
            .map(|_| rng.random_range(0.0..80.0f32))
            .collect();
        let frame = scan(ranges);
        let (_, back) = FrameKind::Laser
            .decode(&encode_frame(0, &frame).unwrap())
            .unwrap();
        assert_eq!(frame, back);
        for _ in 0..20_000 {
            let x = f64::from_bits(rng.random::<u64>() >> 2);
            if !x.is_finite() {
                continue;
            }
            let odo = SensorFrame::Odometry(Odometry {
                stamp_s: x,
                pose: Pose2::new(x, -x, x / 7.0),
                linear_m_s: 0.0,
                angular_rad_s: x,
            });
            let (_, back) = FrameKind::Odometry
                .decode(&encode_frame(1, &odo).unwrap())
                .unwrap();
            assert_eq!(odo, back);
        }
    }
}
