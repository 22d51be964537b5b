//! How good the semantic map's objects are against the world's ground truth.
//!
//! Matching: every (track, true object) pair with the same label and centres at most
//! [`MATCH_RADIUS_M`] apart, nearest first, one-to-one. Matched tracks are true positives;
//! every other track is a false positive (a false detection, a confused label or a
//! duplicate); unmatched true objects are missed.

use drivers::WorldObject;
use nalgebra::Point2;
use serde::Serialize;

use engine::objects::ellipse::{contains, CHI2_2DOF_95};
use engine::objects::Track;

/// A track farther than this from a true object of its label does not find it.
pub const MATCH_RADIUS_M: f64 = 0.5;

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ObjectScores {
    pub truth_count: usize,
    pub tracks: usize,
    pub true_positives: usize,
    pub false_positives: usize,
    /// True positives over true objects (1 when the world has none).
    pub recall: f64,
    /// True positives over tracks (1 when there are no tracks).
    pub precision: f64,
    /// Position error of the true positives; `null` without any.
    pub mean_error_m: Option<f64>,
    pub max_error_m: Option<f64>,
    /// Fraction of the found true objects lying inside their track's 95 % ellipse.
    pub consistency: Option<f64>,
}

/// One true object matched to one track.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Match {
    pub truth: usize,
    pub track: usize,
    pub error_m: f64,
    pub inside_95: bool,
}

/// The one-to-one matching of tracks to true objects.
pub fn matches(truth: &[WorldObject], tracks: &[Track]) -> Vec<Match> {
    let mut pairs = Vec::new();
    for (i, o) in truth.iter().enumerate() {
        let at = Point2::new(o.x, o.y);
        for (j, t) in tracks.iter().enumerate() {
            let error_m = (t.mean() - at).norm();
            if t.label == o.label && error_m <= MATCH_RADIUS_M {
                pairs.push((error_m, i, j));
            }
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let mut truth_used = vec![false; truth.len()];
    let mut track_used = vec![false; tracks.len()];
    let mut out = Vec::new();
    for (error_m, i, j) in pairs {
        if truth_used[i] || track_used[j] {
            continue;
        }
        truth_used[i] = true;
        track_used[j] = true;
        let t = &tracks[j];
        let at = Point2::new(truth[i].x, truth[i].y);
        out.push(Match {
            truth: i,
            track: j,
            error_m,
            inside_95: contains(t.mean(), &t.covariance(), CHI2_2DOF_95, at),
        });
    }
    out
}

pub fn score(truth: &[WorldObject], tracks: &[Track]) -> ObjectScores {
    let m = matches(truth, tracks);
    let tp = m.len();
    let ratio = |num: usize, den: usize| {
        if den == 0 {
            1.0
        } else {
            num as f64 / den as f64
        }
    };
    let errors: Vec<f64> = m.iter().map(|m| m.error_m).collect();
    let mean = (!errors.is_empty()).then(|| errors.iter().sum::<f64>() / errors.len() as f64);
    let max = errors.iter().copied().reduce(f64::max);
    let consistency = (tp > 0).then(|| m.iter().filter(|m| m.inside_95).count() as f64 / tp as f64);
    ObjectScores {
        truth_count: truth.len(),
        tracks: tracks.len(),
        true_positives: tp,
        false_positives: tracks.len() - tp,
        recall: ratio(tp, truth.len()),
        precision: ratio(tp, tracks.len()),
        mean_error_m: mean,
        max_error_m: max,
        consistency,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use engine::objects::kalman::PositionFilter;
    use nalgebra::Matrix2;

    fn object(label: &str, x: f64, y: f64) -> WorldObject {
        WorldObject {
            label: label.into(),
            x,
            y,
            radius: 0.2,
        }
    }

    fn track(label: &str, x: f64, y: f64, sigma_m: f64) -> Track {
        Track {
            id: 0,
            label: label.into(),
            filter: PositionFilter {
                mean: Point2::new(x, y),
                covariance: Matrix2::identity() * sigma_m * sigma_m,
            },
            frame_covariance: Matrix2::zeros(),
            hits: 3,
            misses_by_bin: engine::objects::MissesByBin::default(),
            first_seen_s: 0.0,
            last_seen_s: 0.0,
            best_confidence: 0.9,
            image: None,
            visits: 0,
            confirmed: false,
        }
    }

    #[test]
    fn labels_distance_and_one_to_one_decide_the_matches() {
        let truth = [
            object("chair", 0.0, 0.0),
            object("plant", 5.0, 0.0),
            object("bin", 9.0, 9.0),
        ];
        let tracks = [
            track("chair", 0.1, 0.0, 0.05),  // found, inside its ellipse (2 sigma)
            track("chair", 0.05, 0.0, 0.05), // nearer: this one wins the chair
            track("plant", 5.0, 0.3, 0.05),  // found, outside its ellipse (6 sigma)
            track("bin", 5.0, 0.0, 0.05),    // wrong place for a bin
            track("plant", 9.0, 9.0, 0.05),  // right place, wrong label
        ];
        let s = score(&truth, &tracks);
        assert_eq!(s.true_positives, 2);
        assert_eq!(s.false_positives, 3);
        assert!((s.recall - 2.0 / 3.0).abs() < 1e-12);
        assert!((s.precision - 0.4).abs() < 1e-12);
        assert!((s.mean_error_m.unwrap() - 0.175).abs() < 1e-12);
        assert!((s.max_error_m.unwrap() - 0.3).abs() < 1e-12);
        assert!((s.consistency.unwrap() - 0.5).abs() < 1e-12);
    }

    #[test]
    fn consistency_counts_the_map_frames_uncertainty() {
        let truth = [object("plant", 5.0, 0.0)];
        let mut t = track("plant", 5.0, 0.1, 0.01); // 10 sigma off relative to the map
        assert_eq!(score(&truth, &[t.clone()]).consistency, Some(0.0));
        t.frame_covariance = Matrix2::identity() * 0.05_f64.powi(2); // the map frame's 5 cm
        assert_eq!(score(&truth, &[t]).consistency, Some(1.0));
    }

    #[test]
    fn empty_cases_are_defined() {
        let s = score(&[], &[]);
        assert_eq!((s.recall, s.precision), (1.0, 1.0));
        assert!(s.mean_error_m.is_none() && s.consistency.is_none());
        let s = score(&[object("chair", 0.0, 0.0)], &[]);
        assert_eq!((s.recall, s.precision), (0.0, 1.0));
    }
}
