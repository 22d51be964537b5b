//! Gauss-Newton refinement (with Levenberg damping) of a pose on a smoothed map: minimise
//! `Σ (1 - F(T(ξ) p_i)) + w_xy |t - t_odom|² + w_θ (θ - θ_odom)²` over `ξ = (x, y, θ)`.
//! With `F = exp(-d²/2σ²)` the map term is the Welsch robust loss of each beam end's distance
//! `d` to its wall: `d²/2σ²` near the wall (point-to-line ICP, quadratic at the optimum, so
//! the prior cannot outweigh it there as it did a loss that was quartic there), bounded far
//! from it (an outlier pulls little). It is minimised as iteratively reweighted least squares
//! of the point-to-wall offsets, weights `F`. The pull toward the odometry prediction (as
//! Cartographer's translation and rotation weights) holds the pose where the scan says little
//! (along a corridor) and is about a percent of the map's pull elsewhere. The scan's own
//! normal matrix is kept: it is the information the scan gives about the pose.

use drivers::Pose2;
use nalgebra::{Matrix3, Vector3};

use super::field::LikelihoodField;

/// The pull toward the odometry prediction: weights of its squared offsets in the cost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PriorWeights {
    pub pose: Pose2,
    pub xy: f64,
    pub theta: f64,
}

/// A refined pose with what the covariance and the failure checks need.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Refinement {
    pub pose: Pose2,
    /// `Σ F_i J_iᵀ P_i J_i` at `pose` (J: the beam end's derivative by x, y, θ, P: the
    /// directions its wall measures), the scan's part only (no prior): its information about
    /// the pose per unit of residual variance.
    pub information: Matrix3<f64>,
    /// Weighted mean squared distance of the beam ends to their walls (m²).
    pub residual_var_m2: f64,
}

/// The scan's cost, its Gauss-Newton normal matrix and the descent side `-∇cost` at `pose`;
/// `information` and the weighted residual variance for `Refinement`.
struct Linearised {
    cost: f64,
    h: Matrix3<f64>,
    b: Vector3<f64>,
    information: Matrix3<f64>,
    residual_var_m2: f64,
}

fn linearise(field: &LikelihoodField, points: &[[f64; 2]], pose: &Pose2) -> Linearised {
    let (s, c) = pose.theta.sin_cos();
    let inv_sigma2 = 1.0 / field.sigma2_m2();
    let mut information = Matrix3::zeros();
    let mut b = Vector3::zeros();
    let (mut cost, mut weight, mut weighted_d2) = (0.0, 0.0, 0.0);
    for p in points {
        let (rx, ry) = (c * p[0] - s * p[1], s * p[0] + c * p[1]);
        let sample = field.sample(pose.x + rx, pose.y + ry);
        let v = sample.value;
        cost += 1.0 - v;
        if v <= 0.0 {
            continue;
        }
        let [pxx, pxy, pyy] = sample.projector;
        let [ex, ey] = sample.offset_m;
        // J = [[1, 0, -ry], [0, 1, rx]]; Jᵀ P J and Jᵀ e written out.
        let (ax, ay) = (pxx, pxy); // P column x
        let (bx, by) = (pxy, pyy); // P column y
        let (tx, ty) = (-ry * ax + rx * bx, -ry * ay + rx * by); // P (-ry, rx)
        let ptt = -ry * tx + rx * ty;
        let j = Matrix3::new(pxx, pxy, tx, pxy, pyy, ty, tx, ty, ptt);
        information += j * v;
        b -= Vector3::new(ex, ey, -ry * ex + rx * ey) * (v * inv_sigma2);
        weight += v;
        weighted_d2 += v * (ex * ex + ey * ey);
    }
    Linearised {
        cost,
        h: information * inv_sigma2,
        b,
        information,
        residual_var_m2: if weight > 0.0 {
            weighted_d2 / weight
        } else {
            0.0
        },
    }
}

/// The prior's cost, Hessian and descent side at `pose`.
fn prior_terms(prior: &PriorWeights, pose: &Pose2) -> (f64, Matrix3<f64>, Vector3<f64>) {
    let e = Vector3::new(
        pose.x - prior.pose.x,
        pose.y - prior.pose.y,
        drivers::wrap_angle(pose.theta - prior.pose.theta),
    );
    let w = Vector3::new(prior.xy, prior.xy, prior.theta);
    let cost = w[0] * e[0] * e[0] + w[1] * e[1] * e[1] + w[2] * e[2] * e[2];
    (
        cost,
        Matrix3::from_diagonal(&(w * 2.0)),
        -w.component_mul(&e) * 2.0,
    )
}

fn cost_at(
    field: &LikelihoodField,
    points: &[[f64; 2]],
    pose: &Pose2,
    prior: &PriorWeights,
) -> f64 {
    let (s, c) = pose.theta.sin_cos();
    prior_terms(prior, pose).0
        + points
            .iter()
            .map(|p| {
                1.0 - field
                    .sample(pose.x + c * p[0] - s * p[1], pose.y + s * p[0] + c * p[1])
                    .value
            })
            .sum::<f64>()
}

/// Refines `start` for up to `iterations` accepted or rejected steps.
pub fn refine(
    field: &LikelihoodField,
    points: &[[f64; 2]],
    start: &Pose2,
    prior: &PriorWeights,
    iterations: usize,
) -> Refinement {
    let mut pose = *start;
    let full = |pose: &Pose2| {
        let scan = linearise(field, points, pose);
        let (pc, ph, pb) = prior_terms(prior, pose);
        (scan.cost + pc, scan.h + ph, scan.b + pb, scan)
    };
    let (mut cost, mut h, mut b, mut scan) = full(&pose);
    let mut damping = 1e-3;
    for _ in 0..iterations {
        let mut damped = h;
        for k in 0..3 {
            damped[(k, k)] += damping * h[(k, k)].max(1e-9);
        }
        let Some(step) = damped.try_inverse().map(|inv| inv * b) else {
            break;
        };
        if !step.iter().all(|v| v.is_finite()) {
            break;
        }
        let candidate = Pose2::new(pose.x + step[0], pose.y + step[1], pose.theta + step[2]);
        let candidate_cost = cost_at(field, points, &candidate, prior);
        if candidate_cost < cost {
            pose = candidate;
            (cost, h, b, scan) = full(&pose);
            damping = (damping * 0.3).max(1e-6);
            if step[0].abs() + step[1].abs() < 1e-5 && step[2].abs() < 1e-5 {
                break;
            }
        } else {
            damping *= 10.0;
            if damping > 1e4 {
                break;
            }
        }
    }
    Refinement {
        pose,
        information: scan.information,
        residual_var_m2: scan.residual_var_m2,
    }
}
