//! Loop-closure candidates: a keyframe matched against a finished submap by the wide
//! search, refined by the scan matcher, and the checks that decide whether it may enter the
//! graph.

use drivers::{relative_pose, Pose2};

use super::branch_bound::{search_wide, WideWindow};
use super::params::SlamParams;
use super::pose_graph::{diagonal_information, Edge, EdgeKind};
use super::submaps::Submaps;
use nalgebra::{Matrix3, Vector3};

use crate::localization::{LocalizationParams, ScanMatch, ScanMatcher};

/// A verified match of keyframe `node` against submap `submap`, not yet in the graph.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    pub node: usize,
    pub submap: usize,
    /// From the submap's anchor to the node.
    pub edge: Edge,
    /// Where the closure puts the node in the graph's frame, and where the graph had it.
    pub corrected: Pose2,
    pub estimate: Pose2,
    pub score: f64,
}

impl Candidate {
    /// How far the closure moves its node: (metres, radians).
    pub fn innovation(&self) -> (f64, f64) {
        let d = relative_pose(&self.estimate, &self.corrected);
        (d.x.hypot(d.y), drivers::wrap_angle(d.theta).abs())
    }

    /// Whether `other` moves the robot the same way: the correction this closure makes to the
    /// graph, applied to `other`'s node, lands where `other` puts it.
    pub fn agrees_with(&self, other: &Candidate, params: &SlamParams) -> bool {
        // global_corrected_from_global_estimated of this closure.
        let correction = self.corrected.compose(&inverse(&self.estimate));
        let moved = correction.compose(&other.estimate);
        moved.distance_to(&other.corrected) <= params.agree_xy_m
            && drivers::wrap_angle(moved.theta - other.corrected.theta).abs()
                <= params.agree_theta_rad
    }
}

pub fn inverse(p: &Pose2) -> Pose2 {
    relative_pose(p, &Pose2::default())
}

/// What the search needs of one keyframe.
pub struct Query<'a> {
    pub node: usize,
    pub points: &'a [[f64; 2]],
    /// The node's pose in the graph.
    pub estimate: Pose2,
    pub window: WideWindow,
}

/// Why a search found no candidate (counted in the stats).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Miss {
    /// The wide search found nothing above the score.
    NoMatch,
    /// The refinement failed one of the matcher's checks, or too few points hit walls.
    Refinement,
}

/// The keyframes a submap was built from: node `first + i` was taken at `poses_in_local[i]`
/// (local SLAM frame), and `graph` holds every node's pose in the graph.
pub struct SubmapKeyframes<'a> {
    pub first: usize,
    pub poses_in_local: &'a [Pose2],
    pub graph: &'a [Pose2],
}

impl SubmapKeyframes<'_> {
    /// The submap's keyframe nearest to `p` (local frame): its node, local pose and graph
    /// pose.
    fn nearest(&self, p: &Pose2) -> Option<(usize, Pose2, Pose2)> {
        let (i, local) = self
            .poses_in_local
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.distance_to(p).total_cmp(&b.1.distance_to(p)))?;
        let node = self.first + i;
        Some((node, *local, *self.graph.get(node)?))
    }
}

/// Matches `query` against finished submap `id`. The closure is tied to the one of
/// `keyframes` nearest to the match: the submap's anchor alone by default, or all its
/// keyframes under `closure_from_nearest_keyframe` (a submap is rigid in the graph only as
/// far as local SLAM kept it straight, so its far end can sit centimetres off where its
/// anchor puts it; Cartographer ties closures to a submap pose node that intra-submap
/// constraints hold to every keyframe it was built from).
pub fn search(
    params: &SlamParams,
    refine_params: &LocalizationParams,
    matcher: &mut ScanMatcher,
    submaps: &mut Submaps,
    id: usize,
    keyframes: &SubmapKeyframes<'_>,
    query: &Query<'_>,
) -> Result<Candidate, Miss> {
    // local_from_graph near the submap's keyframe `k`: its local pose against its graph pose.
    let local_from_graph = |k: &(usize, Pose2, Pose2)| k.1.compose(&inverse(&k.2));
    let first = keyframes
        .poses_in_local
        .first()
        .zip(keyframes.graph.get(keyframes.first))
        .map(|(local, graph)| (keyframes.first, *local, *graph))
        .ok_or(Miss::NoMatch)?;
    let rough = local_from_graph(&first).compose(&query.estimate);
    let near = keyframes.nearest(&rough).ok_or(Miss::NoMatch)?;
    let prior = local_from_graph(&near).compose(&query.estimate);
    let window = query.window;
    let grids = submaps.precomputed(id).ok_or(Miss::NoMatch)?;
    let wide =
        search_wide(grids, query.points, &prior, window, params.min_score).ok_or(Miss::NoMatch)?;
    let grid = &submaps.all().get(id).ok_or(Miss::NoMatch)?.grid;
    // A weak prior: the wide match is the start, the walls decide. A finished submap never
    // changes: its id is its version, so that the next keyframes' searches against the same
    // submap reuse the matcher's fields.
    let refined = matcher
        .match_versioned(
            refine_params,
            grid,
            Some(id as u64),
            query.points,
            &wide.pose,
            [0.5, 0.2],
        )
        .map_err(|_| Miss::Refinement)?;
    if refined.hit_fraction < params.min_hit_fraction {
        return Err(Miss::Refinement);
    }
    let (from, from_in_local, from_in_graph) =
        keyframes.nearest(&refined.pose).ok_or(Miss::NoMatch)?;
    let measurement = relative_pose(&from_in_local, &refined.pose);
    Ok(Candidate {
        node: query.node,
        submap: id,
        edge: Edge {
            from,
            to: query.node,
            measurement,
            information: closure_information(params, &refined, from_in_local.theta),
            kind: EdgeKind::LoopClosure,
        },
        corrected: from_in_graph.compose(&measurement),
        estimate: query.estimate,
        score: wide.score,
    })
}

