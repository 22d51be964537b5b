//! The coarse search: every pose of a window around the prior, on a lattice of `step_m`
//! and an angle step that moves the farthest point by half a cell, scored by the mean of the
//! field's values at the scan's points less a motion prior (`PRIOR_PENALTY` at the window's
//! edge), so that a pose far from odometry must be clearly better to win: near-ties along a
//! corridor stay at the prior. Robust to a poor prior; precise to a cell only.

use drivers::Pose2;

use super::field::LikelihoodField;

/// How far around the prior the search looks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchWindow {
    pub xy_m: f64,
    pub theta_rad: f64,
}

/// The best pose of the lattice and its mean score per point (0 to 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoarseResult {
    pub pose: Pose2,
    pub score: f64,
}

/// Angle steps are bounded so that a scan of close points cannot make the search huge.
const MIN_ANGLE_STEP_RAD: f64 = 0.002;
const MAX_ANGLE_STEP_RAD: f64 = 0.05;
/// The angle step moves the farthest point by this many lattice steps. (A whole step halved
/// the search's time and gave the same Intel trajectories, but on willow.json the default
/// mission ended `exhausted` at 592 s and 1436 s, against a timeout at 8000 s with 95 % of
/// the floor mapped at half a step: a doorway closed by a slightly wrong match.)
const ANGLE_STEP_CELLS: f64 = 0.5;
/// Score given up at the window's edge (a mean field value, so 0.05 is 5 % of the points).
const PRIOR_PENALTY: f64 = 0.05;

pub fn search(
    field: &LikelihoodField,
    points: &[[f64; 2]],
    prior: &Pose2,
    window: SearchWindow,
    step_m: f64,
) -> CoarseResult {
    let res = step_m.max(field.resolution_m());
    let reach_m = points
        .iter()
        .map(|p| p[0].hypot(p[1]))
        .fold(0.0_f64, f64::max)
        .max(res);
    let angle_step =
        (ANGLE_STEP_CELLS * res / reach_m).clamp(MIN_ANGLE_STEP_RAD, MAX_ANGLE_STEP_RAD);
    let n_theta = (window.theta_rad / angle_step).ceil().max(0.0) as i64;
    let n_xy = (window.xy_m / res).round().max(0.0) as i64;
    let n = points.len().max(1) as f64;
    let mut best = CoarseResult {
        pose: *prior,
        score: f64::NEG_INFINITY,
    };
    let mut rotated = vec![[0.0; 2]; points.len()];
    // Order: angle, then x, then y from the prior outwards, so ties keep the pose closest to
    // the prior (strictly better scores only replace the best).
    let penalty = |dx: f64, dy: f64, dt: f64| {
        PRIOR_PENALTY
            * ((dx * dx + dy * dy) / window.xy_m.powi(2).max(1e-12)
                + dt * dt / window.theta_rad.powi(2).max(1e-12))
    };
    for kt in ordered(n_theta) {
        let dt = kt as f64 * angle_step;
        let theta = prior.theta + dt;
        let (s, c) = theta.sin_cos();
        for (r, p) in rotated.iter_mut().zip(points) {
            *r = field.to_cells(prior.x + c * p[0] - s * p[1], prior.y + s * p[0] + c * p[1]);
        }
        let cells_per_m = 1.0 / field.resolution_m();
        for kx in ordered(n_xy) {
            let dx = kx as f64 * res;
            let du = dx * cells_per_m;
            for ky in ordered(n_xy) {
                let dy = ky as f64 * res;
                let dv = dy * cells_per_m;
                let score: f64 = rotated
                    .iter()
                    .map(|r| field.nearest_in_cells(r[0] + du, r[1] + dv))
                    .sum::<f64>()
                    / n
                    - penalty(dx, dy, dt);
                if score > best.score {
                    best = CoarseResult {
                        pose: Pose2::new(prior.x + dx, prior.y + dy, theta),
                        score,
                    };
                }
            }
        }
    }
    if best.score == f64::NEG_INFINITY {
        best.score = 0.0;
    }
    best
}

/// 0, 1, -1, 2, -2, ... n, -n.
fn ordered(n: i64) -> impl Iterator<Item = i64> {
    (0..=2 * n).map(|k| if k % 2 == 1 { (k + 1) / 2 } else { -(k / 2) })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lattice_order_starts_at_the_prior() {
        assert_eq!(ordered(2).collect::<Vec<_>>(), vec![0, 1, -1, 2, -2]);
        assert_eq!(ordered(0).collect::<Vec<_>>(), vec![0]);
    }
}
