//! What `GET /api/mission` and the stream's `mission` message say about the mission.

use drivers::DeviceHealth;
use serde::Serialize;

use super::speed::Speed;
use crate::runner::SeriesSample;
use engine::Weights;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MissionState {
    /// No mission started yet.
    Idle,
    Exploring,
    /// Revisiting uncertain objects after exploration.
    Improving,
    /// Exploration waits: the robot drives to the operator's goal (or home), or stands there.
    OperatorGoal,
    /// The mission's work is done; the robot drives home before it is complete.
    ReturningHome,
    Paused,
    /// Held by the emergency stop: the robot is stopped until `POST /api/mission/release`
    /// (after which the mission is paused, to be resumed explicitly).
    Estopped,
    /// Waiting for the robot: a link is down or a sensor silent. The robot is stopped; the
    /// mission resumes on its own when every link is up again.
    Faulted,
    /// Exploration and improvement done (or nothing left to gain).
    Complete,
    /// Too many goals in a row could not be reached.
    Stalled,
    /// Stopped by the operator; the map is kept.
    Stopped,
    /// The simulator or the engine failed; the map is kept.
    Failed,
}

impl MissionState {
    /// Every state, for the page's labels (`PageConfig::state_labels`).
    pub const ALL: [MissionState; 12] = [
        Self::Idle,
        Self::Exploring,
        Self::Improving,
        Self::OperatorGoal,
        Self::ReturningHome,
        Self::Paused,
        Self::Estopped,
        Self::Faulted,
        Self::Complete,
        Self::Stalled,
        Self::Stopped,
        Self::Failed,
    ];

