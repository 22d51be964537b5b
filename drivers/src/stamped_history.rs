//! Recent stamped samples (odometry poses, head angles), to give a frame the value at its own
//! stamp: [`StampedHistory`], the one history every driver uses.
//!
//! One gap policy: a value is computed only from samples within `max_gap_s` of the stamp
//! asked for. Between two samples it is interpolated when both are that close; past either
//! end the end sample is held when it is that close; anything else is refused. With a device
//! silent, a value from long ago would put the frame in the wrong place, which is worse for
//! the map than no frame.

use std::collections::VecDeque;

use crate::types::Pose2;

/// The default of `max_gap_s`: at the devices' 10-50 Hz a stamp is always far closer to a
/// sample than this, unless the device went silent.
pub const DEFAULT_MAX_GAP_S: f64 = 0.5;

/// A sample value that can be interpolated between two stamps.
pub trait Interpolate: Copy {
    /// The value a fraction `f` (in `[0, 1]`) of the way from `self` to `to`. A type that
    /// cannot be interpolated may return the nearer of the two.
    fn interpolate(&self, to: &Self, f: f64) -> Self;

    /// Whether every number in the value is finite; the history refuses others.
    fn is_finite(&self) -> bool;
}

impl Interpolate for Pose2 {
    /// Position on the straight line, heading on the shortest arc.
    fn interpolate(&self, to: &Self, f: f64) -> Self {
        self.lerp(to, f)
    }

    fn is_finite(&self) -> bool {
        Pose2::is_finite(self)
    }
}

/// Why a stamp got no value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum Refused {
    #[error("no samples yet")]
    Empty,
    #[error("the stamp is not finite")]
    NotFinite,
    /// Older than every sample kept, by more than the gap: it can never get a value.
    #[error("older than every sample by more than the max gap")]
    TooOld,
    /// Newer than every sample, by more than the gap: later samples may still place it.
    #[error("newer than every sample by more than the max gap")]
    Later,
    /// Between two samples, one of them more than the gap away (the device was silent).
    #[error("a neighbouring sample is more than the max gap away")]
    Gap,
}

/// At most `capacity` samples, oldest first, stamps non-decreasing.
#[derive(Debug, Clone)]
pub struct StampedHistory<T> {
    samples: VecDeque<(f64, T)>,
    capacity: usize,
    max_gap_s: f64,
}

impl<T: Interpolate> StampedHistory<T> {
    /// Keeps the newest `capacity` samples (at least one) and refuses stamps farther than
    /// `max_gap_s` (a negative or NaN gap is taken as 0) from the samples they would use.
    pub fn new(capacity: usize, max_gap_s: f64) -> Self {
        let capacity = capacity.max(1);
        Self {
            samples: VecDeque::with_capacity(capacity),
            capacity,
            // `f64::max` returns the other operand for NaN.
            max_gap_s: max_gap_s.max(0.0),
        }
    }

    /// [`Self::new`] with [`DEFAULT_MAX_GAP_S`].
    pub fn with_capacity(capacity: usize) -> Self {
        Self::new(capacity, DEFAULT_MAX_GAP_S)
    }

    pub fn max_gap_s(&self) -> f64 {
        self.max_gap_s
    }

    /// Adds a sample; returns `false` (and keeps nothing) for one older than the newest, as
    /// interpolation needs ordered stamps and a late sample adds nothing, or one that is not
    /// finite.
    pub fn push(&mut self, stamp_s: f64, value: T) -> bool {
        if !stamp_s.is_finite() || !value.is_finite() {
            return false;
        }
        if self.latest_stamp_s().is_some_and(|last| stamp_s < last) {
            return false;
        }
        if self.samples.len() == self.capacity {
            self.samples.pop_front();
        }
        self.samples.push_back((stamp_s, value));
        true
    }

    pub fn latest_stamp_s(&self) -> Option<f64> {
        self.samples.back().map(|&(s, _)| s)
    }

