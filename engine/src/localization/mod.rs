//! The engine's own localisation: each laser scan is matched against the occupancy grid
//! before it is integrated, seeded by odometry, and the correction is kept as `map_from_odom`
//! so that every pose the engine uses is `pose_in_map = map_from_odom ∘ pose_in_odom`.
//!
//! - `points.rs`: a scan's beam ends in the robot frame;
//! - `walls.rs`: the map's walls as points (where beams ended in each occupied cell) with
//!   their normals;
//! - `field.rs`: the smoothed map (likelihood field) at two resolutions;
//! - `correlative.rs`: the coarse search around the prior;
//! - `refine.rs`: Gauss-Newton on the smoothed map;
//! - `quality.rs`: covariance and failure detection;
//! - `matcher.rs`: all of it for one scan;
//! - `motion_filter.rs`: which of the engine's scans are matched (the others are placed by
//!   odometry and the current correction);
//! - this file: the state kept between scans (`Localizer`), the pose covariance between
//!   scans, and the record of failed matches.
//!
//! A failed match (too few points, too little overlap, too few hits, an optimum outside the
//! window) leaves `map_from_odom` as it was: the scan is placed where odometry says, never
//! where a doubtful match says. (Keeping the match across an ambiguous axis was tried: on
//! `pacom` it made the trajectory error worse, so an ambiguous scan trusts odometry fully.)

mod correlative;
mod field;
pub mod global;
mod matcher;
mod motion_filter;
mod odometry_scale;
mod points;
mod quality;
mod refine;
#[cfg(test)]
mod tests;
mod walls;

use drivers::{relative_pose, LaserScan, Pose2};
use nalgebra::Matrix3;
use serde::{Deserialize, Serialize};

pub use field::LikelihoodField;
pub use matcher::{ScanMatch, ScanMatcher};
pub use motion_filter::{MotionFilter, MotionFilterStats};
pub use odometry_scale::OdometryScale;
pub use points::scan_points;
pub use quality::MatchFailure;

use crate::map::grid::OccupancyGrid;

/// Whether the engine corrects odometry by scan matching.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LocalizationMode {
    /// Match every scan against the map (the default).
    ScanMatching,
    /// Trust odometry (the comparison the result JSON and README report).
    Odometry,
    /// SLAM with loop closure (`engine::slam`): scans matched against submaps, a pose
    /// graph, and the map moved with every optimisation.
    Slam,
}

impl LocalizationMode {
    pub fn parse(text: &str) -> Option<Self> {
        match text {
            "scan-matching" => Some(Self::ScanMatching),
            "odometry" => Some(Self::Odometry),
            "slam" => Some(Self::Slam),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::ScanMatching => "scan-matching",
            Self::Odometry => "odometry",
            Self::Slam => "slam",
        }
    }
}

