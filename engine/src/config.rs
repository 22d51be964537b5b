//! Everything the engine can be tuned with, with the defaults the paper and the simulator
//! suggest. One struct, so that a mission is fully described by its config and its seed.

use serde::{Deserialize, Serialize};

use super::localization::LocalizationParams;
use super::objects::ObjectParams;
use super::rooms::RoomParams;
use super::slam::SlamParams;
use crate::decision::improve::ImprovementParams;
use crate::map::grid::OccupancyParams;
use crate::planning::costmap::CostmapParams;

/// The weights of S = l_obj S_obj + l_map S_map + l_dist S_dist.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Weights {
    pub lambda_obj: f64,
    pub lambda_map: f64,
    pub lambda_dist: f64,
}

/// The presets of the paper's section 5.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Strategy {
    /// (1, 0, 0.6): look for unseen floor with the camera only (5.1).
    Vision,
    /// (0, 1, 0.6): classical frontiers for the laser map (5.2).
    Frontier,
    /// (1, 1, 0.6): both (5.3).
    Combined,
    /// Weights given by the user.
    Custom,
    /// Baseline: the nearest reachable frontier region by travel distance (Yamauchi 1997).
    NearestFrontier,
    /// Baseline: ROS explore_lite's frontier cost, with its default scales.
    ExploreLite,
}

/// How the next goal is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum GoalSelection {
    /// The paper's: sample candidate poses, score S = l_obj S_obj + l_map S_map + l_dist S_dist.
    Sampling,
    /// The frontier region whose goal is cheapest to reach.
    NearestFrontier,
    /// explore_lite's `potential_scale * distance * resolution - gain_scale * size * resolution`,
    /// distance being straight-line from the robot to the region's nearest cell (metres) and
    /// size its cell count; the lowest cost wins.
    ExploreLite {
        potential_scale: f64,
        gain_scale: f64,
    },
}

impl GoalSelection {
    /// explore_lite's defaults (`potential_scale` 1e-3, `gain_scale` 1.0).
    pub const EXPLORE_LITE: GoalSelection = GoalSelection::ExploreLite {
        potential_scale: 1e-3,
        gain_scale: 1.0,
    };

    pub fn is_baseline(self) -> bool {
        !matches!(self, GoalSelection::Sampling)
    }
}

impl Strategy {
    pub const PRESETS: [Strategy; 3] = [Strategy::Vision, Strategy::Frontier, Strategy::Combined];
    /// The paper's presets and the classical baselines.
    pub const ALL: [Strategy; 5] = [
        Strategy::Vision,
        Strategy::Frontier,
        Strategy::Combined,
        Strategy::NearestFrontier,
        Strategy::ExploreLite,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Self::Vision => "vision",
            Self::Frontier => "frontier",
            Self::Combined => "combined",
            Self::Custom => "custom",
            Self::NearestFrontier => "nearest-frontier",
            Self::ExploreLite => "explore-lite",
        }
    }

    /// How this strategy chooses goals.
    pub fn selection(self) -> GoalSelection {
        match self {
            Self::NearestFrontier => GoalSelection::NearestFrontier,
            Self::ExploreLite => GoalSelection::EXPLORE_LITE,
            _ => GoalSelection::Sampling,
        }
    }

    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "vision" => Some(Self::Vision),
            "frontier" => Some(Self::Frontier),
            "combined" => Some(Self::Combined),
            "custom" => Some(Self::Custom),
            "nearest-frontier" => Some(Self::NearestFrontier),
            "explore-lite" => Some(Self::ExploreLite),
            _ => None,
        }
    }

    /// The preset's weights; `Custom` starts from `Combined`'s.
    pub fn weights(self) -> Weights {
        let (lambda_obj, lambda_map) = match self {
            Self::Vision => (1.0, 0.0),
            // The baselines map with the laser only; their weights say so (they sweep the
            // camera at every goal all the same, see `SweepPolicy`).
            Self::Frontier | Self::NearestFrontier | Self::ExploreLite => (0.0, 1.0),
            Self::Combined | Self::Custom => (1.0, 1.0),
        };
        Weights {
            lambda_obj,
            lambda_map,
            lambda_dist: 0.6,
        }
    }
}

