//! SLAM's settings and their defaults (docs/engine.md, "SLAM with loop closure").

use serde::{Deserialize, Serialize};

use super::branch_bound::WideWindow;
use super::optimize::OptimizerParams;

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SlamParams {
    /// A scan becomes a keyframe (a node, inserted into the submaps) once the robot has moved
    /// this far or turned this much since the last keyframe (the motion filter of
    /// Cartographer and slam_toolbox). Defaults 0.2 m, 0.1 rad.
    pub keyframe_travel_m: f64,
    pub keyframe_turn_rad: f64,
    /// A new submap starts once the newest has this much path or this many keyframes; each
    /// takes twice as much before it is finished (two submaps are active at a time, and
    /// scans are matched against the older, fuller one). Defaults 20 m and 200 (the count
    /// bounds a robot that turns on the spot). In metres so that a log whose scans are
    /// half a metre apart and a robot that makes a keyframe every 0.2 m get submaps of the
    /// same extent: on willow with three times the drift, 6 m submaps let local SLAM drift
    /// 0.3 m along a corridor before a closure could come.
    pub submap_travel_m: f64,
    pub submap_keyframes: usize,
    /// Local SLAM matches scans against the older active submap as it was at most this many
    /// keyframes ago (its fields are rebuilt once per this many). Default 1 (every keyframe).
    pub match_map_refresh_keyframes: usize,
    /// The loop search: finished submaps whose keyframes' centre is within this distance of
    /// a new keyframe's estimate are searched, nearest first, at most `max_searches` of them
    /// per keyframe. Defaults 12 m and 3.
    pub search_radius_m: f64,
    pub max_searches: usize,
    /// The search of a keyframe stops once it found this many closures (each against its
    /// own submap). Default 1.
    pub closures_per_keyframe: usize,
    /// Tie a closure to the submap's keyframe nearest to the match instead of to the
    /// submap's first keyframe (its anchor). Default false: on the Intel log it gave 0.043 /
    /// 0.053 / 0.042 m aligned ATE against 0.046 / 0.047 / 0.051 m (seeds 1-3, calibrated
    /// odometry), but the office mission at three times the drift went from 0.032 to 0.051 m.
    pub closure_from_nearest_keyframe: bool,
    /// The branch-and-bound window around the estimate: a floor plus a share of the travel
    /// since the latest closure (the drift local SLAM can have gathered), up to a limit.
    /// Defaults 0.5 m + 0.05 m per metre up to 4 m; 0.1 rad + 0.01 rad per metre up to
    /// 0.5 rad.
    pub window_xy_m: f64,
    pub window_theta_rad: f64,
    pub window_floor_xy_m: f64,
    pub window_xy_per_m: f64,
    pub window_floor_theta_rad: f64,
    pub window_theta_per_m: f64,
    /// Lowest mean score (0-1) of a wide match, and lowest fraction of beam ends on the
    /// submap's walls after refinement. Defaults 0.55 and 0.7.
    pub min_score: f64,
    pub min_hit_fraction: f64,
    /// Levels of the precomputed submaps, and how many precomputed submaps are kept.
    /// Defaults 7 (blocks of 64 cells) and 32.
    pub levels: usize,
    pub cache_submaps: usize,
    /// A closure enters the graph only once another one, from a keyframe at most
    /// `confirm_keyframes` later, moves the robot the same way within `agree_xy_m` and
    /// `agree_theta_rad` (one false match cannot fold the map). Defaults 5, 0.15 m, 0.03 rad.
    pub confirm_keyframes: usize,
    pub agree_xy_m: f64,
    pub agree_theta_rad: f64,
    /// Closures that agree with the graph are optimised together once this many have come
    /// (one that moves the robot more is optimised at once). Default 10.
    pub optimize_batch: usize,
    /// An optimisation runs at most this many Levenberg-Marquardt iterations per scan and
    /// goes on at the next scans, on its own copy of the graph; the corrected poses replace
    /// the graph's when it converged (keyframes added meanwhile follow the last one it
    /// knew). So a step never pays for a whole optimisation of a large graph. 0: all at
    /// once. Default 2 (`cargo bench -p engine --bench slam`: an iteration on 9,600
    /// keyframes costs about 3.6 ms).
    pub optimize_iterations_per_scan: usize,
    /// After the optimisation, a closure whose χ² is above this is taken out again and the
    /// graph restored. Default 25 (five sigmas).
    pub max_closure_chi2: f64,
    /// Uncertainty of a sequential edge: a floor plus a share of the motion. Defaults 3 mm
    /// plus 0.01 m per metre, 0.001 rad + 0.01 rad per radian and 0.002 rad per metre: local
    /// SLAM's relative motion over a keyframe is precise to millimetres (0.5 cm per metre in
    /// the simulator's missions); edges five times weaker let each closure's own centimetre
    /// of error jerk the trajectory (pacom: 1 m relative error 0.005 m without closures,
    /// 0.019 m with them, 0.0056 m with these).
    pub sequential_sigma_xy_m: f64,
    pub sequential_sigma_xy_per_m: f64,
    pub sequential_sigma_theta_rad: f64,
    pub sequential_sigma_theta_per_rad: f64,
    pub sequential_sigma_theta_per_m: f64,
    /// Uncertainty of a closure. Defaults 0.05 m and 0.01 rad.
    pub closure_sigma_xy_m: f64,
    pub closure_sigma_theta_rad: f64,
    /// A closure's uncertainty is `closure_sigma_*` plus its match's covariance times the
    /// match's number of points (`closure.rs`: the points' errors are correlated through
    /// the map), so that a closure pulls little where its match is weak (along a
    /// corridor). Default true; false: `closure_sigma_*` alone, in every direction.
    pub closure_covariance_from_match: bool,
    pub optimizer: OptimizerParams,
}

