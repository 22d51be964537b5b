//! The mission log's own channels: topics, schema names and their JSON Schemas (message
//! encoding `json`, schema encoding `jsonschema`: what Foxglove and the `mcap` CLI read),
//! and the names of its attachments and metadata records. docs/mcap.md lists them.

use super::messages::FrameKind;

pub const MESSAGE_ENCODING: &str = "json";
pub const SCHEMA_ENCODING: &str = "jsonschema";

/// The MCAP header's profile: none of the well-known ones (ros1, ros2) applies.
pub const PROFILE: &str = "";
/// The header's library field, and the `format` of the `mission` metadata.
pub const LIBRARY: &str = "mission-control";
/// Bumped when a channel's meaning changes; replay refuses other versions.
pub const FORMAT_VERSION: &str = "1";

pub const ODOMETRY: &str = "/frames/odometry";
pub const LASER: &str = "/frames/laser";
pub const CAMERA: &str = "/frames/camera";
pub const DETECTIONS: &str = "/frames/detections";
pub const COMMANDS: &str = "/engine/commands";
pub const DECISIONS: &str = "/engine/decisions";
/// The operator's weight changes (`PATCH /api/mission`), from the frame they first apply to.
pub const WEIGHTS: &str = "/engine/weights";
/// The operator's other changes (zones, parameters, goals, home: `operator_input.rs`), from
/// the frame they first apply to.
pub const OPERATOR: &str = "/engine/operator";

/// Attachments (JSON): the engine's exact configuration, the robot it drove, the world.
pub const ATTACH_ENGINE_CONFIG: &str = "engine_config.json";
pub const ATTACH_ROBOT_SPEC: &str = "robot_spec.json";
pub const ATTACH_WORLD: &str = "world.json";
/// The operator's zones the mission started with (`{"zones": [...]}`, docs/operator.md),
/// only when there are some. Changes during the mission are on [`OPERATOR`].
pub const ATTACH_ZONES: &str = "zones.json";
/// Written at the end of a headless run: its result JSON (docs/result-json.md).
pub const ATTACH_RESULT: &str = "result.json";
pub const JSON_MEDIA_TYPE: &str = "application/json";

/// Metadata written at the start: format, seed, world, strategy, source.
pub const META_MISSION: &str = "mission";
/// Metadata written when the recording closes cleanly: counts, drops, the final map digest.
pub const META_END: &str = "mission_end";

/// One of the log's own channels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChannelDef {
    pub topic: &'static str,
    pub schema_name: &'static str,
    pub schema: &'static str,
}

/// Every channel of ours, frames first.
pub fn all() -> [ChannelDef; 8] {
    [
        frame_channel(FrameKind::Odometry),
        frame_channel(FrameKind::Laser),
        frame_channel(FrameKind::Camera),
        frame_channel(FrameKind::Detections),
        ChannelDef {
            topic: COMMANDS,
            schema_name: "mission_control.Commands",
            schema: COMMANDS_SCHEMA,
        },
        ChannelDef {
            topic: DECISIONS,
            schema_name: "mission_control.Decision",
            schema: DECISION_SCHEMA,
        },
        ChannelDef {
            topic: WEIGHTS,
            schema_name: "mission_control.Weights",
            schema: WEIGHTS_SCHEMA,
        },
        ChannelDef {
            topic: OPERATOR,
            schema_name: "mission_control.OperatorInput",
            schema: OPERATOR_SCHEMA,
        },
    ]
}

pub fn frame_channel(kind: FrameKind) -> ChannelDef {
    match kind {
        FrameKind::Odometry => ChannelDef {
            topic: ODOMETRY,
            schema_name: "mission_control.Odometry",
            schema: ODOMETRY_SCHEMA,
        },
        FrameKind::Laser => ChannelDef {
            topic: LASER,
            schema_name: "mission_control.LaserScan",
            schema: LASER_SCHEMA,
        },
        FrameKind::Camera => ChannelDef {
            topic: CAMERA,
            schema_name: "mission_control.CameraState",
            schema: CAMERA_SCHEMA,
        },
        FrameKind::Detections => ChannelDef {
            topic: DETECTIONS,
            schema_name: "mission_control.Detections",
            schema: DETECTIONS_SCHEMA,
        },
    }
}

/// The frame kind a topic of ours carries.
pub fn frame_kind(topic: &str) -> Option<FrameKind> {
    match topic {
        ODOMETRY => Some(FrameKind::Odometry),
        LASER => Some(FrameKind::Laser),
        CAMERA => Some(FrameKind::Camera),
        DETECTIONS => Some(FrameKind::Detections),
        _ => None,
    }
}

/// The JSON Schemas, with `{POSE}` spelled out (no `$ref`, which some readers do not follow).
macro_rules! schema {
    ($($part:expr),* $(,)?) => { concat!($($part),*) };
}

macro_rules! pose {
    () => {
        r#"{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"theta":{"type":"number"}},"required":["x","y","theta"]}"#
    };
}

const ODOMETRY_SCHEMA: &str = schema!(
    r#"{"title":"mission_control.Odometry","description":"Wheel odometry the engine received (metres, radians, seconds of mission time)","type":"object","properties":{"seq":{"type":"integer","description":"the frame's number among all frames the engine received"},"stamp_s":{"type":"number"},"pose":"#,
    pose!(),
    r#","linear_m_s":{"type":"number"},"angular_rad_s":{"type":"number"}},"required":["seq","stamp_s","pose","linear_m_s","angular_rad_s"]}"#
);