/// The matcher's settings and the odometry model of the pose covariance between scans.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LocalizationParams {
    pub mode: LocalizationMode,
    /// Half-size of the coarse search window in x and y. Default 0.2 m.
    pub search_xy_m: f64,
    /// Half-size of the coarse search window in heading. Default 0.15 rad.
    pub search_theta_rad: f64,
    /// Beam ends used per scan (thinned evenly). Default 180.
    pub max_points: usize,
    /// Beam ends farther than this are not used (far ends are the least precise). Default 20 m.
    pub max_range_m: f64,
    /// Fewer usable beam ends (or ends on the known map) than this: a failed match. Default 30.
    pub min_points: usize,
    /// Below this fraction of the ends on the known map landing on a wall: failed. Default 0.5.
    pub min_hit_fraction: f64,
    /// Above this ratio of standard deviations along and across: ambiguous. Default 3 (rooms
    /// give about 1, a corridor whose walls the map holds with a few gaps about 6).
    pub max_anisotropy: f64,
    /// Smoothing of the fine map, in cells. Default 1.
    pub sigma_cells: f64,
    /// Smoothing of the coarse map (and the coarse search's step), in fine sigmas. Default 2.
    pub coarse_scale: usize,
    /// The odometry prediction's pull in the refinement is its information, `Σ_pred⁻¹`, with
    /// `Σ_pred` the odometry model's growth since the last good match (below) plus a floor,
    /// weighed against the scan as if each beam end were off its wall by `point_sigma_m`
    /// (the laser's noise and the map's own error together, correlated along a wall).
    /// Defaults 0.02 m, floors 0.005 m and 0.002 rad. Odometry is trusted over a few
    /// centimetres of travel, the scan over metres: the map frame walks far less than with a
    /// fixed weak pull, and a corridor still holds.
    pub point_sigma_m: f64,
    pub prior_floor_xy_m: f64,
    pub prior_floor_theta_rad: f64,
    /// Growth of the pose covariance between matches (random part of the robot's odometry
    /// drift, as in `drivers::OdometryNoise`): per square root of metre, of radian, of metre.
    pub odometry_translation_sigma_per_sqrt_m: f64,
    pub odometry_rotation_sigma_per_sqrt_rad: f64,
    pub odometry_rotation_sigma_per_sqrt_m: f64,
    /// How far the map frame itself may be from the building's (the error scan-to-map
    /// matching cannot see: the map was built from poses that were themselves a little off,
    /// and without loop closure nothing pulls it back). Position: `σ² = σ₀² + k² d`, `d` the
    /// distance travelled; heading likewise. Defaults 0.015 m, 0.001 m/√m, 0.003 rad,
    /// 0.0003 rad/√m: measured on pacom and the office world with the default drift (seeds
    /// 1-3, 6300 poses), 97 % of true positions and headings lie inside the 95 % regions.
    pub map_frame_sigma_m: f64,
    pub map_frame_sigma_per_sqrt_m: f64,
    pub map_frame_heading_sigma_rad: f64,
    pub map_frame_heading_sigma_per_sqrt_m: f64,
    /// The engine's motion filter (`motion_filter.rs`): a scan is matched (and mapped) once
    /// odometry has moved `match_travel_m` or turned `match_turn_rad` since the last matched
    /// scan, or `match_interval_s` after it; the others are placed by odometry and the
    /// current correction. Defaults 0.3 m, 0.3 rad, 5 s (about one scan in eight at the
    /// built-in robot's speeds; odometry's default drift over them is under a centimetre and
    /// 0.01 rad, far inside the search window); all zero matches every scan.
    /// [`Localizer::localize`] itself matches every scan it is given.
    pub match_travel_m: f64,
    pub match_turn_rad: f64,
    pub match_interval_s: f64,
    /// Online calibration of odometry's distance scale (`odometry_scale.rs`): the prior's
    /// standard deviation on the scale (how far off a base's calibration may be; 0 turns it
    /// off) and the travel over which old evidence fades. Defaults 0 (off) and 200 m; the
    /// log replay uses 0.01. Off in missions: on willow.json with it the default mission
    /// ended `exhausted` at 20 % of the floor on seed 2 (793 s) and mapped worse on seed 1,
    /// which I have not explained.
    pub odometry_scale_prior_sigma: f64,
    pub odometry_scale_memory_m: f64,
}

impl Default for LocalizationParams {
    fn default() -> Self {
        Self {
            mode: LocalizationMode::ScanMatching,
            search_xy_m: 0.2,
            search_theta_rad: 0.15,
            max_points: 180,
            max_range_m: 20.0,
            min_points: 30,
            min_hit_fraction: 0.5,
            max_anisotropy: 3.0,
            sigma_cells: 1.5,
            coarse_scale: 2,
            point_sigma_m: 0.02,
            prior_floor_xy_m: 0.005,
            prior_floor_theta_rad: 0.002,
            odometry_translation_sigma_per_sqrt_m: 0.01,
            odometry_rotation_sigma_per_sqrt_rad: 0.01,
            odometry_rotation_sigma_per_sqrt_m: 0.005,
            map_frame_sigma_m: 0.015,
            map_frame_sigma_per_sqrt_m: 0.001,
            map_frame_heading_sigma_rad: 0.003,
            map_frame_heading_sigma_per_sqrt_m: 0.0003,
            match_travel_m: 0.3,
            match_turn_rad: 0.3,
            match_interval_s: 5.0,
            odometry_scale_prior_sigma: 0.0,
            odometry_scale_memory_m: 200.0,
        }
    }
}

