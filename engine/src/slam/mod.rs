//! SLAM with loop closure: local SLAM matches scans into submaps, finished submaps and the
//! keyframe poses form a pose graph, loop closures are found by branch-and-bound matching of
//! keyframes against older submaps, checked, and the graph is optimised.
//!
//! - `pose_graph.rs`: nodes, edges, residuals;
//! - `ordering.rs`: the elimination order of the sparse Cholesky;
//! - `optimize.rs`: Levenberg-Marquardt with a Huber kernel on closures;
//! - `multires.rs`: a submap's scores at several resolutions;
//! - `branch_bound.rs`: the wide search of a keyframe against a submap;
//! - `submaps.rs`: the local SLAM frame's submaps;
//! - `closure.rs`: a loop-closure candidate and its checks;
//! - `params.rs`: the settings;
//! - `mapper.rs`: all of it, one scan at a time (`Slam`);
//! - `follow.rs`: how what is placed in the map moves with an optimisation.

mod block_cholesky;
mod branch_bound;
mod closure;
mod follow;
mod mapper;
mod multires;
mod optimize;
mod ordering;
mod params;
mod pose_graph;
mod submaps;
#[cfg(test)]
mod tests;

pub use branch_bound::{search_wide, WideMatch, WideWindow};
pub use closure::Candidate;
pub use follow::{apply_move, rotate_covariance, Corrections};
pub use mapper::{Slam, SlamStats, SlamStep};
pub use multires::Precomputed;
pub use optimize::{optimize, Levenberg, OptimizeReport, OptimizerParams};
pub use params::SlamParams;
pub use pose_graph::{diagonal_information, Edge, EdgeKind, GraphError, PoseGraph};
pub use submaps::{Submap, Submaps};
