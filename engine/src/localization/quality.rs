//! How much to trust a match: its covariance from the optimiser's normal matrix, and the
//! checks that turn a bad match into a failure (too few points, too little overlap with the
//! map, too few of them on walls, an optimum that slides along one axis).

use nalgebra::{Matrix2, Matrix3};
use serde::Serialize;

/// Why a scan could not be matched; the engine then trusts odometry for that scan.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum MatchFailure {
    /// Fewer usable beam ends than `min_points`.
    TooFewPoints { points: usize },
    /// Fewer than `min_points` beam ends fell on the known part of the map.
    TooLittleOverlap { known: usize },
    /// Too small a fraction of the beam ends on the known map landed on a wall.
    TooFewHits { fraction: f64 },
    /// The optimum is a valley: the position is poorly determined along `axis` (a unit
    /// vector in the map frame); `ratio` is the standard deviation along it over the one
    /// across it.
    Ambiguous { axis: [f64; 2], ratio: f64 },
    /// The optimiser left the search window.
    Diverged { moved_m: f64, turned_rad: f64 },
}

impl std::fmt::Display for MatchFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::TooFewPoints { points } => write!(f, "too few beam ends ({points})"),
            Self::TooLittleOverlap { known } => {
                write!(f, "too little overlap with the map ({known} beam ends)")
            }
            Self::TooFewHits { fraction } => {
                write!(f, "too few beam ends on walls ({:.0} %)", fraction * 100.0)
            }
            Self::Ambiguous { axis, ratio } => write!(
                f,
                "ambiguous along ({:.2}, {:.2}), {ratio:.1} times less certain than across",
                axis[0], axis[1]
            ),
            Self::Diverged {
                moved_m,
                turned_rad,
            } => write!(
                f,
                "the optimum left the search window ({moved_m:.2} m, {turned_rad:.2} rad)"
            ),
        }
    }
}

/// Smallest covariance a match reports: the grid's own quantisation and what the linearised
/// residuals cannot see.
const FLOOR_XY_M2: f64 = 0.01 * 0.01;
const FLOOR_THETA_RAD2: f64 = 0.005 * 0.005;
/// Residual variance assumed at least: the laser's noise and the map's own spread.
const MIN_RESIDUAL_VAR_M2: f64 = 0.01 * 0.01;

/// `s² I⁻¹` plus a floor, `I` the scan's information per unit residual variance and `s²` the
/// residual variance per degree of freedom (of `points`); `None` when `I` is singular.
pub fn covariance(
    information: &Matrix3<f64>,
    residual_var_m2: f64,
    points: usize,
) -> Option<Matrix3<f64>> {
    let inverse = information.try_inverse()?;
    let n = points.max(4) as f64;
    let s2 = (residual_var_m2 * n / (n - 3.0)).max(MIN_RESIDUAL_VAR_M2);
    let mut c = inverse * s2;
    c = (c + c.transpose()) * 0.5;
    c[(0, 0)] += FLOOR_XY_M2;
    c[(1, 1)] += FLOOR_XY_M2;
    c[(2, 2)] += FLOOR_THETA_RAD2;
    c.iter().all(|v| v.is_finite()).then_some(c)
}

/// Eigenvalues (largest first) and the unit eigenvector of the largest of a symmetric 2x2.
pub fn eigen_2x2(m: &Matrix2<f64>) -> (f64, f64, [f64; 2]) {
    let (a, b, c) = (m[(0, 0)], 0.5 * (m[(0, 1)] + m[(1, 0)]), m[(1, 1)]);
    let mean = 0.5 * (a + c);
    let spread = (0.25 * (a - c) * (a - c) + b * b).sqrt();
    let (big, small) = (mean + spread, mean - spread);
    let v = if b.abs() > 1e-300 {
        [b, big - a]
    } else if a >= c {
        [1.0, 0.0]
    } else {
        [0.0, 1.0]
    };
    let n = v[0].hypot(v[1]);
    (big, small, [v[0] / n, v[1] / n])
}

/// The direction along which the match slides, if its position is `max_ratio` times less
/// certain along it than across. A singular normal matrix slides along its null direction.
pub fn ambiguity(hessian: &Matrix3<f64>, max_ratio: f64) -> Option<MatchFailure> {
    let marginal = match hessian.try_inverse() {
        Some(inv) => Matrix2::new(inv[(0, 0)], inv[(0, 1)], inv[(1, 0)], inv[(1, 1)]),
        None => {
            // Information only: its weakest direction is the one to report.
            let info = Matrix2::new(
                hessian[(0, 0)],
                hessian[(0, 1)],
                hessian[(1, 0)],
                hessian[(1, 1)],
            );
            let (_, _, strong) = eigen_2x2(&info);
            return Some(MatchFailure::Ambiguous {
                axis: [-strong[1], strong[0]],
                ratio: f64::INFINITY,
            });
        }
    };
    let (big, small, axis) = eigen_2x2(&marginal);
    let ratio = if small > 0.0 {
        (big / small).sqrt()
    } else {
        f64::INFINITY
    };
    (ratio > max_ratio || !ratio.is_finite()).then_some(MatchFailure::Ambiguous { axis, ratio })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigen_of_a_diagonal_and_a_rotated_matrix() {
        let (big, small, v) = eigen_2x2(&Matrix2::new(1.0, 0.0, 0.0, 4.0));
        assert_eq!((big, small), (4.0, 1.0));
        assert_eq!(v, [0.0, 1.0]);
        let (big, small, v) = eigen_2x2(&Matrix2::new(2.5, 1.5, 1.5, 2.5));
        assert!((big - 4.0).abs() < 1e-12 && (small - 1.0).abs() < 1e-12);
        assert!((v[0] - v[1]).abs() < 1e-12);
    }

    #[test]
    fn a_valley_is_ambiguous_along_its_floor() {
        // Much information across y, little along x.
        let h = Matrix3::new(1.0, 0.0, 0.0, 0.0, 1e4, 0.0, 0.0, 0.0, 1e3);
        match ambiguity(&h, 8.0) {
            Some(MatchFailure::Ambiguous { axis, ratio }) => {
                assert!(axis[0].abs() > 0.99, "{axis:?}");
                assert!((ratio - 100.0).abs() < 1e-6);
            }
            other => panic!("{other:?}"),
        }
        let round = Matrix3::new(1e4, 0.0, 0.0, 0.0, 2e4, 0.0, 0.0, 0.0, 1e3);
        assert_eq!(ambiguity(&round, 8.0), None);
        let singular = Matrix3::new(0.0, 0.0, 0.0, 0.0, 1e4, 0.0, 0.0, 0.0, 1e3);
        assert!(matches!(
            ambiguity(&singular, 8.0),
            Some(MatchFailure::Ambiguous { axis, .. }) if axis[0].abs() > 0.99
        ));
        assert!(covariance(&singular, 1e-4, 100).is_none());
    }
}
