//! Branch-and-bound correlative matching of a scan against a precomputed submap over a wide
//! window (Hess et al. 2016, algorithm 3): every angle of the window at a step that moves
//! the farthest point by about a cell, every offset on a lattice of cells; candidates are
//! scored on the coarsest level first and split only while their bound beats the best
//! complete match found so far, so most of a large window is never scored at full
//! resolution. Exact: it returns the lattice's best pose, the same as an exhaustive search.

use drivers::Pose2;

use super::multires::Precomputed;

/// How far around the prior the search looks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WideWindow {
    pub xy_m: f64,
    pub theta_rad: f64,
}

/// The best pose and its mean score per point (0 to 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WideMatch {
    pub pose: Pose2,
    pub score: f64,
}

const MIN_ANGLE_STEP_RAD: f64 = 0.002;
const MAX_ANGLE_STEP_RAD: f64 = 0.05;
/// Bounds the work of one search: angles × top-level offsets.
const MAX_ANGLES: usize = 2001;

#[derive(Debug, Clone, Copy)]
struct Candidate {
    angle: usize,
    x: i64,
    y: i64,
    score: u32,
}

struct Search<'a> {
    grids: &'a Precomputed,
    /// The points' cells for each angle, relative to the prior's position.
    cells: Vec<Vec<[i64; 2]>>,
    half_cells: i64,
}

impl Search<'_> {
    fn score(&self, level: usize, angle: usize, x: i64, y: i64) -> u32 {
        self.cells[angle]
            .iter()
            .map(|c| self.grids.at(level, c[0] + x, c[1] + y) as u32)
            .sum()
    }

    /// Depth-first over `candidates` (all at `level`, best first); `best` rises as complete
    /// matches are found.
    fn descend(&self, level: usize, mut candidates: Vec<Candidate>, best: &mut Candidate) {
        candidates.sort_by(|a, b| b.score.cmp(&a.score).then(a.angle.cmp(&b.angle)));
        for c in candidates {
            if c.score <= best.score {
                break;
            }
            if level == 0 {
                *best = c;
                continue;
            }
            let step = 1i64 << (level - 1);
            let mut children = Vec::with_capacity(4);
            for (dx, dy) in [(0, 0), (step, 0), (0, step), (step, step)] {
                let (x, y) = (c.x + dx, c.y + dy);
                if x > self.half_cells || y > self.half_cells {
                    continue;
                }
                let score = self.score(level - 1, c.angle, x, y);
                children.push(Candidate {
                    angle: c.angle,
                    x,
                    y,
                    score,
                });
            }
            self.descend(level - 1, children, best);
        }
    }
}

