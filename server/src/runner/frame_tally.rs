//! What the server shows of a robot it does not simulate (a real robot, a replayed log),
//! read off the frames the engine is given: the head's pan and the distance driven.

use drivers::{Pose2, SensorFrame};

#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FrameTally {
    pub pan_rad: f64,
    /// Along odometry, frame to frame.
    pub distance_m: f64,
    last_odom: Option<Pose2>,
}

impl FrameTally {
    pub fn observe(&mut self, frame: &SensorFrame) {
        match frame {
            SensorFrame::Camera(c) => self.pan_rad = c.pan_rad,
            SensorFrame::Odometry(o) => {
                if let Some(p) = self.last_odom {
                    self.distance_m += p.distance_to(&o.pose);
                }
                self.last_odom = Some(o.pose);
            }
            _ => {}
        }
    }
}
