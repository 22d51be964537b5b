//! What the page needs from the server to draw and offer what this server does, sent in the
//! stream's `hello` (docs/websocket.md): the strategy presets (the engine's), the robot's
//! size and camera (the simulator's, or the real robot's under `serve --robot`), and the
//! colours of the PNG snapshots where both show the same thing. The page copies none of it.

use std::collections::BTreeMap;

use drivers::RobotSpec;
use serde::Serialize;

use super::setup::DEFAULT_STRATEGY;
use crate::snapshot::scene::goal_colour;
use engine::{Dominant, Strategy, Weights};

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PageConfig {
    /// The strategies whose weights the page offers, in the engine's order.
    pub presets: Vec<Preset>,
    /// The strategy of a start request that names none.
    pub default_strategy: &'static str,
    pub robot: RobotShape,
    pub palette: Palette,
    /// The mission states in words, by wire name (`MissionState::label`): the page's
    /// state line.
    pub state_labels: BTreeMap<&'static str, &'static str>,
    /// The parameters an operator tunes, with unit, range and explanation
    /// (`engine::parameters`), for this robot.
    pub parameters: Vec<engine::parameters::ParameterInfo>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Preset {
    pub name: &'static str,
    pub weights: Weights,
}

/// The parts of the robot's spec the page draws.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RobotShape {
    pub radius_m: f64,
    pub camera_hfov_rad: f64,
    /// How far the recogniser sees: the length of the drawn field of view.
    pub camera_range_m: f64,
}

/// Colours as CSS hex (`#rrggbb`), the same bytes as in the PNG snapshots.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Palette {
    /// By a candidate's `dominant` (as the stream spells it): the PNG's goal colours.
    pub dominant: BTreeMap<String, String>,
}

impl PageConfig {
    /// For a server driving a robot of `robot`.
    pub fn new(robot: &RobotSpec) -> Self {
        Self {
            presets: Strategy::PRESETS
                .iter()
                .map(|s| Preset {
                    name: s.name(),
                    weights: s.weights(),
                })
                .collect(),
            default_strategy: DEFAULT_STRATEGY.name(),
            robot: RobotShape {
                radius_m: robot.radius_m,
                camera_hfov_rad: robot.camera.hfov_rad,
                camera_range_m: robot.camera.perception_max_m,
            },
            palette: Palette {
                dominant: [Dominant::Vision, Dominant::Frontier]
                    .into_iter()
                    .map(|d| (dominant_name(d), goal_colour(d.into()).to_hex()))
                    .collect(),
            },
            state_labels: super::status::MissionState::ALL
                .iter()
                .map(|s| (s.name(), s.label()))
                .collect(),
            parameters: engine::parameters::ParameterLimits::of(robot).infos(),
        }
    }
}

/// `dominant` as the stream's candidates spell it (its serde name; a test checks).
fn dominant_name(d: Dominant) -> String {
    match d {
        Dominant::Vision => "vision",
        Dominant::Frontier => "frontier",
    }
    .to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_palette_is_the_png_one_keyed_as_the_stream_spells_dominant() {
        let c = PageConfig::new(&RobotSpec::default());
        let d = &c.palette.dominant;
        assert_eq!(d.len(), 2);
        assert_eq!(d["vision"], crate::snapshot::scene::VISION.to_hex());
        assert_eq!(
            d["frontier"],
            crate::snapshot::scene::FRONTIER_GOAL.to_hex()
        );
        for k in [Dominant::Vision, Dominant::Frontier] {
            assert_eq!(serde_json::to_value(k).unwrap(), dominant_name(k).as_str());
        }
        assert_eq!(c.default_strategy, "combined");
        assert_eq!(c.presets.len(), Strategy::PRESETS.len());
    }
}
