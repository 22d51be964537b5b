//! How the map follows an optimisation: every keyframe moved by a rigid correction
//! (`after ∘ before⁻¹`), and anything placed in the map (a seen cell, an object, a path)
//! moves with the keyframe nearest to it before the optimisation.

use std::collections::HashMap;

use drivers::{relative_pose, Pose2};
use nalgebra::{Matrix2, Point2};

/// Buckets of the keyframes' positions, for the nearest one.
const BUCKET_M: f64 = 2.0;
/// Rings of buckets searched before falling back to the latest keyframe.
const MAX_RINGS: i64 = 8;

/// The corrections of one optimisation.
#[derive(Debug, Clone)]
pub struct Corrections {
    before: Vec<Pose2>,
    /// `after_i ∘ before_i⁻¹` for each keyframe: maps a point placed by the old estimate to
    /// where the new one puts it.
    moves: Vec<Pose2>,
    buckets: HashMap<(i64, i64), Vec<usize>>,
    largest_m: f64,
    largest_rad: f64,
}

fn bucket(p: &Point2<f64>) -> (i64, i64) {
    (
        (p.x / BUCKET_M).floor() as i64,
        (p.y / BUCKET_M).floor() as i64,
    )
}

impl Corrections {
    /// From the keyframes' poses before and after (the shorter length counts: keyframes
    /// added by the same step have no "before").
    pub fn new(before: &[Pose2], after: &[Pose2]) -> Self {
        let n = before.len().min(after.len());
        let mut moves = Vec::with_capacity(n);
        let mut buckets: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
        let (mut largest_m, mut largest_rad) = (0.0_f64, 0.0_f64);
        for i in 0..n {
            let m = after[i].compose(&relative_pose(&before[i], &Pose2::default()));
            largest_m = largest_m.max(before[i].distance_to(&after[i]));
            largest_rad =
                largest_rad.max(drivers::wrap_angle(after[i].theta - before[i].theta).abs());
            moves.push(m);
            buckets
                .entry(bucket(&before[i].position()))
                .or_default()
                .push(i);
        }
        Self {
            before: before[..n].to_vec(),
            moves,
            buckets,
            largest_m,
            largest_rad,
        }
    }

    /// The largest keyframe move: metres, radians.
    pub fn largest(&self) -> (f64, f64) {
        (self.largest_m, self.largest_rad)
    }

    pub fn is_empty(&self) -> bool {
        self.moves.is_empty()
    }

    /// The keyframe nearest `p` by its old position (ties: the lower index).
    pub fn nearest(&self, p: &Point2<f64>) -> Option<usize> {
        let (bx, by) = bucket(p);
        let mut best: Option<(f64, usize)> = None;
        let ring_of = |ring: i64, best: &mut Option<(f64, usize)>| {
            for dx in -ring..=ring {
                for dy in -ring..=ring {
                    if dx.abs() != ring && dy.abs() != ring {
                        continue;
                    }
                    for &i in self.buckets.get(&(bx + dx, by + dy)).into_iter().flatten() {
                        let d = (self.before[i].position() - p).norm_squared();
                        if best.is_none_or(|(bd, bi)| d < bd || (d == bd && i < bi)) {
                            *best = Some((d, i));
                        }
                    }
                }
            }
        };
        for ring in 0..=MAX_RINGS {
            ring_of(ring, &mut best);
            if best.is_some() {
                // The next ring can hold a point nearer than this ring's corners.
                ring_of(ring + 1, &mut best);
                return best.map(|(_, i)| i);
            }
        }
        self.moves.len().checked_sub(1)
    }

    /// The rigid move of keyframe `i` (identity past the end).
    pub fn move_of(&self, i: usize) -> Pose2 {
        self.moves.get(i).copied().unwrap_or_default()
    }

    /// The rigid move for something at `p`: its nearest keyframe's.
    pub fn move_at(&self, p: &Point2<f64>) -> Pose2 {
        self.nearest(p)
            .map_or(Pose2::default(), |i| self.move_of(i))
    }

    /// `p` moved with its nearest keyframe.
    pub fn apply(&self, p: &Point2<f64>) -> Point2<f64> {
        apply_move(&self.move_at(p), p)
    }
}

/// A rigid move applied to a point.
pub fn apply_move(m: &Pose2, p: &Point2<f64>) -> Point2<f64> {
    let (s, c) = m.theta.sin_cos();
    Point2::new(m.x + c * p.x - s * p.y, m.y + s * p.x + c * p.y)
}

/// A covariance turned by a rigid move.
pub fn rotate_covariance(m: &Pose2, covariance: &Matrix2<f64>) -> Matrix2<f64> {
    let (s, c) = m.theta.sin_cos();
    let r = Matrix2::new(c, -s, s, c);
    r * covariance * r.transpose()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_moves_with_its_nearest_keyframe() {
        let before = [Pose2::new(0.0, 0.0, 0.0), Pose2::new(10.0, 0.0, 0.0)];
        let after = [Pose2::new(0.0, 0.0, 0.0), Pose2::new(10.0, 0.5, 0.1)];
        let c = Corrections::new(&before, &after);
        assert_eq!(c.nearest(&Point2::new(1.0, 1.0)), Some(0));
        assert_eq!(c.nearest(&Point2::new(9.0, -1.0)), Some(1));
        // A point on keyframe 1 lands on its new position; one beside it turns with it.
        let on = c.apply(&Point2::new(10.0, 0.0));
        assert!((on - Point2::new(10.0, 0.5)).norm() < 1e-9);
        let beside = c.apply(&Point2::new(11.0, 0.0));
        let expected = Point2::new(10.0 + 0.1_f64.cos(), 0.5 + 0.1_f64.sin());
        assert!((beside - expected).norm() < 1e-9, "{beside:?}");
        assert!((c.largest().0 - 0.5).abs() < 1e-9);
    }

    #[test]
    fn far_points_fall_back_to_the_latest_keyframe() {
        let before = [Pose2::new(0.0, 0.0, 0.0), Pose2::new(1.0, 0.0, 0.0)];
        let after = [Pose2::new(0.0, 0.0, 0.0), Pose2::new(1.0, 0.2, 0.0)];
        let c = Corrections::new(&before, &after);
        assert_eq!(c.nearest(&Point2::new(500.0, 0.0)), Some(1));
        assert!(Corrections::new(&[], &[])
            .nearest(&Point2::new(0.0, 0.0))
            .is_none());
    }
}