/// The best pose within `window` of `prior` (both in the submap's frame) whose mean score
/// beats `min_score` (0 to 1), or `None`.
pub fn search_wide(
    grids: &Precomputed,
    points: &[[f64; 2]],
    prior: &Pose2,
    window: WideWindow,
    min_score: f64,
) -> Option<WideMatch> {
    if points.is_empty() || !prior.is_finite() {
        return None;
    }
    let res = grids.resolution_m();
    let reach_m = points
        .iter()
        .map(|p| p[0].hypot(p[1]))
        .fold(0.0_f64, f64::max)
        .max(res);
    let angle_step = (1.0 - res * res / (2.0 * reach_m * reach_m))
        .clamp(-1.0, 1.0)
        .acos()
        .clamp(MIN_ANGLE_STEP_RAD, MAX_ANGLE_STEP_RAD);
    let n_theta = ((window.theta_rad.max(0.0) / angle_step).ceil() as usize).min(MAX_ANGLES / 2);
    let half_cells = (window.xy_m.max(0.0) / res).ceil() as i64;
    let origin = grids.origin();
    let cells: Vec<Vec<[i64; 2]>> = (0..=2 * n_theta)
        .map(|k| {
            let theta = prior.theta + (k as f64 - n_theta as f64) * angle_step;
            let (s, c) = theta.sin_cos();
            points
                .iter()
                .map(|p| {
                    let (x, y) = (prior.x + c * p[0] - s * p[1], prior.y + s * p[0] + c * p[1]);
                    [
                        (x / res).floor() as i64 - origin[0],
                        (y / res).floor() as i64 - origin[1],
                    ]
                })
                .collect()
        })
        .collect();
    let search = Search {
        grids,
        cells,
        half_cells,
    };
    let top = grids.levels() - 1;
    let step = 1i64 << top;
    let mut initial = Vec::new();
    for angle in 0..=2 * n_theta {
        let mut x = -half_cells;
        while x <= half_cells {
            let mut y = -half_cells;
            while y <= half_cells {
                let score = search.score(top, angle, x, y);
                initial.push(Candidate { angle, x, y, score });
                y += step;
            }
            x += step;
        }
    }
    let threshold = (min_score.clamp(0.0, 1.0) * 255.0 * points.len() as f64) as u32;
    let mut best = Candidate {
        angle: 0,
        x: 0,
        y: 0,
        score: threshold,
    };
    search.descend(top, initial, &mut best);
    if best.score <= threshold {
        return None;
    }
    let theta = prior.theta + (best.angle as f64 - n_theta as f64) * angle_step;
    Some(WideMatch {
        pose: Pose2::new(
            prior.x + best.x as f64 * res,
            prior.y + best.y as f64 * res,
            drivers::wrap_angle(theta),
        ),
        score: best.score as f64 / (255.0 * points.len() as f64),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::localization::scan_points;
    use crate::map::grid::tests::scan_from;
    use crate::map::grid::{OccupancyGrid, OccupancyParams};

    /// A room with an L-shaped inner wall so that the scan fixes all three axes.
    fn room_scan() -> drivers::LaserScan {
        // Ranges of a 360° scan in a 6 × 4 m room whose robot stands at (2, 1.5).
        let n = 360;
        let (w, h, rx, ry) = (6.0_f64, 4.0_f64, 2.0_f64, 1.5_f64);
        let ranges: Vec<f32> = (0..n)
            .map(|i| {
                let a = -std::f64::consts::PI + i as f64 * 2.0 * std::f64::consts::PI / n as f64;
                let (c, s) = (a.cos(), a.sin());
                let mut t = f64::INFINITY;
                if c > 1e-9 {
                    t = t.min((w - rx) / c);
                }
                if c < -1e-9 {
                    t = t.min(-rx / c);
                }
                if s > 1e-9 {
                    t = t.min((h - ry) / s);
                }
                if s < -1e-9 {
                    t = t.min(-ry / s);
                }
                // An inner wall at x = 4 from y = 0 to y = 2.
                if c > 1e-9 {
                    let tw = (4.0 - rx) / c;
                    let yw = ry + tw * s;
                    if (0.0..=2.0).contains(&yw) {
                        t = t.min(tw);
                    }
                }
                t as f32
            })
            .collect();
        scan_from(
            -std::f64::consts::PI,
            2.0 * std::f64::consts::PI / n as f64,
            ranges,
        )
    }

    #[test]
    fn the_best_pose_is_found_far_from_a_wrong_prior() {
        let scan = room_scan();
        let truth = Pose2::new(2.0, 1.5, 0.0);
        let mut grid = OccupancyGrid::new(OccupancyParams::default());
        for _ in 0..3 {
            grid.integrate_scan(&scan, &truth).unwrap();
        }
        let grids = Precomputed::new(&grid, 7);
        let points = scan_points(&scan, 20.0, 180);
        let prior = Pose2::new(3.1, 0.8, 0.2);
        let window = WideWindow {
            xy_m: 1.5,
            theta_rad: 0.3,
        };
        let found = search_wide(&grids, &points, &prior, window, 0.5).expect("a match");
        assert!(found.pose.distance_to(&truth) < 0.08, "{found:?}");
        assert!(found.pose.theta.abs() < 0.02, "{found:?}");
        assert!(found.score > 0.8, "{found:?}");
    }

    #[test]
    fn a_scan_of_another_room_scores_under_the_threshold() {
        let scan = room_scan();
        let mut grid = OccupancyGrid::new(OccupancyParams::default());
        grid.integrate_scan(&scan, &Pose2::new(2.0, 1.5, 0.0))
            .unwrap();
        let grids = Precomputed::new(&grid, 7);
        // A scan of a round room of 1.2 m radius.
        let round = scan_from(-std::f64::consts::PI, 0.0175, vec![1.2; 360]);
        let points = scan_points(&round, 20.0, 180);
        let window = WideWindow {
            xy_m: 1.0,
            theta_rad: 0.2,
        };
        assert!(search_wide(&grids, &points, &Pose2::new(2.0, 1.5, 0.0), window, 0.6).is_none());
    }

    #[test]
    fn empty_points_find_nothing() {
        let grid = OccupancyGrid::new(OccupancyParams::default());
        let grids = Precomputed::new(&grid, 4);
        let window = WideWindow {
            xy_m: 1.0,
            theta_rad: 0.2,
        };
        assert!(search_wide(&grids, &[], &Pose2::default(), window, 0.1).is_none());
    }
}
