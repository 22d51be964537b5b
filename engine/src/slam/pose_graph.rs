//! The pose graph: one node per keyframe scan (its pose in the map), and edges that say where
//! one node is seen from another (`measurement = node_from⁻¹ ∘ node_to`) with an information
//! matrix. Sequential edges come from local SLAM (scan-to-submap matching between consecutive
//! keyframes); loop-closure edges from matching a keyframe against an older submap, whose
//! anchor is the submap's first node.

use drivers::Pose2;
use nalgebra::{Matrix3, Vector3};

/// Where an edge came from: the optimiser trusts sequential edges fully and puts loop
/// closures under a robust kernel, so that one wrong closure cannot fold the map.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EdgeKind {
    Sequential,
    LoopClosure,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Edge {
    pub from: usize,
    pub to: usize,
    /// `from⁻¹ ∘ to`, the pose of `to` in the frame of `from`.
    pub measurement: Pose2,
    /// Inverse covariance of the measurement (x, y, θ in the frame of `from`).
    pub information: Matrix3<f64>,
    pub kind: EdgeKind,
}

impl Edge {
    /// The residual of this edge at the given node poses: the measurement's error in the
    /// measurement's frame, `(z⁻¹ ∘ from⁻¹ ∘ to)` as (x, y, θ) with θ wrapped.
    pub fn residual(&self, from: &Pose2, to: &Pose2) -> Vector3<f64> {
        let (si, ci) = from.theta.sin_cos();
        let (sz, cz) = self.measurement.theta.sin_cos();
        let (dx, dy) = (to.x - from.x, to.y - from.y);
        // R_iᵀ (t_j - t_i) - t_z, then rotated by R_zᵀ.
        let (lx, ly) = (
            ci * dx + si * dy - self.measurement.x,
            -si * dx + ci * dy - self.measurement.y,
        );
        Vector3::new(
            cz * lx + sz * ly,
            -sz * lx + cz * ly,
            drivers::wrap_angle(to.theta - from.theta - self.measurement.theta),
        )
    }

    /// Squared Mahalanobis norm of the residual.
    pub fn chi2(&self, from: &Pose2, to: &Pose2) -> f64 {
        let e = self.residual(from, to);
        (e.transpose() * self.information * e)[(0, 0)]
    }
}

/// Nodes and edges. Node 0 is the gauge: the optimiser keeps it where it is.
#[derive(Debug, Clone, Default)]
pub struct PoseGraph {
    nodes: Vec<Pose2>,
    edges: Vec<Edge>,
}

/// An edge that names a node the graph does not have, or carries a non-finite value.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum GraphError {
    #[error("edge {from} -> {to} names a node past the graph's {nodes}")]
    NoSuchNode {
        from: usize,
        to: usize,
        nodes: usize,
    },
    #[error("edge {from} -> {to} is a self-loop")]
    SelfLoop { from: usize, to: usize },
    #[error("edge {from} -> {to} has a non-finite measurement or information")]
    NotFinite { from: usize, to: usize },
    #[error("node pose is not finite")]
    NodeNotFinite,
}

impl PoseGraph {
    pub fn nodes(&self) -> &[Pose2] {
        &self.nodes
    }

    pub fn edges(&self) -> &[Edge] {
        &self.edges
    }

    pub fn add_node(&mut self, pose: Pose2) -> Result<usize, GraphError> {
        if !pose.is_finite() {
            return Err(GraphError::NodeNotFinite);
        }
        self.nodes.push(pose);
        Ok(self.nodes.len() - 1)
    }

    pub fn add_edge(&mut self, edge: Edge) -> Result<(), GraphError> {
        let (from, to) = (edge.from, edge.to);
        if from >= self.nodes.len() || to >= self.nodes.len() {
            return Err(GraphError::NoSuchNode {
                from,
                to,
                nodes: self.nodes.len(),
            });
        }
        if from == to {
            return Err(GraphError::SelfLoop { from, to });
        }
        if !edge.measurement.is_finite() || edge.information.iter().any(|v| !v.is_finite()) {
            return Err(GraphError::NotFinite { from, to });
        }
        self.edges.push(edge);
        Ok(())
    }

    /// Takes back the edges at `range` (closures the optimiser's check refused); the rest
    /// keep their order.
    pub fn remove_edges(&mut self, range: std::ops::Range<usize>) {
        let end = range.end.min(self.edges.len());
        let start = range.start.min(end);
        self.edges.drain(start..end);
    }

    pub fn set_nodes(&mut self, nodes: Vec<Pose2>) {
        debug_assert_eq!(nodes.len(), self.nodes.len());
        if nodes.len() == self.nodes.len() {
            self.nodes = nodes;
        }
    }

    /// Sum of every edge's χ² at the current poses.
    pub fn total_chi2(&self) -> f64 {
        self.edges
            .iter()
            .map(|e| e.chi2(&self.nodes[e.from], &self.nodes[e.to]))
            .sum()
    }
}

/// The information matrix of independent x, y, θ errors.
pub fn diagonal_information(sigma_xy_m: f64, sigma_theta_rad: f64) -> Matrix3<f64> {
    let (ixy, ith) = (
        1.0 / sigma_xy_m.max(1e-6).powi(2),
        1.0 / sigma_theta_rad.max(1e-6).powi(2),
    );
    Matrix3::from_diagonal(&Vector3::new(ixy, ixy, ith))
}