    pub fn len(&self) -> usize {
        self.samples.len()
    }

    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// The value at `stamp_s`, under the module's gap policy.
    pub fn at(&self, stamp_s: f64) -> Result<T, Refused> {
        if !stamp_s.is_finite() {
            return Err(Refused::NotFinite);
        }
        let gap_s = self.max_gap_s;
        // `older` is the newest sample at or before the stamp, `newer` the first after it.
        let i = self.samples.partition_point(|&(s, _)| s <= stamp_s);
        let older = i.checked_sub(1).and_then(|j| self.samples.get(j));
        match (older, self.samples.get(i)) {
            // Exactly on a sample: its value, not a rounded interpolation.
            (Some(&(a_s, a)), _) if a_s == stamp_s => Ok(a),
            (Some(&(a_s, a)), Some(&(b_s, b))) => {
                if stamp_s - a_s > gap_s || b_s - stamp_s > gap_s {
                    return Err(Refused::Gap);
                }
                // `a_s < stamp_s < b_s` here, so the span is positive.
                Ok(a.interpolate(&b, (stamp_s - a_s) / (b_s - a_s)))
            }
            (Some(&(a_s, a)), None) if stamp_s - a_s <= gap_s => Ok(a),
            (Some(_), None) => Err(Refused::Later),
            (None, Some(&(b_s, b))) if b_s - stamp_s <= gap_s => Ok(b),
            (None, Some(_)) => Err(Refused::TooOld),
            (None, None) => Err(Refused::Empty),
        }
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;

    /// A plain number, to check the policy without angles in the way.
    #[derive(Debug, Clone, Copy, PartialEq)]
    struct X(f64);

    impl Interpolate for X {
        fn interpolate(&self, to: &Self, f: f64) -> Self {
            X(self.0 + f * (to.0 - self.0))
        }
        fn is_finite(&self) -> bool {
            self.0.is_finite()
        }
    }

    fn history(samples: &[(f64, f64)]) -> StampedHistory<X> {
        let mut h = StampedHistory::with_capacity(100);
        for &(s, x) in samples {
            assert!(h.push(s, X(x)));
        }
        h
    }

    #[test]
    fn interpolates_between_and_holds_the_ends_within_the_gap() {
        // Stamps exact in binary, so the values compare exactly.
        let h = history(&[(1.0, 0.0), (1.25, 2.0), (1.5, 4.0)]);
        assert_eq!(h.at(1.125), Ok(X(1.0)));
        assert_eq!(h.at(1.25), Ok(X(2.0)));
        assert_eq!(h.at(0.5), Ok(X(0.0)));
        assert_eq!(h.at(2.0), Ok(X(4.0)));
        assert_eq!(h.at(0.49), Err(Refused::TooOld));
        assert_eq!(h.at(2.01), Err(Refused::Later));
        assert_eq!(h.at(f64::NAN), Err(Refused::NotFinite));
        assert_eq!(h.at(f64::INFINITY), Err(Refused::NotFinite));
        assert_eq!(history(&[]).at(1.0), Err(Refused::Empty));
    }

    #[test]
    fn a_stamp_in_a_gap_is_refused_even_next_to_one_sample() {
        let h = history(&[(1.0, 0.0), (2.2, 12.0)]);
        // 0.1 s after a sample, but the other one is 1.1 s away.
        assert_eq!(h.at(1.1), Err(Refused::Gap));
        assert_eq!(h.at(1.6), Err(Refused::Gap));
        assert_eq!(h.at(2.2), Ok(X(12.0)));
        // A gap of exactly `max_gap_s` either side is still placed.
        let h = history(&[(1.0, 0.0), (2.0, 10.0)]);
        assert_eq!(h.at(1.5), Ok(X(5.0)));
    }

    #[test]
    fn late_and_non_finite_samples_are_refused_and_capacity_bounds_it() {
        let mut h = StampedHistory::new(3, 0.2);
        assert!(h.push(2.0, X(0.0)));
        assert!(!h.push(1.0, X(0.0)));
        assert!(!h.push(f64::NAN, X(0.0)));
        assert!(!h.push(3.0, X(f64::INFINITY)));
        // Equal stamps are kept: the later one wins at that stamp.
        assert!(h.push(2.0, X(1.0)));
        assert_eq!(h.at(2.0), Ok(X(1.0)));
        for i in 0..10 {
            assert!(h.push(3.0 + f64::from(i), X(0.0)));
        }
        assert_eq!((h.len(), h.latest_stamp_s()), (3, Some(12.0)));
        assert_eq!(h.at(9.7), Err(Refused::TooOld));
        assert_eq!(h.max_gap_s(), 0.2);
        assert_eq!(StampedHistory::<X>::new(0, f64::NAN).max_gap_s(), 0.0);
    }

    #[test]
    fn poses_turn_the_short_way_round() {
        let mut h = StampedHistory::with_capacity(4);
        h.push(1.0, Pose2::new(0.0, 0.0, 3.1));
        h.push(1.1, Pose2::new(1.0, 0.0, -3.1));
        let p = h.at(1.05).unwrap();
        assert!((p.x - 0.5).abs() < 1e-9);
        assert!(p.theta.abs() > 3.1, "{p:?}");
    }

    proptest! {
        /// Whatever the samples, a value comes only from samples within the gap, and lies
        /// between them.
        #[test]
        fn a_value_only_from_samples_within_the_gap(
            steps in prop::collection::vec((0.0f64..1.5, -10.0f64..10.0), 0..20),
            stamp_s in -1.0f64..30.0,
            max_gap_s in 0.0f64..1.0,
        ) {
            let mut h = StampedHistory::new(8, max_gap_s);
            let mut t_s = 0.0;
            let mut kept = Vec::new();
            for (dt_s, x) in steps {
                t_s += dt_s;
                h.push(t_s, X(x));
                kept.push((t_s, x));
            }
            let kept = &kept[kept.len().saturating_sub(8)..];
            prop_assert_eq!(h.len(), kept.len());
            let near: Vec<f64> = kept
                .iter()
                .filter(|(s, _)| (s - stamp_s).abs() <= max_gap_s)
                .map(|&(_, x)| x)
                .collect();
            match h.at(stamp_s) {
                Ok(X(x)) => {
                    prop_assert!(!near.is_empty());
                    let lo = near.iter().copied().fold(f64::INFINITY, f64::min);
                    let hi = near.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    prop_assert!(x >= lo - 1e-9 && x <= hi + 1e-9, "{} not in [{}, {}]", x, lo, hi);
                }
                Err(Refused::Empty) => prop_assert!(kept.is_empty()),
                Err(Refused::Gap) => {
                    let inside = kept.first().is_some_and(|f| f.0 < stamp_s)
                        && kept.last().is_some_and(|l| l.0 > stamp_s);
                    prop_assert!(inside);
                }
                Err(_) => prop_assert!(near.is_empty()),
            }
        }
    }
}
