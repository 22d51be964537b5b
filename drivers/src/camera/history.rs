//! Recent head angles and robot poses, to give an image the pan angle and odometry pose at
//! the instant it was taken.

use std::collections::VecDeque;

use crate::types::{lerp_angle, Pose2};

/// How much is kept: more than any frame waits (latency plus a recognition period).
const KEEP_S: f64 = 5.0;
/// A stamp whose neighbouring samples are farther than this gets no pose: with the head or
/// base silent, an angle from long ago would put the objects in the wrong place.
pub const MAX_GAP_S: f64 = 0.5;

/// Where the head pointed and where the robot was, at one stamp.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub stamp_s: f64,
    pub pan_rad: f64,
    pub pose_in_odom: Pose2,
}

/// What the history says about one stamp.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Lookup {
    /// Interpolated between the samples around the stamp.
    At { pan_rad: f64, pose_in_odom: Pose2 },
    /// Newer than every sample: the next ones have not arrived yet.
    Later,
    /// Older than every sample kept: it can never be placed.
    TooOld,
    /// A neighbouring sample is more than [`MAX_GAP_S`] away.
    Gap,
}

/// Samples in stamp order (an older one arriving late is ignored).
#[derive(Debug, Default)]
pub struct History {
    samples: VecDeque<Sample>,
}

impl History {
    pub fn push(&mut self, s: Sample) {
        if !(s.stamp_s.is_finite() && s.pan_rad.is_finite() && s.pose_in_odom.is_finite()) {
            return;
        }
        if self.samples.back().is_some_and(|b| s.stamp_s < b.stamp_s) {
            return;
        }
        self.samples.push_back(s);
        while self
            .samples
            .front()
            .is_some_and(|f| s.stamp_s - f.stamp_s > KEEP_S)
        {
            self.samples.pop_front();
        }
    }

    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    pub fn at(&self, stamp_s: f64) -> Lookup {
        let (Some(first), Some(last)) = (self.samples.front(), self.samples.back()) else {
            return Lookup::Later;
        };
        if !stamp_s.is_finite() || stamp_s < first.stamp_s {
            return Lookup::TooOld;
        }
        if stamp_s > last.stamp_s {
            return Lookup::Later;
        }
        // `stamp_s` is within [first, last], so a sample at or after it exists.
        let i = self.samples.partition_point(|s| s.stamp_s < stamp_s);
        let b = self.samples[i];
        let a = if i == 0 { b } else { self.samples[i - 1] };
        if stamp_s - a.stamp_s > MAX_GAP_S || b.stamp_s - stamp_s > MAX_GAP_S {
            return Lookup::Gap;
        }
        let span = b.stamp_s - a.stamp_s;
        let f = if span > 0.0 {
            (stamp_s - a.stamp_s) / span
        } else {
            1.0
        };
        Lookup::At {
            pan_rad: lerp_angle(a.pan_rad, b.pan_rad, f),
            pose_in_odom: a.pose_in_odom.lerp(&b.pose_in_odom, f),
        }
    }
}
