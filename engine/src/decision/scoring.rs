//! Equation (1) of the paper: S = l_obj S_obj + l_map S_map + l_dist S_dist.
//!
//! Normalisation over the candidate set of one decision (each term in [0, 1]):
//! - `S_obj = obj / max(obj)` and `S_map = map / max(map)` (0 when the max is 0): the share of
//!   the best candidate's gain, so the term does not depend on cell size or sensor range;
//! - `S_dist = 1 - travel / max(travel)`: "the opposite of the travel distance", shifted so
//!   the farthest candidate scores 0 and a candidate at the robot scores 1. Dividing by the
//!   max (not min-max) keeps a set of equally distant candidates from being told apart by
//!   noise.

use drivers::Pose2;
use serde::Serialize;

use crate::config::Weights;

/// Where a candidate was drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CandidateSource {
    /// The half-disc in front of the robot.
    Local,
    /// Around an unseen area or frontier region anywhere on the map.
    Global,
}

/// Which exploration criterion contributed more to a candidate's score (paper, Fig. 4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Dominant {
    Vision,
    Frontier,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Candidate {
    pub pose: Pose2,
    pub source: CandidateSource,
    /// Unseen free cells the camera would see (raw S_obj).
    pub obj_cells: usize,
    /// Frontier cells the laser would see (raw S_map).
    pub map_cells: usize,
    pub travel_m: f64,
    pub s_obj: f64,
    pub s_map: f64,
    pub s_dist: f64,
    pub score: f64,
}

impl Candidate {
    pub fn new(
        pose: Pose2,
        source: CandidateSource,
        obj_cells: usize,
        map_cells: usize,
        travel_m: f64,
    ) -> Self {
        Self {
            pose,
            source,
            obj_cells,
            map_cells,
            travel_m,
            s_obj: 0.0,
            s_map: 0.0,
            s_dist: 0.0,
            score: 0.0,
        }
    }

    /// The exploration gain in cells, weighted as the score weights its terms.
    pub fn weighted_gain(&self, w: &Weights) -> f64 {
        w.lambda_obj * self.obj_cells as f64 + w.lambda_map * self.map_cells as f64
    }

    pub fn dominant(&self, w: &Weights) -> Dominant {
        if w.lambda_obj * self.s_obj >= w.lambda_map * self.s_map {
            Dominant::Vision
        } else {
            Dominant::Frontier
        }
    }
}

/// Normalises the terms over the set and fills in each score.
pub fn score_all(candidates: &mut [Candidate], w: &Weights) {
    let max_obj = candidates.iter().map(|c| c.obj_cells).max().unwrap_or(0) as f64;
    let max_map = candidates.iter().map(|c| c.map_cells).max().unwrap_or(0) as f64;
    let max_travel = candidates.iter().map(|c| c.travel_m).fold(0.0, f64::max);
    for c in candidates.iter_mut() {
        c.s_obj = if max_obj > 0.0 {
            c.obj_cells as f64 / max_obj
        } else {
            0.0
        };
        c.s_map = if max_map > 0.0 {
            c.map_cells as f64 / max_map
        } else {
            0.0
        };
        c.s_dist = if max_travel > 0.0 {
            1.0 - c.travel_m / max_travel
        } else {
            1.0
        };
        c.score = w.lambda_obj * c.s_obj + w.lambda_map * c.s_map + w.lambda_dist * c.s_dist;
    }
}

/// Index of the best-scoring candidate among those worth going to (weighted gain at least
/// `min_gain_cells`; with `frontier_required`, its frontier gain alone); ties go to the
/// earlier one.
pub fn best(
    candidates: &[Candidate],
    w: &Weights,
    min_gain_cells: f64,
    frontier_required: bool,
) -> Option<usize> {
    let mut best: Option<usize> = None;
    for (i, c) in candidates.iter().enumerate() {
        let gain = if frontier_required {
            w.lambda_map * c.map_cells as f64
        } else {
            c.weighted_gain(w)
        };
        if gain < min_gain_cells {
            continue;
        }
        if best.is_none_or(|b| c.score > candidates[b].score) {
            best = Some(i);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Strategy;

    fn cand(obj: usize, map: usize, travel: f64) -> Candidate {
        Candidate::new(Pose2::default(), CandidateSource::Local, obj, map, travel)
    }

    #[test]
    fn terms_are_normalised_to_unit_interval() {
        let mut c = vec![cand(100, 10, 2.0), cand(50, 40, 8.0), cand(0, 0, 0.5)];
        score_all(&mut c, &Strategy::Combined.weights());
        for x in &c {
            for t in [x.s_obj, x.s_map, x.s_dist] {
                assert!((0.0..=1.0).contains(&t));
            }
        }
        assert_eq!(c[0].s_obj, 1.0);
        assert_eq!(c[1].s_map, 1.0);
        assert_eq!(c[1].s_dist, 0.0);
        assert!((c[0].s_dist - 0.75).abs() < 1e-12);
    }

    #[test]
    fn presets_pick_what_their_criterion_favours() {
        let mut c = vec![cand(200, 5, 3.0), cand(20, 80, 3.0)];
        let vision = Strategy::Vision.weights();
        score_all(&mut c, &vision);
        assert_eq!(best(&c, &vision, 1.0, false), Some(0));
        assert_eq!(c[0].dominant(&vision), Dominant::Vision);
        let frontier = Strategy::Frontier.weights();
        score_all(&mut c, &frontier);
        assert_eq!(best(&c, &frontier, 1.0, false), Some(1));
        assert_eq!(c[1].dominant(&frontier), Dominant::Frontier);
    }

    #[test]
    fn distance_breaks_near_ties_and_useless_candidates_are_skipped() {
        let w = Strategy::Combined.weights();
        let mut c = vec![cand(100, 50, 10.0), cand(95, 48, 1.0), cand(0, 1, 0.0)];
        score_all(&mut c, &w);
        assert_eq!(best(&c, &w, 8.0, false), Some(1));
        assert_eq!(best(&[cand(0, 3, 1.0)], &w, 8.0, false), None);
    }

    #[test]
    fn once_the_camera_is_done_only_frontier_gain_makes_a_candidate_eligible() {
        let w = Strategy::Combined.weights();
        let mut c = vec![cand(500, 2, 0.5), cand(10, 30, 4.0)];
        score_all(&mut c, &w);
        assert_eq!(best(&c, &w, 8.0, false), Some(0));
        assert_eq!(best(&c, &w, 8.0, true), Some(1));
        assert_eq!(best(&c[..1], &w, 8.0, true), None);
    }
}
