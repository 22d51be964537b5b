//! Scan-to-map matching: the scan's beam ends, a coarse correlative search around the prior
//! on a coarse smoothed map, Gauss-Newton on the coarse then the fine map, and the checks of
//! `quality.rs`. Buffers are kept between scans.

use drivers::{LaserScan, Pose2};
use nalgebra::{Matrix3, Point2, Vector2};

use super::correlative::{search, SearchWindow};
use super::field::LikelihoodField;
use super::points::scan_points;
use super::quality::{ambiguity, covariance, MatchFailure};
use super::refine::{refine, PriorWeights};
use super::walls::{self, WallPoint};
use super::LocalizationParams;
use crate::map::grid::{Occupancy, OccupancyGrid};

/// A successful match: the scan's pose in the map and its covariance (x, y, θ).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanMatch {
    pub pose: Pose2,
    pub covariance: Matrix3<f64>,
    /// Mean field value at the beam ends after the coarse search (0 to 1).
    pub coarse_score: f64,
    /// Fraction of the beam ends on the known map that landed on a wall.
    pub hit_fraction: f64,
    pub points: usize,
}

/// Refinement iterations per level; a match converges in a handful.
const ITERATIONS: usize = 10;
/// A field value above this is a beam end within about one smoothing sigma of a wall.
const HIT_VALUE: f64 = 0.5;

#[derive(Debug, Clone, Default)]
pub struct ScanMatcher {
    coarse: LikelihoodField,
    fine: LikelihoodField,
    walls: Vec<WallPoint>,
    /// The optimiser's pose for the latest scan, whether or not it passed the checks.
    last_refined: Option<Pose2>,
    /// The map version the fields were built for and the box they cover, when the caller
    /// names versions (`match_versioned`).
    built_for: Option<(u64, Point2<f64>, Point2<f64>)>,
    /// The version named by the previous call.
    last_version: Option<u64>,
}

/// Fields built for a named map version cover this much more on every side, so that the
/// next scans' windows, a few centimetres on, fit inside and reuse them.
const REUSE_MARGIN_M: f64 = 1.0;

impl ScanMatcher {
    /// The optimiser's pose for the latest scan, set once it ran (also for a failed match).
    pub fn last_refined(&self) -> Option<Pose2> {
        self.last_refined
    }

    /// Matches `scan` against `grid`, starting from `prior` (the pose odometry predicts).
    pub fn match_scan(
        &mut self,
        params: &LocalizationParams,
        grid: &OccupancyGrid,
        scan: &LaserScan,
        prior: &Pose2,
        prior_sigma: [f64; 2],
    ) -> Result<ScanMatch, MatchFailure> {
        let points = scan_points(scan, params.max_range_m, params.max_points);
        self.match_versioned(params, grid, None, &points, prior, prior_sigma)
    }

    /// Matches beam ends in the robot frame (a scan's [`scan_points`]) against `grid`: what
    /// `match_scan` does after taking the points, and what loop closure refines with.
    pub fn match_points(
        &mut self,
        params: &LocalizationParams,
        grid: &OccupancyGrid,
        points: &[[f64; 2]],
        prior: &Pose2,
        prior_sigma: [f64; 2],
    ) -> Result<ScanMatch, MatchFailure> {
        self.match_versioned(params, grid, None, points, prior, prior_sigma)
    }

