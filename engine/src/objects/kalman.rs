//! A Kalman filter on one object's position in the world frame, and the conversion of a
//! range-bearing measurement into a world point with its covariance.
//!
//! Objects do not move, so the state is the position alone, with no process model: each
//! measurement is a direct, noisy observation of it (H = I).

use nalgebra::{Matrix2, Point2, Vector2};

/// A range-bearing measurement turned into the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldMeasurement {
    pub point: Point2<f64>,
    pub covariance: Matrix2<f64>,
}

/// Converts a detection seen from `camera_in_world` (position) looking along
/// `bearing_in_world_rad` into a world point, propagating the range and bearing variances
/// through the Jacobian of `(r, b) -> camera + r (cos b, sin b)`:
/// `J = [[cos b, -r sin b], [sin b, r cos b]]`, `Sigma = J diag(sr^2, sb^2) J^T`.
pub fn measurement_in_world(
    camera_in_world: Point2<f64>,
    bearing_in_world_rad: f64,
    range_m: f64,
    range_sigma_m: f64,
    bearing_sigma_rad: f64,
) -> WorldMeasurement {
    let (s, c) = bearing_in_world_rad.sin_cos();
    let point = camera_in_world + Vector2::new(c, s) * range_m;
    let jacobian = Matrix2::new(c, -range_m * s, s, range_m * c);
    let noise = Matrix2::new(
        range_sigma_m * range_sigma_m,
        0.0,
        0.0,
        bearing_sigma_rad * bearing_sigma_rad,
    );
    WorldMeasurement {
        point,
        covariance: jacobian * noise * jacobian.transpose(),
    }
}

/// Position estimate and covariance of one object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionFilter {
    pub mean: Point2<f64>,
    pub covariance: Matrix2<f64>,
}

impl PositionFilter {
    /// A filter initialised from its first measurement.
    pub fn from_measurement(m: &WorldMeasurement) -> Self {
        Self {
            mean: m.point,
            covariance: symmetric(m.covariance),
        }
    }

    /// Squared Mahalanobis distance of a measurement from the estimate, under the innovation
    /// covariance `P + R`; `None` if that covariance is singular.
    pub fn mahalanobis_sq(&self, m: &WorldMeasurement) -> Option<f64> {
        let innovation = m.point - self.mean;
        let s = self.covariance + m.covariance;
        let s_inv = s.try_inverse()?;
        let d2 = (innovation.transpose() * s_inv * innovation)[(0, 0)];
        d2.is_finite().then_some(d2)
    }

    /// The Kalman update with H = I. Joseph form, which keeps the covariance symmetric and
    /// positive definite under rounding. Returns false (and changes nothing) when the
    /// innovation covariance is singular or the result is not finite.
    pub fn update(&mut self, m: &WorldMeasurement) -> bool {
        let s = self.covariance + m.covariance;
        let Some(s_inv) = s.try_inverse() else {
            return false;
        };
        let gain = self.covariance * s_inv;
        let mean = self.mean + gain * (m.point - self.mean);
        let i_minus_k = Matrix2::identity() - gain;
        let covariance = symmetric(
            i_minus_k * self.covariance * i_minus_k.transpose()
                + gain * m.covariance * gain.transpose(),
        );
        if !(mean.coords.iter().all(|v| v.is_finite()) && covariance.iter().all(|v| v.is_finite()))
        {
            return false;
        }
        self.mean = mean;
        self.covariance = covariance;
        true
    }

    /// Fuses two independent estimates of the same object (information form).
    pub fn fuse(&self, other: &PositionFilter) -> Option<PositionFilter> {
        let a = self.covariance.try_inverse()?;
        let b = other.covariance.try_inverse()?;
        let covariance = symmetric((a + b).try_inverse()?);
        let mean = Point2::from(covariance * (a * self.mean.coords + b * other.mean.coords));
        Some(PositionFilter { mean, covariance })
    }
}