impl LocalizationParams {
    pub fn validate(&self) -> Result<(), String> {
        let positive = [
            ("search_xy_m", self.search_xy_m),
            ("search_theta_rad", self.search_theta_rad),
            ("max_range_m", self.max_range_m),
            ("max_anisotropy", self.max_anisotropy),
            ("sigma_cells", self.sigma_cells),
            ("point_sigma_m", self.point_sigma_m),
            ("prior_floor_xy_m", self.prior_floor_xy_m),
            ("prior_floor_theta_rad", self.prior_floor_theta_rad),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("localization.{name} must be positive, got {v}"));
            }
        }
        for (name, v) in [
            (
                "odometry_translation_sigma_per_sqrt_m",
                self.odometry_translation_sigma_per_sqrt_m,
            ),
            (
                "odometry_rotation_sigma_per_sqrt_rad",
                self.odometry_rotation_sigma_per_sqrt_rad,
            ),
            (
                "odometry_rotation_sigma_per_sqrt_m",
                self.odometry_rotation_sigma_per_sqrt_m,
            ),
            ("map_frame_sigma_m", self.map_frame_sigma_m),
            (
                "map_frame_sigma_per_sqrt_m",
                self.map_frame_sigma_per_sqrt_m,
            ),
            (
                "map_frame_heading_sigma_rad",
                self.map_frame_heading_sigma_rad,
            ),
            (
                "map_frame_heading_sigma_per_sqrt_m",
                self.map_frame_heading_sigma_per_sqrt_m,
            ),
            ("match_travel_m", self.match_travel_m),
            ("match_turn_rad", self.match_turn_rad),
            ("match_interval_s", self.match_interval_s),
            (
                "odometry_scale_prior_sigma",
                self.odometry_scale_prior_sigma,
            ),
            ("odometry_scale_memory_m", self.odometry_scale_memory_m),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("localization.{name} must be non-negative, got {v}"));
            }
        }
        if !(0.0..=1.0).contains(&self.min_hit_fraction) {
            return Err(format!(
                "localization.min_hit_fraction must be in [0, 1], got {}",
                self.min_hit_fraction
            ));
        }
        if self.search_xy_m > 5.0 || self.search_theta_rad > std::f64::consts::PI {
            return Err("localization: the search window is at most 5 m and pi rad".into());
        }
        if self.max_points < 3 || self.min_points < 3 || self.coarse_scale == 0 {
            return Err(
                "localization: max_points and min_points at least 3, coarse_scale at least 1"
                    .into(),
            );
        }
        if self.coarse_scale > 16 || self.sigma_cells > 20.0 {
            return Err("localization: coarse_scale at most 16, sigma_cells at most 20".into());
        }
        Ok(())
    }
}

/// Counts over a mission.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct LocalizationStats {
    pub scans: u64,
    /// Scans placed at a matched pose.
    pub matched: u64,
    /// Scans whose match failed (placed at the odometry pose).
    pub failed: u64,
    /// Runs of consecutive failed scans (one event each).
    pub failure_runs: u64,
}

/// A run of consecutive failed matches: when it began, why its first scan failed, and how
/// many scans it lasted (so far).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LocalizationEvent {
    pub t_s: f64,
    pub failure: MatchFailure,
    pub scans: u64,
}

/// Events kept; later runs are still counted in the stats.
const MAX_EVENTS: usize = 1000;

#[derive(Debug, Clone)]
pub struct Localizer {
    params: LocalizationParams,
    matcher: ScanMatcher,
    map_from_odom: Pose2,
    /// Covariance of the pose in the map (x, y, θ) at `last_odom`.
    covariance: Matrix3<f64>,
    last_odom: Option<Pose2>,
    /// Distance travelled by odometry, for the map frame's drift.
    travelled_m: f64,
    /// Odometry at the last good match (the prior's variance grows from there).
    matched_odom: Option<Pose2>,
    stats: LocalizationStats,
    events: Vec<LocalizationEvent>,
    failing: bool,
    /// Whether the current run of failures has its event stored (not past `MAX_EVENTS`).
    run_recorded: bool,
    /// The first failure of a run that began at the latest scan, until taken.
    run_started: Option<MatchFailure>,
    last_match: Option<ScanMatch>,
    odometry_scale: OdometryScale,
    /// The latest good match's odometry pose and pose in the map: the start of the next
    /// scan's prediction. Cleared when the map frame is set from outside.
    anchor: Option<(Pose2, Pose2)>,
}

impl Localizer {
    pub fn new(params: LocalizationParams) -> Self {
        Self {
            params,
            matcher: ScanMatcher::default(),
            map_from_odom: Pose2::default(),
            covariance: Matrix3::zeros(),
            last_odom: None,
            travelled_m: 0.0,
            matched_odom: None,
            stats: LocalizationStats::default(),
            events: Vec::new(),
            failing: false,
            run_recorded: false,
            run_started: None,
            last_match: None,
            odometry_scale: OdometryScale::new(
                params.odometry_scale_prior_sigma,
                params.odometry_scale_memory_m,
            ),
            anchor: None,
        }
    }

