//! The latest decision: its sampled candidates as arrows coloured by score (low blue to high
//! red; the chosen one larger, white, with a ring), the tour's stops as a line, and the
//! frontier regions it used as a `foxglove.PointCloud` (one point per frontier cell, field
//! `region`).

use ::foxglove::bytes::Bytes;
use ::foxglove::schemas::packed_element_field::NumericType;
use ::foxglove::schemas::{
    ArrowPrimitive, CylinderPrimitive, PackedElementField, PointCloud, SceneEntity, SceneUpdate,
    Timestamp, Vector3,
};

use super::geometry::{colour, pose_2d};
use super::lines::polyline;
use crate::serve::messages::DecisionMsg;

/// The candidates' colour ramp at `f` in [0, 1]: blue (lowest score) to red (highest).
pub fn score_rgb(f: f64) -> [u8; 3] {
    let f = if f.is_finite() {
        f.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let lerp = |a: f64, b: f64| (a + (b - a) * f).round() as u8;
    [lerp(40.0, 230.0), lerp(90.0, 60.0), lerp(230.0, 40.0)]
}

/// Where each score lies between the decision's lowest and highest (all 1 when they are
/// equal).
pub fn score_fractions(scores: &[f64]) -> Vec<f64> {
    let finite = scores.iter().copied().filter(|s| s.is_finite());
    let lo = finite.clone().fold(f64::INFINITY, f64::min);
    let hi = finite.fold(f64::NEG_INFINITY, f64::max);
    scores
        .iter()
        .map(|&s| {
            if !s.is_finite() {
                0.0
            } else if hi > lo {
                (s - lo) / (hi - lo)
            } else {
                1.0
            }
        })
        .collect()
}

pub fn candidates_update(decision: &DecisionMsg, timestamp: Timestamp) -> SceneUpdate {
    let scores: Vec<f64> = decision.candidates.iter().map(|c| c.score).collect();
    let fractions = score_fractions(&scores);
    let mut arrows = Vec::with_capacity(decision.candidates.len());
    let mut cylinders = Vec::new();
    for (i, (c, f)) in decision.candidates.iter().zip(fractions).enumerate() {
        let chosen = decision.chosen == Some(i);
        let scale = if chosen { 2.0 } else { 1.0 };
        arrows.push(ArrowPrimitive {
            pose: Some(pose_2d(c.x, c.y, 0.05, c.theta)),
            shaft_length: 0.25 * scale,
            shaft_diameter: 0.03 * scale,
            head_length: 0.1 * scale,
            head_diameter: 0.08 * scale,
            color: Some(if chosen {
                colour([255, 255, 255], 1.0)
            } else {
                colour(score_rgb(f), 0.9)
            }),
        });
        if chosen {
            cylinders.push(CylinderPrimitive {
                pose: Some(pose_2d(c.x, c.y, 0.01, 0.0)),
                size: Some(Vector3 {
                    x: 0.5,
                    y: 0.5,
                    z: 0.02,
                }),
                bottom_scale: 1.0,
                top_scale: 1.0,
                color: Some(colour([255, 255, 255], 0.5)),
            });
        }
    }
    let mut lines = Vec::new();
    if decision.tour.len() > 1 {
        lines.push(polyline(
            &decision.tour,
            0.03,
            1.5,
            colour([200, 120, 255], 0.8),
        ));
    }
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![SceneEntity {
            timestamp: Some(timestamp),
            frame_id: "map".into(),
            id: "decision".into(),
            arrows,
            cylinders,
            lines,
            ..SceneEntity::default()
        }],
    }
}

/// Bytes per frontier point: x, y, z as f32, then the region's index as u32.
pub const FRONTIER_POINT_STRIDE: usize = 16;

/// The frontier regions (each its cells' centres, metres, map) as one point cloud.
pub fn frontiers_cloud(frontiers: &[Vec<[f64; 2]>], timestamp: Timestamp) -> PointCloud {
    let count: usize = frontiers.iter().map(Vec::len).sum();
    let mut data = Vec::with_capacity(count * FRONTIER_POINT_STRIDE);
    for (region, cells) in frontiers.iter().enumerate() {
        let region = u32::try_from(region).unwrap_or(u32::MAX);
        for &[x, y] in cells {
            data.extend_from_slice(&(x as f32).to_le_bytes());
            data.extend_from_slice(&(y as f32).to_le_bytes());
            data.extend_from_slice(&0.02_f32.to_le_bytes());
            data.extend_from_slice(&region.to_le_bytes());
        }
    }
    let field = |name: &str, offset: u32, t: NumericType| PackedElementField {
        name: name.into(),
        offset,
        r#type: t as i32,
    };
    PointCloud {
        timestamp: Some(timestamp),
        frame_id: "map".into(),
        pose: Some(pose_2d(0.0, 0.0, 0.0, 0.0)),
        point_stride: FRONTIER_POINT_STRIDE as u32,
        fields: vec![
            field("x", 0, NumericType::Float32),
            field("y", 4, NumericType::Float32),
            field("z", 8, NumericType::Float32),
            field("region", 12, NumericType::Uint32),
        ],
        data: Bytes::from(data),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::serve::messages::CandidateMsg;
    use engine::{CandidateSource, Dominant};

    fn candidate(x: f64, score: f64) -> CandidateMsg {
        CandidateMsg {
            x,
            y: 0.0,
            theta: 0.0,
            s_obj: 0.0,
            s_map: 0.0,
            s_dist: 0.0,
            score,
            dominant: Dominant::Frontier,
            source: CandidateSource::Global,
        }
    }

    fn decision() -> DecisionMsg {
        DecisionMsg {
            t: 1.0,
            seq: 1,
            candidates: vec![
                candidate(0.0, 1.0),
                candidate(1.0, 3.0),
                candidate(2.0, 2.0),
            ],
            chosen: Some(1),
            goal: None,
            frontiers: vec![vec![[0.0, 0.0], [0.05, 0.0]], vec![[1.0, 1.0]]],
            tour: Vec::new(),
        }
    }

    #[test]
    fn candidates_are_coloured_by_score_and_the_chosen_one_marked() {
        assert_eq!(score_fractions(&[1.0, 3.0, 2.0]), vec![0.0, 1.0, 0.5]);
        assert_eq!(score_fractions(&[2.0, 2.0]), vec![1.0, 1.0]);
        let update = candidates_update(&decision(), Timestamp::new(1, 0));
        let e = &update.entities[0];
        assert_eq!(e.arrows.len(), 3);
        assert_eq!(
            e.cylinders.len(),
            1,
            "one ring, around the chosen candidate"
        );
        let ring = e.cylinders[0].pose.unwrap().position.unwrap();
        assert_eq!(ring.x, 1.0);
        let lowest = e.arrows[0].color.unwrap();
        assert!(lowest.b > lowest.r, "the lowest score is blue");
        assert!(e.arrows[1].shaft_length > e.arrows[0].shaft_length);
    }

    #[test]
    fn frontier_cells_become_points_with_their_region() {
        let cloud = frontiers_cloud(&decision().frontiers, Timestamp::new(1, 0));
        assert_eq!(cloud.data.len(), 3 * FRONTIER_POINT_STRIDE);
        let third = &cloud.data[2 * FRONTIER_POINT_STRIDE..];
        let x = f32::from_le_bytes([third[0], third[1], third[2], third[3]]);
        let region = u32::from_le_bytes([third[12], third[13], third[14], third[15]]);
        assert_eq!((x, region), (1.0, 1));
    }
}
