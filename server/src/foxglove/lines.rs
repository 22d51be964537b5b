//! Polylines in frame `map` as one-entity `foxglove.SceneUpdate`s: the trajectory, the
//! current path, the tour.

use ::foxglove::schemas::line_primitive::Type as LineType;
use ::foxglove::schemas::{Color, LinePrimitive, SceneEntity, SceneUpdate, Timestamp};

use super::geometry::{point, pose_2d};

/// A line through `points` (metres, map) at height `z_m`, `thickness_px` wide on screen.
pub fn polyline(points: &[[f64; 2]], z_m: f64, thickness_px: f64, color: Color) -> LinePrimitive {
    LinePrimitive {
        r#type: LineType::LineStrip as i32,
        pose: Some(pose_2d(0.0, 0.0, 0.0, 0.0)),
        thickness: thickness_px,
        scale_invariant: true,
        points: points.iter().map(|&[x, y]| point(x, y, z_m)).collect(),
        color: Some(color),
        ..LinePrimitive::default()
    }
}

/// The entity `id` holding `lines` (replacing what the topic showed under that id).
pub fn lines_update(id: &str, lines: Vec<LinePrimitive>, timestamp: Timestamp) -> SceneUpdate {
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![SceneEntity {
            timestamp: Some(timestamp),
            frame_id: "map".into(),
            id: id.into(),
            lines,
            ..SceneEntity::default()
        }],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::foxglove::geometry::colour;

    #[test]
    fn a_polyline_keeps_its_points_in_order() {
        let line = polyline(&[[0.0, 1.0], [2.0, 3.0]], 0.1, 2.0, colour([1, 2, 3], 1.0));
        assert_eq!(line.points.len(), 2);
        assert_eq!(
            (line.points[1].x, line.points[1].y, line.points[1].z),
            (2.0, 3.0, 0.1)
        );
        let update = lines_update("path", vec![line], Timestamp::new(0, 0));
        assert_eq!(update.entities[0].id, "path");
        assert_eq!(update.entities[0].frame_id, "map");
    }
}