const LASER_SCHEMA: &str = schema!(
    r#"{"title":"mission_control.LaserScan","description":"A planar laser scan the engine received; beams counter-clockwise from angle_min_rad; a range of \"inf\" is no return, \"nan\" unknown","type":"object","properties":{"seq":{"type":"integer"},"stamp_s":{"type":"number"},"pose_in_odom":"#,
    pose!(),
    r#","laser_in_robot":"#,
    pose!(),
    r#","angle_min_rad":{"type":"number"},"angle_increment_rad":{"type":"number"},"range_min_m":{"type":"number"},"range_max_m":{"type":"number"},"ranges_m":{"type":"array","items":{"oneOf":[{"type":"number"},{"type":"string","enum":["inf","-inf","nan"]}]}}},"required":["seq","stamp_s","pose_in_odom","laser_in_robot","angle_min_rad","angle_increment_rad","range_min_m","range_max_m","ranges_m"]}"#
);

const CAMERA_SCHEMA: &str = schema!(
    r#"{"title":"mission_control.CameraState","description":"Where the pan-tilt head pointed (radians, relative to the robot's heading)","type":"object","properties":{"seq":{"type":"integer"},"stamp_s":{"type":"number"},"pan_rad":{"type":"number"},"tilt_rad":{"type":"number"},"pose_in_odom":"#,
    pose!(),
    r#"},"required":["seq","stamp_s","pan_rad","tilt_rad","pose_in_odom"]}"#
);

const DETECTIONS_SCHEMA: &str = schema!(
    r#"{"title":"mission_control.Detections","description":"The object detector's output for one image","type":"object","properties":{"seq":{"type":"integer"},"stamp_s":{"type":"number"},"pose_in_odom":"#,
    pose!(),
    r#","pan_rad":{"type":"number"},"detections":{"type":"array","items":{"type":"object","properties":{"label":{"type":"string"},"bearing_rad":{"type":"number"},"range_m":{"type":"number"},"bearing_sigma_rad":{"type":"number"},"range_sigma_m":{"type":"number"},"confidence":{"type":"number"},"image":{"type":["object","null"],"properties":{"width_px":{"type":"integer"},"height_px":{"type":"integer"},"rgb":{"type":"array","items":{"type":"integer"}}}}},"required":["label","bearing_rad","range_m","bearing_sigma_rad","range_sigma_m","confidence"]}}},"required":["seq","stamp_s","pose_in_odom","pan_rad","detections"]}"#
);

const COMMANDS_SCHEMA: &str = r#"{"title":"mission_control.Commands","description":"The commands the engine returned for frame seq, in order","type":"object","properties":{"seq":{"type":"integer"},"t_s":{"type":"number"},"commands":{"type":"array","items":{"type":"object","properties":{"type":{"type":"string","enum":["velocity","pan","stop"]},"linear_m_s":{"type":"number"},"angular_rad_s":{"type":"number"},"pan_rad":{"type":"number"}},"required":["type"]}}},"required":["seq","t_s","commands"]}"#;

const DECISION_SCHEMA: &str = schema!(
    r#"{"title":"mission_control.Decision","description":"One decision of the engine: the frame that made it and the goal it chose","type":"object","properties":{"seq":{"type":"integer"},"t_s":{"type":"number"},"number":{"type":"integer"},"candidates":{"type":"integer"},"chosen":{"oneOf":[{"type":"null"},"#,
    pose!(),
    r#"]},"score":{"type":["number","null"]}},"required":["seq","t_s","number","candidates"]}"#
);

const OPERATOR_SCHEMA: &str = r#"{"title":"mission_control.OperatorInput","description":"A change the operator made (zones, parameters, a goal, home), in force from frame seq on; input.kind is zones, parameters, go_to, cancel_goal, explore, return_home, set_home, delete_object, confirm_object, relabel_object or correct_rooms","type":"object","properties":{"seq":{"type":"integer"},"t_s":{"type":"number"},"input":{"type":"object","properties":{"kind":{"type":"string","enum":["zones","parameters","go_to","cancel_goal","explore","return_home","set_home","delete_object","confirm_object","relabel_object","correct_rooms"]}},"required":["kind"]}},"required":["seq","t_s","input"]}"#;

const WEIGHTS_SCHEMA: &str = r#"{"title":"mission_control.Weights","description":"The weights of S = l_obj S_obj + l_map S_map + l_dist S_dist the operator set, in force from frame seq on","type":"object","properties":{"seq":{"type":"integer"},"t_s":{"type":"number"},"weights":{"type":"object","properties":{"lambda_obj":{"type":"number"},"lambda_map":{"type":"number"},"lambda_dist":{"type":"number"}},"required":["lambda_obj","lambda_map","lambda_dist"]}},"required":["seq","t_s","weights"]}"#;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_schema_is_json_and_titled_by_its_name() {
        assert!(serde_json::from_str::<serde_json::Value>(pose!()).is_ok());
        for c in all() {
            let v: serde_json::Value =
                serde_json::from_str(c.schema).unwrap_or_else(|e| panic!("{}: {e}", c.topic));
            assert_eq!(v["title"], c.schema_name, "{}", c.topic);
            assert!(v["required"].as_array().is_some_and(|r| !r.is_empty()));
        }
        assert_eq!(frame_kind(LASER), Some(FrameKind::Laser));
        assert_eq!(frame_kind(COMMANDS), None);
    }
}