/// Which layer chooses the next goal of the sampling strategies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Planner {
    /// The paper's greedy choice: the best of the samples ahead, else the best far sample.
    /// Kept exactly, so the paper's results reproduce for the same seed.
    Paper,
    /// The paper's score inside a local window and the tour's current region, with a global
    /// tour through the building's remaining regions (`decision/tour`), and sweeps only where
    /// they still gain (docs/engine.md).
    Tour,
}

impl Planner {
    pub const ALL: [Planner; 2] = [Planner::Paper, Planner::Tour];

    pub fn name(self) -> &'static str {
        match self {
            Self::Paper => "paper",
            Self::Tour => "tour",
        }
    }

    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "paper" => Some(Self::Paper),
            "tour" => Some(Self::Tour),
            _ => None,
        }
    }
}

/// The global layer's settings (`Planner::Tour`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TourParams {
    /// Side of the square tiles the remaining work is cut into: about a room's size, so that
    /// a region is one place to go.
    pub tile_m: f64,
    /// Unseen floor smaller than this is not a stop of the tour: the camera sees such
    /// leftovers on the way (the camera goal is 95 %, not all).
    pub min_unseen_m2: f64,
    /// Frontier pieces with fewer cells are not a stop.
    pub min_frontier_cells: usize,
    /// Stops of the tour, from its start, whose regions are sampled when nothing near the
    /// robot is worth it.
    pub lookahead_stops: usize,
    /// A sweep is made where its sectors together would show at least this much unseen
    /// floor, each gaining sector a quarter of it.
    pub sweep_min_gain_m2: f64,
    /// Candidates nearer than this by path are not goals: the robot stands there already.
    pub min_hop_m: f64,
    /// A frontier cell in line of sight within this distance of a reached goal counts a
    /// look (decision/dormant.rs).
    pub dormant_look_radius_m: f64,
    /// After this many looks a frontier cell is dormant: no work for the decisions. 0 turns
    /// the rule off.
    pub dormant_after_looks: u8,
}

impl Default for TourParams {
    fn default() -> Self {
        Self {
            tile_m: 5.0,
            min_unseen_m2: 0.5,
            min_frontier_cells: 6,
            lookahead_stops: 3,
            sweep_min_gain_m2: 0.4,
            min_hop_m: 0.5,
            dormant_look_radius_m: 2.0,
            dormant_after_looks: 3,
        }
    }
}

impl TourParams {
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [
            ("tour.tile_m", self.tile_m),
            ("tour.min_unseen_m2", self.min_unseen_m2),
            ("tour.sweep_min_gain_m2", self.sweep_min_gain_m2),
            ("tour.min_hop_m", self.min_hop_m),
            ("tour.dormant_look_radius_m", self.dormant_look_radius_m),
        ] {
            if !v.is_finite() || !(0.0..=1e4).contains(&v) {
                return Err(format!("{name} must be a number in [0, 10000], got {v}"));
            }
        }
        if !(0.5..=100.0).contains(&self.tile_m) {
            return Err(format!(
                "tour.tile_m must be in [0.5, 100] m, got {}",
                self.tile_m
            ));
        }
        if !(1..=50).contains(&self.lookahead_stops) {
            return Err(format!(
                "tour.lookahead_stops must be in [1, 50], got {}",
                self.lookahead_stops
            ));
        }
        Ok(())
    }
}

/// When the camera is swept left to right at a reached goal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SweepPolicy {
    /// At every goal.
    Always,
    /// At goals chosen while the camera objective has weight (the default). The paper's
    /// frontier-only runs take "images ... all recorded during motion between exploration
    /// points" (section 5.2): a goal picked for the laser alone is not worth the sweep's time.
    WhenLooking,
    /// Never: the camera only looks ahead.
    Never,
    /// Over the directions whose view still gains unseen floor, and not at all where none
    /// does (`decision::sweep_plan`): the camera saw the rest on the way.
    WhereGaining,
    /// The planner's own: `WhenLooking` for the paper's, `WhereGaining` for the tour.
    Auto,
}

