//! Where the robot stands on a known map when a mission starts on one (docs/saved-state.md):
//! told, at the odometry frame's origin, or found by matching its first scan against the map
//! (`localization::global`). While the engine does not know, it sends no command and takes
//! no frame into the map: a wrong guess would ruin the map it was given. When no place fits
//! the scan, or two do, it says why ([`EngineEvent::NotLocated`]) and waits for the operator
//! to say where the robot is ([`Engine::set_pose_in_map`], rviz's "2D Pose Estimate").

use drivers::{Pose2, SensorFrame};

use super::{Engine, EngineEvent};
use crate::localization::global::{locate, GlobalParams};

/// Where the robot stands in a known map at the mission's first frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PoseOnMap {
    /// The map frame is the odometry frame (the robot starts where the saved mission did).
    OdometryFrame,
    /// The operator (or the command line) says where.
    Told(Pose2),
    /// Found by matching the first scan against the map.
    Locate,
}

/// What the engine still has to learn of its pose before the mission can start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Anchor {
    /// The robot is at this map pose at the next odometry or laser frame.
    At(Pose2),
    /// The next scan says where (a global match).
    Locate,
    /// The match failed: the operator has to say where.
    AwaitingPose,
}

/// Why the operator's pose was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SetPoseError {
    #[error("the robot's pose is known already: it is set only while the mission waits for it")]
    NotAwaiting,
    #[error("the pose ({x}, {y}, {theta}) is not finite or too far out")]
    OutOfRange { x: f64, y: f64, theta: f64 },
}

impl Engine {
    /// True while the mission waits for the operator to say where the robot is on its known
    /// map: the first scan fitted no place on it, or two.
    pub fn awaiting_pose(&self) -> bool {
        self.now.anchor == Some(Anchor::AwaitingPose)
    }

    /// The operator says where the robot stands in the map, while the mission waits for it
    /// (a known map whose first scan matched nowhere, or in two places): the next frame
    /// anchors the map there and the mission starts.
    pub fn set_pose_in_map(&mut self, pose: Pose2) -> Result<(), SetPoseError> {
        // Also before the first scan: the operator may know better than the match.
        if !matches!(self.now.anchor, Some(Anchor::Locate | Anchor::AwaitingPose)) {
            return Err(SetPoseError::NotAwaiting);
        }
        if !pose_in_range(&pose) {
            return Err(SetPoseError::OutOfRange {
                x: pose.x,
                y: pose.y,
                theta: pose.theta,
            });
        }
        self.now.anchor = Some(Anchor::At(pose));
        Ok(())
    }

    /// Anchors the map at `frame` if the engine still has to: true when the frame must not be
    /// taken further (the pose is not known yet).
    pub(super) fn anchoring(&mut self, frame: &SensorFrame) -> bool {
        let Some(anchor) = self.now.anchor else {
            return false;
        };
        match anchor {
            Anchor::At(pose_in_map) => {
                if self.anchor_at(&pose_in_map, frame) {
                    self.now.anchor = None;
                    false
                } else {
                    // A camera frame's pose is the head's: the next frame anchors instead.
                    true
                }
            }
            Anchor::Locate => {
                if let SensorFrame::Laser(scan) = frame {
                    self.locate_with(scan, frame);
                }
                self.now.anchor.is_some()
            }
            Anchor::AwaitingPose => true,
        }
    }

    /// Sets `map_from_odom` so that the robot's odometry pose in `frame` is `pose_in_map`;
    /// false for a camera frame, whose pose is the head's: the next frame anchors instead.
    fn anchor_at(&mut self, pose_in_map: &Pose2, frame: &SensorFrame) -> bool {
        let pose_in_odom = match frame {
            SensorFrame::Odometry(o) => o.pose,
            SensorFrame::Laser(s) => s.pose_in_odom,
            SensorFrame::Camera(_) | SensorFrame::Detections(_) => return false,
        };
        let map_from_odom = pose_in_map.to_isometry() * pose_in_odom.to_isometry().inverse();
        self.map
            .localizer
            .set_map_from_odom(Pose2::from_isometry(&map_from_odom));
        true
    }

    fn locate_with(&mut self, scan: &drivers::LaserScan, frame: &SensorFrame) {
        let t_s = self.now.now_s;
        let found = locate(
            &self.map.grid,
            scan,
            &self.setup.config.localization,
            &GlobalParams::default(),
        );
        match found {
            Ok(m) => {
                self.anchor_at(&m.pose, frame);
                self.now.anchor = None;
                self.events.push(EngineEvent::Located {
                    t_s,
                    pose: m.pose,
                    hit_fraction: m.hit_fraction,
                });
            }
            Err(e) => {
                self.now.anchor = Some(Anchor::AwaitingPose);
                self.events.push(EngineEvent::NotLocated {
                    t_s,
                    reason: e.to_string(),
                });
            }
        }
    }
}

pub(super) fn pose_in_range(p: &Pose2) -> bool {
    p.is_finite() && p.x.abs() <= super::MAX_POSE_COORD_M && p.y.abs() <= super::MAX_POSE_COORD_M
}

impl PoseOnMap {
    pub(super) fn anchor(self) -> Option<Anchor> {
        match self {
            PoseOnMap::OdometryFrame => None,
            PoseOnMap::Told(p) => Some(Anchor::At(p)),
            PoseOnMap::Locate => Some(Anchor::Locate),
        }
    }
}
