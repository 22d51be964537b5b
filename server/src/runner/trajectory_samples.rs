//! The poses a mission keeps for its trajectory metrics: the true pose, the engine's estimate
//! and raw odometry at the same instants, thinned in time so that memory stays bounded
//! however long the mission runs (`serve` runs without a time limit).

use drivers::Pose2;

use super::trajectory_metrics::TrajectoryMetrics;

/// One sample per this much simulated time at most (the simulator steps every 0.05 s).
pub const SAMPLE_PERIOD_S: f64 = 0.1;
/// Samples kept at most: 100,000, 10,000 s of mission at 0.1 s (the default time limit is
/// 3,600 s). A full buffer drops every other sample and doubles the period, so a longer mission
/// keeps evenly spaced samples over its whole length, at most 7.2 MB of poses.
pub const MAX_SAMPLES: usize = 100_000;

/// Simulated time is `steps * dt_s`: differences of it are a period give or take rounding.
const TIME_TOLERANCE_S: f64 = 1e-6;

#[derive(Debug, Clone)]
pub struct TrajectorySamples {
    period_s: f64,
    max_samples: usize,
    t_s: Vec<f64>,
    truth: Vec<Pose2>,
    estimate: Vec<Pose2>,
    odometry: Vec<Pose2>,
}

impl Default for TrajectorySamples {
    fn default() -> Self {
        Self::with_limits(SAMPLE_PERIOD_S, MAX_SAMPLES)
    }
}

impl TrajectorySamples {
    fn with_limits(period_s: f64, max_samples: usize) -> Self {
        Self {
            period_s,
            // Thinning halves the buffer; below two it would never make room.
            max_samples: max_samples.max(2),
            t_s: Vec::new(),
            truth: Vec::new(),
            estimate: Vec::new(),
            odometry: Vec::new(),
        }
    }

    /// Keeps the three poses at `t_s` unless the last kept sample is less than a period older.
    pub fn offer(&mut self, t_s: f64, truth: Pose2, estimate: Pose2, odometry: Pose2) {
        if !self.due(t_s) {
            return;
        }
        if self.t_s.len() >= self.max_samples {
            self.thin();
            // The doubled period may not have passed since the last sample still kept.
            if !self.due(t_s) {
                return;
            }
        }
        self.t_s.push(t_s);
        self.truth.push(truth);
        self.estimate.push(estimate);
        self.odometry.push(odometry);
    }

    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }

    /// The engine's estimate against the truth.
    pub fn estimate_metrics(&self) -> TrajectoryMetrics {
        TrajectoryMetrics::compute(&self.estimate, &self.truth)
    }

    /// Raw odometry against the truth.
    pub fn odometry_metrics(&self) -> TrajectoryMetrics {
        TrajectoryMetrics::compute(&self.odometry, &self.truth)
    }

    fn due(&self, t_s: f64) -> bool {
        self.t_s
            .last()
            .is_none_or(|last| t_s - last >= self.period_s - TIME_TOLERANCE_S)
    }

    /// Every other sample, from the first, and twice the period.
    fn thin(&mut self) {
        fn keep_even<T: Copy>(v: &mut Vec<T>) {
            let mut k = 0;
            v.retain(|_| {
                k += 1;
                k % 2 == 1
            });
        }
        keep_even(&mut self.t_s);
        keep_even(&mut self.truth);
        keep_even(&mut self.estimate);
        keep_even(&mut self.odometry);
        self.period_s *= 2.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(t_s: f64) -> Pose2 {
        Pose2::new(t_s, 0.0, 0.0)
    }

    #[test]
    fn one_sample_per_period_of_simulated_time() {
        let mut samples = TrajectorySamples::default();
        // The simulator's 0.05 s steps, as `steps * dt_s`.
        for step in 0..100u32 {
            let t_s = f64::from(step) * 0.05;
            samples.offer(t_s, pose(t_s), pose(t_s), pose(t_s));
        }
        assert_eq!(samples.len(), 50);
        assert!(samples
            .t_s
            .windows(2)
            .all(|w| (w[1] - w[0] - 0.1).abs() < 1e-9));
    }

    #[test]
    fn a_full_buffer_keeps_every_other_sample_and_doubles_the_period() {
        let mut samples = TrajectorySamples::with_limits(1.0, 4);
        for t in 0..=16u32 {
            let t_s = f64::from(t);
            samples.offer(t_s, pose(t_s), pose(t_s), pose(t_s));
            assert!(samples.len() <= 4, "{t}: {:?}", samples.t_s);
        }
        // 0 1 2 3 | 4 -> 0 2 4; 6 -> 0 2 4 6 | 8 -> 0 4 8; 12 -> 0 4 8 12 | 16 -> 0 8 16.
        assert_eq!(samples.t_s, vec![0.0, 8.0, 16.0]);
        assert_eq!(samples.truth.len(), 3);
        assert_eq!(samples.estimate[1], pose(8.0));
        assert_eq!(samples.odometry[2], pose(16.0));
        assert_eq!(samples.period_s, 8.0);
    }

    #[test]
    fn metrics_pair_the_estimate_and_odometry_with_the_truth() {
        let mut samples = TrajectorySamples::default();
        for step in 0..=40u32 {
            let t_s = f64::from(step) * 0.1;
            let truth = Pose2::new(0.25 * f64::from(step), 0.0, 0.0);
            let odometry = Pose2::new(truth.x, 0.5, 0.0);
            samples.offer(t_s, truth, truth, odometry);
        }
        assert!(!samples.is_empty());
        let estimate = samples.estimate_metrics();
        assert_eq!(estimate.ate_raw.samples, 41);
        assert_eq!(estimate.ate_raw.max_m, 0.0);
        let odometry = samples.odometry_metrics();
        assert!((odometry.ate_raw.rms_m - 0.5).abs() < 1e-12);
        assert!(odometry.ate_aligned.rms_m < 1e-9);
    }
}