impl SweepPolicy {
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "always" => Some(Self::Always),
            "when-looking" => Some(Self::WhenLooking),
            "never" => Some(Self::Never),
            "where-gaining" => Some(Self::WhereGaining),
            "auto" => Some(Self::Auto),
            _ => None,
        }
    }
}

/// Largest weight accepted; the terms are normalised to [0, 1], so larger weights only
/// rescale the score.
pub const MAX_WEIGHT: f64 = 100.0;

impl Weights {
    /// `Err` names the first weight that is not finite or outside `[0, MAX_WEIGHT]`, or says
    /// that no exploration term has weight.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [
            ("lambda_obj", self.lambda_obj),
            ("lambda_map", self.lambda_map),
            ("lambda_dist", self.lambda_dist),
        ] {
            if !v.is_finite() || !(0.0..=MAX_WEIGHT).contains(&v) {
                return Err(format!(
                    "{name} must be a number in [0, {MAX_WEIGHT}], got {v}"
                ));
            }
        }
        if self.lambda_obj == 0.0 && self.lambda_map == 0.0 {
            return Err("lambda_obj and lambda_map are both 0: nothing to explore for".into());
        }
        Ok(())
    }
}

/// Serialisable so that a mission log (docs/mcap.md) carries the exact configuration to
/// rebuild the engine from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EngineConfig {
    pub weights: Weights,
    pub occupancy: OccupancyParams,
    /// `None`: derived from the robot's radius ([`CostmapParams::for_robot`]).
    pub costmap: Option<CostmapParams>,
    /// Seed of the candidate sampler.
    pub seed: u64,
    /// Candidates per decision (paper: 50).
    pub candidates: usize,
    /// Radius of the half-disc in front of the robot where candidates are drawn first.
    pub local_radius_m: f64,
    /// Below this weighted gain (cells) every local candidate is deemed not worth it and the
    /// whole map is sampled instead.
    pub local_min_gain_cells: f64,
    /// Below this weighted gain (cells) a candidate has nothing left to gain.
    pub min_gain_cells: f64,
    /// Unseen areas smaller than this are not sampled around.
    pub min_region_cells: usize,
    /// Frontier regions smaller than this count for nothing: along walls, gaps between laser
    /// hits make one- and two-cell "frontiers" that no pose can clear.
    pub min_frontier_cells: usize,
    /// Stop when the camera has seen this fraction of the known free area (paper: 95 %).
    pub camera_coverage_goal: f64,
    /// Arrived when this close to the goal position.
    pub goal_tolerance_m: f64,
    pub heading_tolerance_rad: f64,
    /// A goal whose remaining path has not shrunk by `progress_min_m` in this long is abandoned.
    pub progress_timeout_s: f64,
    pub progress_min_m: f64,
    /// Radius of the area blacklisted around an abandoned goal.
    pub blacklist_radius_m: f64,
    /// This many abandoned goals in a row: the mission is stalled.
    pub max_consecutive_failures: usize,
    /// Pure-pursuit lookahead along the path.
    pub lookahead_m: f64,
    /// When to sweep the camera at a reached goal.
    pub sweep: SweepPolicy,
    /// Turn once on the spot before the first decision: the laser sees only the front half.
    pub initial_spin: bool,
    /// The paper's sampling, or a classical baseline.
    pub selection: GoalSelection,
    /// For the sampling strategies: the paper's greedy choice or the global tour.
    pub planner: Planner,
    /// The global tour's settings.
    pub tour: TourParams,
    /// Object tracks: association, merging, misses.
    pub objects: ObjectParams,
    /// The uncertainty-reduction phase after exploration.
    pub improvement: ImprovementParams,
    /// Room segmentation of the map.
    pub rooms: RoomParams,
    /// Scan matching against the map, or odometry alone (`localization/`).
    pub localization: LocalizationParams,
    /// SLAM with loop closure, under `localization.mode = slam` (`slam/`).
    pub slam: SlamParams,
    /// At the end of the mission, drive home (the first pose, or the operator's dock) before
    /// finishing (`explorer/homing.rs`); on by default. A mission log written before it
    /// existed reads as `false`: its robot did not return, and its replay must not either.
    #[serde(default)]
    pub return_home: bool,
}