    /// Matched metres per odometry metre, as calibrated so far (1 with the calibration off).
    pub fn odometry_scale(&self) -> f64 {
        self.odometry_scale.factor()
    }

    pub fn params(&self) -> &LocalizationParams {
        &self.params
    }

    /// The correction odometry needs: `pose_in_map = map_from_odom ∘ pose_in_odom`.
    pub fn map_from_odom(&self) -> Pose2 {
        self.map_from_odom
    }

    /// Sets the correction from outside (the SLAM's, which matches the scans itself).
    pub fn set_map_from_odom(&mut self, map_from_odom: Pose2) {
        if map_from_odom.is_finite() {
            self.map_from_odom = map_from_odom;
            self.anchor = None;
            self.odometry_scale.reset_anchor();
        }
    }

    pub fn pose_in_map(&self, pose_in_odom: &Pose2) -> Pose2 {
        let p = self.map_from_odom.compose(pose_in_odom);
        Pose2::new(p.x, p.y, drivers::wrap_angle(p.theta))
    }

    /// Covariance of the latest pose in the map (x, y, θ): relative to the map, what a
    /// match (or odometry since the last one) leaves uncertain.
    pub fn covariance(&self) -> Matrix3<f64> {
        self.covariance
    }

    /// Takes the latest pose's covariance from elsewhere (SLAM's front end, which matches in
    /// this localizer's place and whose matches it never sees); non-finite values are ignored.
    pub fn set_covariance(&mut self, covariance: Matrix3<f64>) {
        if covariance.iter().all(|v| v.is_finite()) {
            self.covariance = covariance;
        }
    }

    /// Covariance of the map frame against the building's (x, y, θ), shared by every pose
    /// and so by every sighting: an object seen a hundred times is no better known in the
    /// building than the map around it. With odometry alone the map frame is the odometry
    /// frame and all of the error is in [`covariance`](Self::covariance): zero here.
    pub fn map_frame_covariance(&self) -> Matrix3<f64> {
        let p = &self.params;
        if p.mode == LocalizationMode::Odometry {
            return Matrix3::zeros();
        }
        let d = self.travelled_m;
        let var_xy = p.map_frame_sigma_m.powi(2) + p.map_frame_sigma_per_sqrt_m.powi(2) * d;
        let var_theta = p.map_frame_heading_sigma_rad.powi(2)
            + p.map_frame_heading_sigma_per_sqrt_m.powi(2) * d;
        Matrix3::from_diagonal(&nalgebra::Vector3::new(var_xy, var_xy, var_theta))
    }

    pub fn stats(&self) -> LocalizationStats {
        self.stats
    }

    pub fn events(&self) -> &[LocalizationEvent] {
        &self.events
    }

    /// Why a run of failed matches began, once per run (every run, past `MAX_EVENTS` too).
    pub fn take_failure_run_started(&mut self) -> Option<MatchFailure> {
        self.run_started.take()
    }

    /// The latest successful match.
    pub fn last_match(&self) -> Option<&ScanMatch> {
        self.last_match.as_ref()
    }

    /// Grows the pose covariance by the odometry increment since the last call:
    /// `Σ ← F Σ Fᵀ + Q`, `F` the Jacobian of composing the increment, `Q` its noise.
    pub fn observe_odometry(&mut self, pose_in_odom: &Pose2) {
        let Some(last) = self.last_odom.replace(*pose_in_odom) else {
            return;
        };
        let delta = relative_pose(&last, pose_in_odom);
        let d = delta.x.hypot(delta.y);
        if d.is_finite() {
            self.travelled_m += d;
        }
        let heading = self.pose_in_map(&last).theta;
        let (s, c) = heading.sin_cos();
        let (wx, wy) = (c * delta.x - s * delta.y, s * delta.x + c * delta.y);
        let f = Matrix3::new(1.0, 0.0, -wy, 0.0, 1.0, wx, 0.0, 0.0, 1.0);
        let p = &self.params;
        let var_xy = p.odometry_translation_sigma_per_sqrt_m.powi(2) * d;
        let var_theta = p.odometry_rotation_sigma_per_sqrt_rad.powi(2) * delta.theta.abs()
            + p.odometry_rotation_sigma_per_sqrt_m.powi(2) * d;
        let q = Matrix3::from_diagonal(&nalgebra::Vector3::new(var_xy, var_xy, var_theta));
        let next = f * self.covariance * f.transpose() + q;
        if next.iter().all(|v| v.is_finite()) {
            self.covariance = (next + next.transpose()) * 0.5;
        }
    }

