//! Uncertainty ellipses from 2-D covariances.

use nalgebra::{Matrix2, Point2};
use serde::Serialize;

/// Chi-square quantile with 2 degrees of freedom at 95 %: a Gaussian's 95 % region is
/// `d^T Sigma^-1 d <= 5.991`.
pub const CHI2_2DOF_95: f64 = 5.991_464_547_107_979;

/// The region holding the object's true position with probability `confidence`, if the
/// estimate's Gaussian model holds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Ellipse {
    pub center: [f64; 2],
    pub semi_major_m: f64,
    pub semi_minor_m: f64,
    /// Direction of the major axis, counter-clockwise from +x, in (-pi/2, pi/2].
    pub angle_rad: f64,
    pub confidence: f64,
}

impl Ellipse {
    /// The 95 % ellipse of `covariance` around `center` (eigen-decomposition: semi-axes are
    /// `sqrt(chi2 * lambda)`, the major axis is the eigenvector of the larger eigenvalue).
    pub fn at_95(center: Point2<f64>, covariance: &Matrix2<f64>) -> Self {
        let (l_major, l_minor, angle_rad) = eigen(covariance);
        Self {
            center: [center.x, center.y],
            semi_major_m: (CHI2_2DOF_95 * l_major).sqrt(),
            semi_minor_m: (CHI2_2DOF_95 * l_minor).sqrt(),
            angle_rad,
            confidence: 0.95,
        }
    }

    /// Unit vector along the minor axis.
    pub fn minor_axis(&self) -> [f64; 2] {
        let a = self.angle_rad + std::f64::consts::FRAC_PI_2;
        [a.cos(), a.sin()]
    }
}

/// Larger and smaller eigenvalue (clamped at zero) of a symmetric 2x2 matrix and the angle of
/// the larger one's eigenvector. Closed form: stable for the near-isotropic case, where a
/// generic solver's eigenvector order is arbitrary.
fn eigen(m: &Matrix2<f64>) -> (f64, f64, f64) {
    let (a, b, c) = (m[(0, 0)], 0.5 * (m[(0, 1)] + m[(1, 0)]), m[(1, 1)]);
    let mean = 0.5 * (a + c);
    let radius = (0.25 * (a - c) * (a - c) + b * b).sqrt();
    let angle = 0.5 * (2.0 * b).atan2(a - c);
    ((mean + radius).max(0.0), (mean - radius).max(0.0), angle)
}

/// Whether `point` lies inside the ellipse of `covariance` around `center` at chi-square
/// threshold `chi2`; false if the covariance is singular.
pub fn contains(
    center: Point2<f64>,
    covariance: &Matrix2<f64>,
    chi2: f64,
    point: Point2<f64>,
) -> bool {
    let d = point - center;
    covariance
        .try_inverse()
        .map(|inv| (d.transpose() * inv * d)[(0, 0)] <= chi2)
        .unwrap_or(false)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation2;

    #[test]
    fn axes_match_a_covariance_with_known_eigenvalues() {
        // Eigenvalues 0.04 and 0.01, major axis at 30 degrees.
        let angle = 30.0_f64.to_radians();
        let r = Rotation2::new(angle).into_inner();
        let cov = r * Matrix2::new(0.04, 0.0, 0.0, 0.01) * r.transpose();
        let e = Ellipse::at_95(Point2::new(1.0, 2.0), &cov);
        assert!((e.semi_major_m - (CHI2_2DOF_95 * 0.04).sqrt()).abs() < 1e-12);
        assert!((e.semi_minor_m - (CHI2_2DOF_95 * 0.01).sqrt()).abs() < 1e-12);
        assert!((e.angle_rad - angle).abs() < 1e-12);
        assert_eq!(e.center, [1.0, 2.0]);
        let minor = e.minor_axis();
        assert!((minor[0] * angle.cos() + minor[1] * angle.sin()).abs() < 1e-12);
    }

    #[test]
    fn axis_aligned_and_isotropic_cases() {
        let e = Ellipse::at_95(Point2::origin(), &Matrix2::new(0.01, 0.0, 0.0, 0.09));
        assert!((e.angle_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!((e.semi_major_m - (CHI2_2DOF_95 * 0.09).sqrt()).abs() < 1e-12);
        let e = Ellipse::at_95(Point2::origin(), &(Matrix2::identity() * 0.02));
        assert!((e.semi_major_m - e.semi_minor_m).abs() < 1e-12);
    }

    #[test]
    fn contains_agrees_with_the_axes() {
        let cov = Matrix2::new(0.04, 0.0, 0.0, 0.01);
        let e = Ellipse::at_95(Point2::origin(), &cov);
        let inside = Point2::new(0.99 * e.semi_major_m, 0.0);
        let outside = Point2::new(0.0, 1.01 * e.semi_minor_m);
        assert!(contains(Point2::origin(), &cov, CHI2_2DOF_95, inside));
        assert!(!contains(Point2::origin(), &cov, CHI2_2DOF_95, outside));
        assert!(!contains(
            Point2::origin(),
            &Matrix2::zeros(),
            CHI2_2DOF_95,
            inside
        ));
    }
}