    /// The wire name (`state` in the status).
    pub fn name(self) -> &'static str {
        match self {
            Self::Idle => "idle",
            Self::Exploring => "exploring",
            Self::Improving => "improving",
            Self::OperatorGoal => "operator_goal",
            Self::ReturningHome => "returning_home",
            Self::Paused => "paused",
            Self::Estopped => "estopped",
            Self::Faulted => "faulted",
            Self::Complete => "complete",
            Self::Stalled => "stalled",
            Self::Stopped => "stopped",
            Self::Failed => "failed",
        }
    }

    /// In words, for people: the page's state line and the mission report.
    pub fn label(self) -> &'static str {
        match self {
            Self::Idle => "Idle",
            Self::Exploring => "Exploring",
            Self::Improving => "Taking second looks at objects",
            Self::OperatorGoal => "Going to the operator's goal",
            Self::ReturningHome => "Returning home",
            Self::Paused => "Paused",
            Self::Estopped => "Emergency stop",
            Self::Faulted => "Waiting for the robot",
            Self::Complete => "Complete",
            Self::Stalled => "Stalled",
            Self::Stopped => "Stopped",
            Self::Failed => "Failed",
        }
    }

    /// Whether a mission is under way (exploring, improving, or held: paused, e-stopped,
    /// faulted).
    pub fn is_active(self) -> bool {
        matches!(
            self,
            Self::Exploring
                | Self::Improving
                | Self::OperatorGoal
                | Self::ReturningHome
                | Self::Paused
                | Self::Estopped
                | Self::Faulted
        )
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Figures {
    /// Mission time: simulated time, or for a real robot the time it was not held.
    pub sim_time_s: f64,
    pub path_length_m: f64,
    pub decisions: u64,
    /// Against the simulator's ground truth; `null` when there is none.
    pub laser_coverage: Option<f64>,
    pub camera_coverage: Option<f64>,
    /// The engine's own estimate: seen share of the free area it knows.
    pub camera_coverage_of_known: f64,
    pub objects: usize,
    pub collisions: u64,
}

impl Default for MissionStatus {
    /// Before any mission.
    fn default() -> Self {
        Self {
            state: MissionState::Idle,
            mission_id: 0,
            world: String::new(),
            strategy: String::new(),
            weights: engine::Strategy::Combined.weights(),
            seed: 0,
            speed: Speed::Factor(1.0),
            figures: Figures::default(),
            sample: None,
            error: None,
            fault: None,
            estop: false,
            estop_delivery_ms: None,
            robot: RobotStatus::default(),
            recording: None,
            zones: super::zones::ZonesStatus {
                coverage_region: "world",
                ..Default::default()
            },
            operator_goal: None,
            home: None,
            pose: None,
            parameters: None,
            awaiting_pose: false,
            return_home: None,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MissionStatus {
    pub state: MissionState,
    /// Counts missions started by this server; 0 before the first.
    pub mission_id: u64,
    pub world: String,
    pub strategy: String,
    pub weights: Weights,
    pub seed: u64,
    pub speed: Speed,
    pub figures: Figures,
    /// The latest point of the coverage-against-distance series.
    pub sample: Option<SeriesSample>,
    /// Why the mission failed, when it did.
    pub error: Option<String>,
    /// Why the mission waits for the robot, while `faulted`.
    pub fault: Option<String>,
    /// Whether the emergency stop is engaged (with or without a mission).
    pub estop: bool,
    /// From the last emergency stop's press to its `Stop` reaching the robot's driver, ms;
    /// `null` before the first press, or while it has not reached it yet.
    pub estop_delivery_ms: Option<f64>,
    pub robot: RobotStatus,
    /// The mission's log (`serve --record`): file, messages written, dropped (queue full).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub recording: Option<crate::recording::RecordingStatus>,
    /// The operator's zones, what coverage is relative to, keep-out entries (serve/zones.rs).
    pub zones: super::zones::ZonesStatus,
    /// The operator's goal (or the return home): where, and whether it was reached.
    pub operator_goal: Option<engine::OperatorGoal>,
    /// Where the robot returns to: the start pose, or the dock the operator set.
    pub home: Option<super::messages::PoseXy>,
    /// The robot's pose in the map as the engine estimates it; `null` before the first.
    pub pose: Option<super::messages::PoseXy>,
    /// The operator's parameters in force (`GET /api/parameters` describes them); `null`
    /// before the first mission.
    pub parameters: Option<engine::parameters::Parameters>,
    /// A mission on a known map whose first scan did not find the robot on it: it waits for
    /// the operator to say where the robot is (`PUT /api/mission/pose`).
    pub awaiting_pose: bool,
    /// The return home at the end of the mission, once it has set off.
    pub return_home: Option<ReturnLegStatus>,
}

/// The return home at the end, as far as it has come.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ReturnLegStatus {
    /// Driven since the mission's work ended (along the engine's trajectory).
    pub distance_m: f64,
    pub time_s: f64,
    /// Home reached, or given up.
    pub ended: bool,
    /// The engine reached home (within its goal tolerance, by its own pose estimate).
    pub reached: bool,
    /// Where the engine puts the robot from home, now.
    pub from_home_m: Option<f64>,
}

/// The robot the server drives and how its links stand.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobotStatus {
    /// `simulator`, `hardware` or `rosbridge`.
    pub driver: &'static str,
    /// The robot file's `name`; `simulator` for the built-in one.
    pub name: String,
    /// Every link up.
    pub ok: bool,
    /// One per link (empty for the simulator).
    pub devices: Vec<DeviceHealth>,
}

impl RobotStatus {
    /// The same links in the same states: frame counts and battery readings, which move with
    /// every frame, are left out, so that they alone do not resend the status to every stream
    /// each tick (`/api/mission` reads them fresh).
    pub fn same_links(&self, other: &Self) -> bool {
        // The battery voltage moves with every SIP; only its being low (and the fault flags)
        // changes the links' story.
        let link = |d: &DeviceHealth| DeviceHealth {
            frames: None,
            power: d.power.as_ref().map(|p| drivers::PowerHealth {
                battery_v: 0.0,
                state_of_charge_pct: None,
                temperature_c: None,
                ..p.clone()
            }),
            ..d.clone()
        };
        self.driver == other.driver
            && self.name == other.name
            && self.ok == other.ok
            && self.devices.len() == other.devices.len()
            && self
                .devices
                .iter()
                .zip(&other.devices)
                .all(|(a, b)| link(a) == link(b))
    }
}

impl Default for RobotStatus {
    fn default() -> Self {
        Self {
            driver: "simulator",
            name: "simulator".into(),
            ok: true,
            devices: Vec::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use drivers::{FrameCounts, LinkState};

    /// The camera's counts change with every frame; resending the status to every stream
    /// each tick for them alone would flood the clients.
    #[test]
    fn state_names_are_the_wire_names_and_every_state_has_a_label() {
        for state in MissionState::ALL {
            let wire = serde_json::to_value(state).unwrap();
            assert_eq!(wire, state.name(), "{state:?}");
            assert!(!state.label().is_empty() && !state.label().contains('_'));
        }
    }

    #[test]
    fn frame_counts_alone_are_the_same_links_and_a_state_change_is_not() {
        let camera = |received: u64, state: LinkState| DeviceHealth {
            state,
            frames: Some(FrameCounts {
                received,
                ..FrameCounts::default()
            }),
            ..DeviceHealth::up("camera")
        };
        let status = |d: DeviceHealth| RobotStatus {
            driver: "hardware",
            name: "pioneer".into(),
            ok: true,
            devices: vec![d],
        };
        let before = status(camera(10, LinkState::Up));
        assert!(before.same_links(&status(camera(11, LinkState::Up))));
        assert!(!before.same_links(&status(camera(11, LinkState::Silent))));
        assert!(!before.same_links(&RobotStatus::default()));
        // A battery reading that moves is the same links; one gone low is not.
        let base = |battery_v: f64| DeviceHealth {
            power: Some(drivers::PowerHealth {
                battery_v,
                low_battery: battery_v < 11.5,
                charge_state: None,
                state_of_charge_pct: None,
                temperature_c: None,
                fault_flags: None,
            }),
            ..DeviceHealth::up("base")
        };
        assert!(status(base(12.5)).same_links(&status(base(12.4))));
        assert!(!status(base(12.5)).same_links(&status(base(11.4))));
    }
}