    /// Standard deviations (x and y, θ) of the odometry prediction at `pose_in_odom`: the
    /// odometry model over the motion since the last good match, plus the floors.
    fn prior_sigma(&self, pose_in_odom: &Pose2) -> [f64; 2] {
        let p = &self.params;
        let (d, turn) = match &self.matched_odom {
            Some(last) => {
                let delta = relative_pose(last, pose_in_odom);
                (delta.x.hypot(delta.y), delta.theta.abs())
            }
            None => (0.0, 0.0),
        };
        let var_xy =
            p.prior_floor_xy_m.powi(2) + p.odometry_translation_sigma_per_sqrt_m.powi(2) * d;
        let var_theta = p.prior_floor_theta_rad.powi(2)
            + p.odometry_rotation_sigma_per_sqrt_rad.powi(2) * turn
            + p.odometry_rotation_sigma_per_sqrt_m.powi(2) * d;
        [var_xy.sqrt(), var_theta.sqrt()]
    }

    /// The pose in the map of a scan that is not matched (one the motion filter holds back):
    /// odometry under the current correction. The covariance grows as for any odometry; the
    /// stats, which count the scans given to [`localize`](Self::localize), do not change.
    pub fn place_by_odometry(&mut self, scan: &LaserScan) -> Pose2 {
        self.observe_odometry(&scan.pose_in_odom);
        self.pose_in_map(&scan.pose_in_odom)
    }

    /// The pose in the map at which to integrate `scan`: matched against `grid` in
    /// scan-matching mode (updating `map_from_odom` when the match is good), odometry's
    /// otherwise.
    pub fn localize(&mut self, scan: &LaserScan, grid: &OccupancyGrid) -> Pose2 {
        self.localize_versioned(scan, grid, None)
    }

    /// As [`localize`](Self::localize), with the version of `grid` named (it must change
    /// whenever the grid does), so that the matcher can reuse its fields between scans.
    pub fn localize_versioned(
        &mut self,
        scan: &LaserScan,
        grid: &OccupancyGrid,
        version: Option<u64>,
    ) -> Pose2 {
        self.observe_odometry(&scan.pose_in_odom);
        // From the latest match, the odometry increment since, its distance calibrated.
        let prior = match &self.anchor {
            Some((odom, pose)) => {
                let p = pose.compose(
                    &self
                        .odometry_scale
                        .correct(&relative_pose(odom, &scan.pose_in_odom)),
                );
                Pose2::new(p.x, p.y, drivers::wrap_angle(p.theta))
            }
            None => self.pose_in_map(&scan.pose_in_odom),
        };
        self.stats.scans += 1;
        // The first scan makes the map: nothing to match against yet.
        if self.params.mode == LocalizationMode::Odometry || grid.geometry().is_empty() {
            return prior;
        }
        let prior_sigma = self.prior_sigma(&scan.pose_in_odom);
        let points = scan_points(scan, self.params.max_range_m, self.params.max_points);
        match self.matcher.match_versioned(
            &self.params,
            grid,
            version,
            &points,
            &prior,
            prior_sigma,
        ) {
            Ok(m) => {
                self.matched_odom = Some(scan.pose_in_odom);
                self.stats.matched += 1;
                self.failing = false;
                let map_from_odom =
                    m.pose.to_isometry() * scan.pose_in_odom.to_isometry().inverse();
                self.map_from_odom = Pose2::from_isometry(&map_from_odom);
                self.covariance = m.covariance;
                self.odometry_scale.observe_match(
                    &scan.pose_in_odom,
                    &m.pose,
                    &m.covariance,
                    self.params.odometry_translation_sigma_per_sqrt_m,
                );
                self.anchor = Some((scan.pose_in_odom, m.pose));
                self.last_match = Some(m);
                m.pose
            }
            Err(failure) => {
                self.stats.failed += 1;
                let pose = prior;
                if self.failing {
                    if let (true, Some(last)) = (self.run_recorded, self.events.last_mut()) {
                        last.scans += 1;
                    }
                } else {
                    self.failing = true;
                    self.stats.failure_runs += 1;
                    self.run_started = Some(failure);
                    self.run_recorded = self.events.len() < MAX_EVENTS;
                    if self.run_recorded {
                        self.events.push(LocalizationEvent {
                            t_s: scan.stamp_s,
                            failure,
                            scans: 1,
                        });
                    }
                }
                pose
            }
        }
    }
}