impl EngineConfig {
    /// The sweep policy in force: `Auto` resolved for the planner (the baselines sweep as the
    /// paper's method does).
    pub fn sweep_policy(&self) -> SweepPolicy {
        match (self.sweep, self.planner) {
            (SweepPolicy::Auto, Planner::Tour) if !self.selection.is_baseline() => {
                SweepPolicy::WhereGaining
            }
            (SweepPolicy::Auto, _) => SweepPolicy::WhenLooking,
            (policy, _) => policy,
        }
    }
}

impl Default for EngineConfig {
    fn default() -> Self {
        Self {
            weights: Strategy::Combined.weights(),
            occupancy: OccupancyParams::default(),
            costmap: None,
            seed: 0,
            candidates: 50,
            local_radius_m: 4.0,
            local_min_gain_cells: 40.0,
            min_gain_cells: 8.0,
            min_region_cells: 4,
            min_frontier_cells: 12,
            camera_coverage_goal: 0.95,
            goal_tolerance_m: 0.12,
            heading_tolerance_rad: 0.15,
            progress_timeout_s: 10.0,
            progress_min_m: 0.15,
            blacklist_radius_m: 0.6,
            max_consecutive_failures: 8,
            lookahead_m: 0.45,
            sweep: SweepPolicy::Auto,
            initial_spin: true,
            selection: GoalSelection::Sampling,
            planner: Planner::Tour,
            tour: TourParams::default(),
            objects: ObjectParams::default(),
            improvement: ImprovementParams::default(),
            rooms: RoomParams::default(),
            localization: LocalizationParams::default(),
            slam: SlamParams::default(),
            return_home: true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_have_the_papers_weights_and_names_round_trip() {
        assert_eq!(
            Strategy::Vision.weights(),
            Weights {
                lambda_obj: 1.0,
                lambda_map: 0.0,
                lambda_dist: 0.6
            }
        );
        assert_eq!(
            Strategy::Frontier.weights(),
            Weights {
                lambda_obj: 0.0,
                lambda_map: 1.0,
                lambda_dist: 0.6
            }
        );
        assert_eq!(
            Strategy::Combined.weights(),
            Weights {
                lambda_obj: 1.0,
                lambda_map: 1.0,
                lambda_dist: 0.6
            }
        );
        for s in Strategy::ALL.into_iter().chain([Strategy::Custom]) {
            assert_eq!(Strategy::parse(s.name()), Some(s));
        }
        assert_eq!(Strategy::parse("greedy"), None);
        assert_eq!(
            Strategy::ExploreLite.selection(),
            GoalSelection::ExploreLite {
                potential_scale: 1e-3,
                gain_scale: 1.0
            }
        );
        assert_eq!(
            Strategy::NearestFrontier.selection(),
            GoalSelection::NearestFrontier
        );
        assert!(!Strategy::Combined.selection().is_baseline());
    }

    #[test]
    fn weights_outside_their_range_are_named() {
        let ok = Strategy::Combined.weights();
        assert!(ok.validate().is_ok());
        let nan = Weights {
            lambda_dist: f64::NAN,
            ..ok
        };
        assert!(nan.validate().unwrap_err().contains("lambda_dist"));
        let big = Weights {
            lambda_map: 1e6,
            ..ok
        };
        assert!(big.validate().unwrap_err().contains("lambda_map"));
        let none = Weights {
            lambda_obj: 0.0,
            lambda_map: 0.0,
            ..ok
        };
        assert!(none.validate().unwrap_err().contains("both 0"));
        assert_eq!(
            SweepPolicy::parse("when-looking"),
            Some(SweepPolicy::WhenLooking)
        );
        assert_eq!(SweepPolicy::parse("sometimes"), None);
    }
}