    /// As [`match_points`](Self::match_points), for a caller that names the version of
    /// `grid` (it changes whenever the grid does): while the version stays and the window
    /// fits in the last one's fields, they are reused instead of rebuilt (most of a match's
    /// time; a submap changes only at keyframes).
    pub fn match_versioned(
        &mut self,
        params: &LocalizationParams,
        grid: &OccupancyGrid,
        version: Option<u64>,
        points: &[[f64; 2]],
        prior: &Pose2,
        prior_sigma: [f64; 2],
    ) -> Result<ScanMatch, MatchFailure> {
        self.last_refined = None;
        if points.len() < params.min_points {
            return Err(MatchFailure::TooFewPoints {
                points: points.len(),
            });
        }
        let res = grid.params().resolution_m;
        let coarse_scale = params.coarse_scale.max(1);
        let sigma_fine = params.sigma_cells * res;
        let sigma_coarse = sigma_fine * coarse_scale as f64;
        // The window: where the points can land within the search, plus the kernel.
        let (lo, hi) = points_box(points, prior);
        let reach = points.iter().map(|p| p[0].hypot(p[1])).fold(0.0, f64::max);
        let margin = params.search_xy_m
            + reach * params.search_theta_rad.min(1.0)
            + 3.0 * sigma_coarse
            + 2.0 * res * coarse_scale as f64;
        let (lo, hi) = (
            Point2::new(lo.x - margin, lo.y - margin),
            Point2::new(hi.x + margin, hi.y + margin),
        );
        let mut fine_due = false;
        let reusable = match (version, self.built_for) {
            (Some(v), Some((built, b_lo, b_hi))) => {
                v == built && lo.x >= b_lo.x && lo.y >= b_lo.y && hi.x <= b_hi.x && hi.y <= b_hi.y
            }
            _ => false,
        };
        // The wider fields pay only when the next scans come against the same version: where
        // every scan changes the map (a log whose scans are all keyframes), they are not built.
        let repeated = version.is_some() && version == self.last_version;
        self.last_version = version;
        if !reusable {
            let (lo, hi) = match repeated {
                true => (
                    lo - Vector2::new(REUSE_MARGIN_M, REUSE_MARGIN_M),
                    hi + Vector2::new(REUSE_MARGIN_M, REUSE_MARGIN_M),
                ),
                false => (lo, hi),
            };
            // Walls within the kernel's reach of the window, with the cells that give their
            // normals.
            let pad = Vector2::new(1.0, 1.0) * (3.0 * sigma_coarse + 4.0 * res);
            walls::gather(grid, lo - pad, hi + pad, &mut self.walls);
            let (coarse_res, spacing) = (res * coarse_scale as f64, res);
            // The coarse search reads the coarse level's centre values; the fine level is
            // sampled.
            self.coarse
                .rebuild(true, &self.walls, spacing, coarse_res, sigma_coarse, lo, hi);
            if repeated || version.is_none() {
                self.fine
                    .rebuild(false, &self.walls, spacing, res, sigma_fine, lo, hi);
                self.built_for = version.map(|v| (v, lo, hi));
            } else {
                // A map that changed since the last scan (a keyframe per scan): the fine field
                // is built after the coarse stage, over where the points can still land, not
                // over every rotation of the window (a third of its cells), and never reused.
                self.built_for = None;
                fine_due = true;
            }
        }
        let window = SearchWindow {
            xy_m: params.search_xy_m,
            theta_rad: params.search_theta_rad,
        };
        let coarse = search(&self.coarse, points, prior, window, sigma_coarse);
        // Only the points that land on the known map pull the optimiser: a wall seen for the
        // first time ends where the map's wall ends, and the field there would pull the new
        // part of the scan back onto the old (a spinning robot under-rotated every scan).
        let on_map = on_known_map(grid, points, &coarse.pose);
        if on_map.len() < params.min_points {
            return Err(MatchFailure::TooLittleOverlap {
                known: on_map.len(),
            });
        }
        // The refinement's cost is in units of 1/(2σ_field²) per squared metre of a point's
        // offset; a point's offset of `point_sigma_m` is one unit of χ², so the prior's
        // information converts by `point_sigma_m² / (2σ_field²)`.
        let units = |sigma_field: f64| params.point_sigma_m.powi(2) / (2.0 * sigma_field.powi(2));
        let pull = |sigma_field: f64| PriorWeights {
            pose: *prior,
            xy: units(sigma_field) / prior_sigma[0].max(1e-6).powi(2),
            theta: units(sigma_field) / prior_sigma[1].max(1e-6).powi(2),
        };
        let mid = refine(
            &self.coarse,
            &on_map,
            &coarse.pose,
            &pull(sigma_coarse),
            ITERATIONS,
        );
        if fine_due {
            // Where the points land at the coarse stage's pose, with room for the fine stage
            // to move (the coarse field's σ, three times over) and the kernel.
            let (lo, hi) = points_box(points, &mid.pose);
            let margin =
                Vector2::new(1.0, 1.0) * (3.0 * sigma_coarse + 3.0 * sigma_fine + 2.0 * res);
            self.fine.rebuild(
                false,
                &self.walls,
                res,
                res,
                sigma_fine,
                lo - margin,
                hi + margin,
            );
        }
        let fine = refine(
            &self.fine,
            &on_map,
            &mid.pose,
            &pull(sigma_fine),
            ITERATIONS,
        );
        let pose = Pose2::new(
            fine.pose.x,
            fine.pose.y,
            drivers::wrap_angle(fine.pose.theta),
        );
        self.last_refined = Some(pose);
        let moved_m = pose.distance_to(prior);
        let turned_rad = drivers::wrap_angle(pose.theta - prior.theta).abs();
        let slack = 2.0 * res * coarse_scale as f64;
        if moved_m > params.search_xy_m * std::f64::consts::SQRT_2 + slack
            || turned_rad > params.search_theta_rad + 0.05
        {
            return Err(MatchFailure::Diverged {
                moved_m,
                turned_rad,
            });
        }
        let (s, c) = pose.theta.sin_cos();
        let (mut known, mut hits) = (0usize, 0usize);
        for p in points {
            let (x, y) = (pose.x + c * p[0] - s * p[1], pose.y + s * p[0] + c * p[1]);
            let value = self.fine.sample(x, y).value;
            let cell = grid.geometry().cell_of(Point2::new(x, y));
            if value > 0.0 || grid.state(cell) != Occupancy::Unknown {
                known += 1;
                if value > HIT_VALUE {
                    hits += 1;
                }
            }
        }
        if known < params.min_points {
            return Err(MatchFailure::TooLittleOverlap { known });
        }
        let hit_fraction = hits as f64 / known as f64;
        if hit_fraction < params.min_hit_fraction {
            return Err(MatchFailure::TooFewHits {
                fraction: hit_fraction,
            });
        }
        if let Some(failure) = ambiguity(&fine.information, params.max_anisotropy) {
            return Err(failure);
        }
        let covariance = covariance(&fine.information, fine.residual_var_m2, on_map.len()).ok_or(
            MatchFailure::Ambiguous {
                axis: [1.0, 0.0],
                ratio: f64::INFINITY,
            },
        )?;
        Ok(ScanMatch {
            pose,
            covariance,
            coarse_score: coarse.score,
            hit_fraction,
            points: points.len(),
        })
    }
}

/// The box holding `pose`'s position and `points` placed at `pose`.
fn points_box(points: &[[f64; 2]], pose: &Pose2) -> (Point2<f64>, Point2<f64>) {
    let (s, c) = pose.theta.sin_cos();
    let (mut lo, mut hi) = (pose.position(), pose.position());
    for p in points {
        let w = Point2::new(pose.x + c * p[0] - s * p[1], pose.y + s * p[0] + c * p[1]);
        lo = Point2::new(lo.x.min(w.x), lo.y.min(w.y));
        hi = Point2::new(hi.x.max(w.x), hi.y.max(w.y));
    }
    (lo, hi)
}

/// The points whose cell, placed at `pose`, the map knows (free or occupied).
fn on_known_map(grid: &OccupancyGrid, points: &[[f64; 2]], pose: &Pose2) -> Vec<[f64; 2]> {
    let (s, c) = pose.theta.sin_cos();
    points
        .iter()
        .filter(|p| {
            let w = Point2::new(pose.x + c * p[0] - s * p[1], pose.y + s * p[0] + c * p[1]);
            grid.state(grid.geometry().cell_of(w)) != Occupancy::Unknown
        })
        .copied()
        .collect()
}
