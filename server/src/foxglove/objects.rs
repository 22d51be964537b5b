//! The object map as a `foxglove.SceneUpdate`: each track a flattened cylinder spanning its
//! 95 % uncertainty ellipse (the filter's axes and orientation, as `/api/map`'s `ellipse`),
//! a dot at its mean and a text label; tracks that are gone are deleted by id.

use ::foxglove::schemas::scene_entity_deletion::Type as DeletionType;
use ::foxglove::schemas::{
    CylinderPrimitive, SceneEntity, SceneEntityDeletion, SceneUpdate, SpherePrimitive,
    TextPrimitive, Timestamp, Vector3,
};

use super::geometry::{colour, pose_2d};
use crate::export::semantic_map::ObjectExport;
use engine::objects::ellipse::Ellipse;

/// The ellipse disc's thickness: flat on the floor, but with a visible edge.
pub const DISC_HEIGHT_M: f64 = 0.02;

/// The disc spanning `ellipse`: its size is the full axes (2 × the semi-axes), its yaw the
/// major axis' direction.
pub fn ellipse_disc(ellipse: &Ellipse, rgb: [u8; 3]) -> CylinderPrimitive {
    CylinderPrimitive {
        pose: Some(pose_2d(
            ellipse.center[0],
            ellipse.center[1],
            0.5 * DISC_HEIGHT_M,
            ellipse.angle_rad,
        )),
        size: Some(Vector3 {
            x: 2.0 * ellipse.semi_major_m,
            y: 2.0 * ellipse.semi_minor_m,
            z: DISC_HEIGHT_M,
        }),
        bottom_scale: 1.0,
        top_scale: 1.0,
        color: Some(colour(rgb, 0.35)),
    }
}

pub fn entity_id(track: u64) -> String {
    format!("object/{track}")
}

/// Likely objects green, doubtful ones orange: the existence probability at a glance.
fn track_colour(object: &ObjectExport) -> [u8; 3] {
    if object.existence_probability >= 0.5 {
        [40, 170, 90]
    } else {
        [240, 150, 30]
    }
}

fn entity(object: &ObjectExport, timestamp: Timestamp) -> SceneEntity {
    let rgb = track_colour(object);
    let [x, y] = object.mean;
    SceneEntity {
        timestamp: Some(timestamp),
        frame_id: "map".into(),
        id: entity_id(object.id),
        cylinders: vec![ellipse_disc(&object.ellipse, rgb)],
        spheres: vec![SpherePrimitive {
            pose: Some(pose_2d(x, y, 0.05, 0.0)),
            size: Some(Vector3 {
                x: 0.1,
                y: 0.1,
                z: 0.1,
            }),
            color: Some(colour(rgb, 1.0)),
        }],
        texts: vec![TextPrimitive {
            pose: Some(pose_2d(x, y, 0.4, 0.0)),
            billboard: true,
            font_size: 14.0,
            scale_invariant: true,
            color: Some(colour([255, 255, 255], 1.0)),
            text: format!(
                "{} {} (p {:.2})",
                object.label, object.id, object.existence_probability
            ),
        }],
        ..SceneEntity::default()
    }
}

/// The update from the objects last sent (`previous` ids) to `objects`: every current track
/// again (replacing its entity), and a deletion for each track that is gone.
pub fn objects_update(
    objects: &[ObjectExport],
    previous: &[u64],
    timestamp: Timestamp,
) -> SceneUpdate {
    let deletions = previous
        .iter()
        .filter(|id| !objects.iter().any(|o| o.id == **id))
        .map(|&id| SceneEntityDeletion {
            timestamp: Some(timestamp),
            r#type: DeletionType::MatchingId as i32,
            id: entity_id(id),
        })
        .collect();
    SceneUpdate {
        deletions,
        entities: objects.iter().map(|o| entity(o, timestamp)).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2, Point2, Rotation2};

    #[test]
    fn the_disc_spans_the_95_percent_ellipse_of_the_covariance() {
        // Variances 4 and 1 m² along axes turned by 0.3 rad.
        let r = Rotation2::new(0.3).into_inner();
        let covariance = r * Matrix2::new(4.0, 0.0, 0.0, 1.0) * r.transpose();
        let ellipse = Ellipse::at_95(Point2::new(1.0, -2.0), &covariance);
        let disc = ellipse_disc(&ellipse, [0, 0, 0]);
        let size = disc.size.unwrap();
        // chi² with 2 degrees of freedom at 95 %: 5.991.
        assert!((size.x - 2.0 * (5.991_f64 * 4.0).sqrt()).abs() < 1e-3);
        assert!((size.y - 2.0 * 5.991_f64.sqrt()).abs() < 1e-3);
        let pose = disc.pose.unwrap();
        let q = pose.orientation.unwrap();
        let yaw = 2.0 * q.z.atan2(q.w);
        assert!((yaw - 0.3).abs() < 1e-9, "{yaw}");
        let p = pose.position.unwrap();
        assert_eq!((p.x, p.y), (1.0, -2.0));
    }

    fn object(id: u64) -> ObjectExport {
        let ellipse = Ellipse::at_95(Point2::new(0.0, 0.0), &Matrix2::identity());
        ObjectExport {
            id,
            label: "chair".into(),
            mean: [0.0, 0.0],
            covariance: [1.0, 0.0, 1.0],
            map_covariance: [1.0, 0.0, 1.0],
            ellipse,
            hits: 1,
            misses: 0,
            existence_probability: 0.9,
            confidence: 0.8,
            first_seen_s: 0.0,
            last_seen_s: 0.0,
            image: None,
            confirmed: false,
        }
    }

    #[test]
    fn gone_tracks_are_deleted_by_id() {
        let update = objects_update(&[object(2), object(5)], &[1, 2], Timestamp::new(3, 0));
        let ids: Vec<_> = update.entities.iter().map(|e| e.id.as_str()).collect();
        assert_eq!(ids, ["object/2", "object/5"]);
        assert_eq!(update.deletions.len(), 1);
        assert_eq!(update.deletions[0].id, "object/1");
        assert!(update.entities[0].texts[0].text.starts_with("chair 2"));
    }
}