fn symmetric(m: Matrix2<f64>) -> Matrix2<f64> {
    (m + m.transpose()) * 0.5
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    fn noisy(
        rng: &mut ChaCha8Rng,
        truth: Point2<f64>,
        camera: Point2<f64>,
        sr: f64,
        sb: f64,
    ) -> WorldMeasurement {
        let d = truth - camera;
        let r = d.norm() + Normal::new(0.0, sr).unwrap().sample(rng);
        let b = d.y.atan2(d.x) + Normal::new(0.0, sb).unwrap().sample(rng);
        measurement_in_world(camera, b, r, sr, sb)
    }

    #[test]
    fn measurement_covariance_is_long_along_the_ray() {
        // Range error 0.1 m, bearing error 0.01 rad at 2 m: 0.02 m across.
        let m = measurement_in_world(Point2::new(1.0, 1.0), 0.0, 2.0, 0.1, 0.01);
        assert!((m.point - Point2::new(3.0, 1.0)).norm() < 1e-12);
        assert!((m.covariance[(0, 0)] - 0.01).abs() < 1e-12);
        assert!((m.covariance[(1, 1)] - 0.0004).abs() < 1e-12);
        assert!(m.covariance[(0, 1)].abs() < 1e-12);
        let m = measurement_in_world(
            Point2::origin(),
            std::f64::consts::FRAC_PI_2,
            2.0,
            0.1,
            0.01,
        );
        assert!((m.covariance[(1, 1)] - 0.01).abs() < 1e-12);
        assert!((m.covariance[(0, 0)] - 0.0004).abs() < 1e-12);
    }

    #[test]
    fn converges_on_repeated_noisy_measurements_and_covariance_shrinks() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let truth = Point2::new(4.0, 2.0);
        let camera = Point2::new(1.0, 2.0);
        let mut f = PositionFilter::from_measurement(&noisy(&mut rng, truth, camera, 0.08, 0.02));
        let first_trace = f.covariance.trace();
        let mut last_trace = first_trace;
        for _ in 0..200 {
            assert!(f.update(&noisy(&mut rng, truth, camera, 0.08, 0.02)));
            let trace = f.covariance.trace();
            assert!(trace <= last_trace + 1e-15, "covariance never grows");
            last_trace = trace;
        }
        // 201 measurements: the variance is about 1/201 of one measurement's.
        assert!(
            last_trace < first_trace / 150.0,
            "{last_trace} vs {first_trace}"
        );
        assert!((f.mean - truth).norm() < 0.02, "{:?}", f.mean);
    }

    #[test]
    fn a_perpendicular_measurement_shrinks_the_long_axis() {
        let truth = Point2::new(3.0, 3.0);
        // Seen from the west: long axis along x (range error 0.1 m, bearing 0.005 rad).
        let mut f = PositionFilter::from_measurement(&measurement_in_world(
            Point2::new(1.0, 3.0),
            0.0,
            2.0,
            0.1,
            0.005,
        ));
        let along_x_before = f.covariance[(0, 0)];
        let along_y_before = f.covariance[(1, 1)];
        // Seen from the south: bearing precise along x.
        let from_south = measurement_in_world(
            Point2::new(3.0, 1.0),
            std::f64::consts::FRAC_PI_2,
            (truth - Point2::new(3.0, 1.0)).norm(),
            0.1,
            0.005,
        );
        let mut same_side = f;
        assert!(same_side.update(&measurement_in_world(
            Point2::new(1.0, 3.0),
            0.0,
            2.0,
            0.1,
            0.005
        )));
        assert!(f.update(&from_south));
        // Long axis: from 0.1 m to about 0.01 m; the same view again only halves its variance.
        assert!(f.covariance[(0, 0)] < along_x_before / 50.0);
        assert!(same_side.covariance[(0, 0)] > along_x_before / 2.5);
        assert!(f.covariance[(1, 1)] <= along_y_before + 1e-12);
    }

    #[test]
    fn mahalanobis_is_small_near_and_large_far() {
        let f = PositionFilter::from_measurement(&measurement_in_world(
            Point2::origin(),
            0.0,
            2.0,
            0.05,
            0.01,
        ));
        let near = measurement_in_world(Point2::origin(), 0.0, 2.05, 0.05, 0.01);
        let far = measurement_in_world(Point2::origin(), 0.0, 3.0, 0.05, 0.01);
        assert!(f.mahalanobis_sq(&near).unwrap() < 1.0);
        assert!(f.mahalanobis_sq(&far).unwrap() > 100.0);
    }

    #[test]
    fn a_singular_measurement_changes_nothing() {
        let mut f = PositionFilter {
            mean: Point2::new(1.0, 1.0),
            covariance: Matrix2::zeros(),
        };
        let m = WorldMeasurement {
            point: Point2::new(2.0, 2.0),
            covariance: Matrix2::zeros(),
        };
        assert!(!f.update(&m));
        assert_eq!(f.mean, Point2::new(1.0, 1.0));
        assert!(f.mahalanobis_sq(&m).is_none());
    }

    #[test]
    fn fusing_two_estimates_is_a_weighted_mean() {
        let a = PositionFilter {
            mean: Point2::new(0.0, 0.0),
            covariance: Matrix2::identity() * 0.01,
        };
        let b = PositionFilter {
            mean: Point2::new(1.0, 0.0),
            covariance: Matrix2::identity() * 0.03,
        };
        let f = a.fuse(&b).unwrap();
        assert!((f.mean.x - 0.25).abs() < 1e-12);
        assert!((f.covariance[(0, 0)] - 0.0075).abs() < 1e-12);
    }
}