impl Default for SlamParams {
    fn default() -> Self {
        Self {
            keyframe_travel_m: 0.2,
            keyframe_turn_rad: 0.1,
            submap_travel_m: 20.0,
            submap_keyframes: 200,
            match_map_refresh_keyframes: 1,
            search_radius_m: 12.0,
            max_searches: 3,
            closures_per_keyframe: 1,
            closure_from_nearest_keyframe: false,
            window_xy_m: 4.0,
            window_theta_rad: 0.5,
            window_floor_xy_m: 0.5,
            window_xy_per_m: 0.05,
            window_floor_theta_rad: 0.1,
            window_theta_per_m: 0.01,
            min_score: 0.55,
            min_hit_fraction: 0.7,
            levels: 7,
            cache_submaps: 32,
            confirm_keyframes: 5,
            agree_xy_m: 0.15,
            agree_theta_rad: 0.03,
            optimize_batch: 10,
            optimize_iterations_per_scan: 2,
            max_closure_chi2: 25.0,
            sequential_sigma_xy_m: 0.003,
            sequential_sigma_xy_per_m: 0.01,
            sequential_sigma_theta_rad: 0.001,
            sequential_sigma_theta_per_rad: 0.01,
            sequential_sigma_theta_per_m: 0.002,
            closure_sigma_xy_m: 0.05,
            closure_sigma_theta_rad: 0.01,
            closure_covariance_from_match: true,
            optimizer: OptimizerParams::default(),
        }
    }
}

impl SlamParams {
    /// The wide search's window after `travel_m` of travel since the latest closure.
    pub fn window_for(&self, travel_m: f64) -> WideWindow {
        let t = travel_m.max(0.0);
        WideWindow {
            xy_m: (self.window_floor_xy_m + self.window_xy_per_m * t).min(self.window_xy_m),
            theta_rad: (self.window_floor_theta_rad + self.window_theta_per_m * t)
                .min(self.window_theta_rad),
        }
    }

    /// Checks every field, naming the first bad one.
    pub fn validate(&self) -> Result<(), String> {
        let positive = [
            ("keyframe_travel_m", self.keyframe_travel_m),
            ("keyframe_turn_rad", self.keyframe_turn_rad),
            ("submap_travel_m", self.submap_travel_m),
            ("search_radius_m", self.search_radius_m),
            ("window_xy_m", self.window_xy_m),
            ("window_theta_rad", self.window_theta_rad),
            ("window_floor_xy_m", self.window_floor_xy_m),
            ("window_floor_theta_rad", self.window_floor_theta_rad),
            ("agree_xy_m", self.agree_xy_m),
            ("agree_theta_rad", self.agree_theta_rad),
            ("max_closure_chi2", self.max_closure_chi2),
            ("sequential_sigma_xy_m", self.sequential_sigma_xy_m),
            (
                "sequential_sigma_theta_rad",
                self.sequential_sigma_theta_rad,
            ),
            ("closure_sigma_xy_m", self.closure_sigma_xy_m),
            ("closure_sigma_theta_rad", self.closure_sigma_theta_rad),
            ("optimizer.huber_k", self.optimizer.huber_k),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("slam.{name} must be positive, got {v}"));
            }
        }
        for (name, v) in [
            ("sequential_sigma_xy_per_m", self.sequential_sigma_xy_per_m),
            (
                "sequential_sigma_theta_per_rad",
                self.sequential_sigma_theta_per_rad,
            ),
            (
                "sequential_sigma_theta_per_m",
                self.sequential_sigma_theta_per_m,
            ),
            (
                "optimizer.relative_tolerance",
                self.optimizer.relative_tolerance,
            ),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("slam.{name} must be non-negative, got {v}"));
            }
        }
        for (name, v) in [
            ("min_score", self.min_score),
            ("min_hit_fraction", self.min_hit_fraction),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(format!("slam.{name} must be in [0, 1], got {v}"));
            }
        }
        if self.window_xy_m > 20.0 || self.window_theta_rad > std::f64::consts::PI {
            return Err("slam: the loop window is at most 20 m and pi rad".into());
        }
        if !(1..=10_000).contains(&self.submap_keyframes) {
            return Err(format!(
                "slam.submap_keyframes must be 1 to 10000, got {}",
                self.submap_keyframes
            ));
        }
        if !(1..=100).contains(&self.closures_per_keyframe) {
            return Err(format!(
                "slam.closures_per_keyframe must be 1 to 100, got {}",
                self.closures_per_keyframe
            ));
        }
        if !(1..=100).contains(&self.match_map_refresh_keyframes) {
            return Err(format!(
                "slam.match_map_refresh_keyframes must be 1 to 100, got {}",
                self.match_map_refresh_keyframes
            ));
        }
        if !(1..=10).contains(&self.levels) || self.cache_submaps == 0 {
            return Err("slam: levels 1 to 10, cache_submaps at least 1".into());
        }
        if !(1..=1000).contains(&self.optimize_batch) {
            return Err(format!(
                "slam.optimize_batch must be 1 to 1000, got {}",
                self.optimize_batch
            ));
        }
        if self.max_searches > 100 || self.confirm_keyframes > 1000 {
            return Err("slam: max_searches at most 100, confirm_keyframes at most 1000".into());
        }
        if self.optimizer.max_iterations > 1000 {
            return Err("slam.optimizer.max_iterations at most 1000".into());
        }
        if self.optimize_iterations_per_scan > 1000 {
            return Err(format!(
                "slam.optimize_iterations_per_scan must be 0 (all at once) to 1000, got {}",
                self.optimize_iterations_per_scan
            ));
        }
        Ok(())
    }
}