/// A closure's information in the frame of the keyframe it starts from: the fixed closure
/// uncertainty (`closure_sigma_*`: the submaps' own inconsistency) plus, with
/// `closure_covariance_from_match`, the refinement's covariance times its number of points.
/// The refinement's covariance treats its n beam ends as independent, which they are not:
/// they lie on the same few walls of the same submap, so a shared error of the map moves
/// them together, and n of them know little more than one. Scaled back by n, a closure along
/// a corridor, whose match hardly fixes the position along it, pulls little that way.
fn closure_information(
    params: &SlamParams,
    refined: &ScanMatch,
    from_theta_rad: f64,
) -> Matrix3<f64> {
    let fixed = diagonal_information(params.closure_sigma_xy_m, params.closure_sigma_theta_rad);
    if !params.closure_covariance_from_match {
        return fixed;
    }
    // The covariance is in the submap's frame; the edge's in the keyframe's.
    let (s, c) = from_theta_rad.sin_cos();
    let to_from = Matrix3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0);
    let from_match = to_from * refined.covariance * to_from.transpose() * refined.points as f64;
    let (xy, theta) = (
        params.closure_sigma_xy_m.powi(2),
        params.closure_sigma_theta_rad.powi(2),
    );
    let total = from_match + Matrix3::from_diagonal(&Vector3::new(xy, xy, theta));
    total
        .try_inverse()
        .filter(|m| m.iter().all(|v| v.is_finite()))
        .unwrap_or(fixed)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn candidate(estimate: Pose2, corrected: Pose2) -> Candidate {
        Candidate {
            node: 1,
            submap: 0,
            edge: Edge {
                from: 0,
                to: 1,
                measurement: Pose2::default(),
                information: nalgebra::Matrix3::identity(),
                kind: EdgeKind::LoopClosure,
            },
            corrected,
            estimate,
            score: 1.0,
        }
    }

    #[test]
    fn two_closures_of_one_drift_agree_and_a_third_does_not() {
        let params = SlamParams::default();
        // The graph has drifted by 0.05 rad about the origin and 0.3 m in x.
        let drift = Pose2::new(0.3, 0.0, 0.05);
        let truth_a = Pose2::new(10.0, 5.0, 1.0);
        let truth_b = Pose2::new(10.4, 5.1, 1.05);
        let a = candidate(drift.compose(&truth_a), truth_a);
        let b = candidate(drift.compose(&truth_b), truth_b);
        assert!(a.agrees_with(&b, &params) && b.agrees_with(&a, &params));
        // A match one door along the corridor: 1.2 m off.
        let wrong = candidate(drift.compose(&truth_b), Pose2::new(11.6, 5.1, 1.05));
        assert!(!a.agrees_with(&wrong, &params));
        let (m, rad) = a.innovation();
        assert!(m > 0.2 && (rad - 0.05).abs() < 1e-9, "{m} {rad}");
    }

    /// A match along a corridor that runs along the submap's y axis fixes x well and y
    /// hardly; from a keyframe facing +y (θ = π/2) that corridor is the keyframe's x axis.
    #[test]
    fn a_closure_pulls_little_along_the_corridor_its_match_could_not_fix() {
        let params = SlamParams::default();
        let refined = ScanMatch {
            pose: Pose2::default(),
            covariance: Matrix3::from_diagonal(&Vector3::new(1e-6, 1e-3, 1e-6)),
            coarse_score: 1.0,
            hit_fraction: 1.0,
            points: 100,
        };
        let info = closure_information(&params, &refined, std::f64::consts::FRAC_PI_2);
        let fixed = diagonal_information(params.closure_sigma_xy_m, params.closure_sigma_theta_rad);
        // Along the corridor (the keyframe's x): 0.1 m² from the match, against 0.0025.
        assert!(info[(0, 0)] < 0.05 * fixed[(0, 0)], "{info}");
        // Across it (the keyframe's y): hardly less than the fixed closure alone.
        assert!(info[(1, 1)] > 0.9 * fixed[(1, 1)], "{info}");
        let off = SlamParams {
            closure_covariance_from_match: false,
            ..params
        };
        assert_eq!(closure_information(&off, &refined, 0.3), fixed);
    }
}
