//! SLAM with loop closure: local SLAM matches scans into submaps, finished submaps and the
//! keyframe poses form a pose graph, loop closures are found by branch-and-bound matching of
//! keyframes against older submaps, checked, and the graph is optimised.
//!
//! - `pose_graph.rs`: nodes, edges, residuals;
//! - `ordering.rs`: the elimination order of the sparse Cholesky;
//! - `optimize.rs`: Levenberg-Marquardt with a Huber kernel on closures;
//! - `multires.rs`: a submap's scores at several resolutions;
//! - `branch_bound.rs`: the wide search of a keyframe against a submap.

mod branch_bound;
mod multires;
mod optimize;
mod ordering;
mod pose_graph;

pub use branch_bound::{search_wide, WideMatch, WideWindow};
pub use multires::Precomputed;
pub use optimize::{optimize, OptimizeReport, OptimizerParams};
pub use pose_graph::{diagonal_information, Edge, EdgeKind, GraphError, PoseGraph};
