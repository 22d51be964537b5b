//! Where things are: the frames (`map` → `odom` → `base_link` → `camera`) as
//! `foxglove.FrameTransforms`, the robot's pose as `foxglove.PoseInFrame`, the laser scan as
//! `foxglove.LaserScan` placed where it was taken.

use ::foxglove::schemas::{
    FrameTransform, FrameTransforms, LaserScan, PoseInFrame, Timestamp, Vector3,
};
use drivers::{LaserScan as Scan, Pose2};

use super::geometry::{pose_2d, yaw_quaternion};

/// The camera's height above the base, for the 3D view only (the engine is planar).
pub const CAMERA_HEIGHT_M: f64 = 0.5;

/// `to_from_from` as the transform from parent `to` to child `from`.
fn transform(
    parent: &str,
    child: &str,
    pose: &Pose2,
    z_m: f64,
    timestamp: Timestamp,
) -> FrameTransform {
    FrameTransform {
        timestamp: Some(timestamp),
        parent_frame_id: parent.into(),
        child_frame_id: child.into(),
        translation: Some(Vector3 {
            x: pose.x,
            y: pose.y,
            z: z_m,
        }),
        rotation: Some(yaw_quaternion(pose.theta)),
    }
}

/// The robot in odometry from its map pose and the engine's correction:
/// `pose_in_odom = map_from_odom⁻¹ ∘ pose_in_map`.
pub fn pose_in_odom(map_from_odom: &Pose2, pose_in_map: &Pose2) -> Pose2 {
    Pose2::from_isometry(&(map_from_odom.to_isometry().inverse() * pose_in_map.to_isometry()))
}

/// The frames at one instant: `map → odom` (the engine's correction), `odom → base_link`
/// (the robot), `base_link → camera` (the head's mount turned by its pan).
pub fn frame_transforms(
    map_from_odom: &Pose2,
    pose_in_map: &Pose2,
    head_in_robot: &Pose2,
    pan_rad: f64,
    timestamp: Timestamp,
) -> FrameTransforms {
    let robot_in_odom = pose_in_odom(map_from_odom, pose_in_map);
    let camera_in_robot = head_in_robot.compose(&Pose2::new(0.0, 0.0, pan_rad));
    FrameTransforms {
        transforms: vec![
            transform("map", "odom", map_from_odom, 0.0, timestamp),
            transform("odom", "base_link", &robot_in_odom, 0.0, timestamp),
            transform(
                "base_link",
                "camera",
                &camera_in_robot,
                CAMERA_HEIGHT_M,
                timestamp,
            ),
        ],
    }
}

pub fn robot_pose(pose_in_map: &Pose2, timestamp: Timestamp) -> PoseInFrame {
    PoseInFrame {
        timestamp: Some(timestamp),
        frame_id: "map".into(),
        pose: Some(pose_2d(
            pose_in_map.x,
            pose_in_map.y,
            0.0,
            pose_in_map.theta,
        )),
    }
}

/// The scan in frame `odom`, from the laser's pose when it was taken (its own odometry pose
/// composed with the mount), so that it lines up whatever the robot did since. Beams with
/// no return or an unknown reading are NaN: not drawn.
pub fn laser_scan(scan: &Scan, timestamp: Timestamp) -> LaserScan {
    let laser_in_odom = scan.pose_in_odom.compose(&scan.laser_in_robot);
    let ranges = scan
        .ranges_m
        .iter()
        .map(|&r| {
            let r = f64::from(r);
            if r.is_finite() && r >= scan.range_min_m && r < scan.range_max_m {
                r
            } else {
                f64::NAN
            }
        })
        .collect::<Vec<_>>();
    let last = ranges.len().saturating_sub(1) as f64;
    LaserScan {
        timestamp: Some(timestamp),
        frame_id: "odom".into(),
        pose: Some(pose_2d(
            laser_in_odom.x,
            laser_in_odom.y,
            0.1,
            laser_in_odom.theta,
        )),
        start_angle: scan.angle_min_rad,
        end_angle: scan.angle_min_rad + scan.angle_increment_rad * last,
        ranges,
        intensities: Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_frames_chain_back_to_the_map_pose() {
        let map_from_odom = Pose2::new(1.0, -0.5, 0.2);
        let pose_in_map = Pose2::new(3.0, 2.0, 1.0);
        let odom = pose_in_odom(&map_from_odom, &pose_in_map);
        let back = map_from_odom.compose(&odom);
        assert!(back.distance_to(&pose_in_map) < 1e-12);
        assert!((drivers::wrap_angle(back.theta - pose_in_map.theta)).abs() < 1e-12);
        let t = frame_transforms(
            &map_from_odom,
            &pose_in_map,
            &Pose2::new(0.1, 0.0, 0.0),
            0.5,
            Timestamp::new(0, 0),
        );
        let names: Vec<_> = t
            .transforms
            .iter()
            .map(|f| (f.parent_frame_id.as_str(), f.child_frame_id.as_str()))
            .collect();
        assert_eq!(
            names,
            [
                ("map", "odom"),
                ("odom", "base_link"),
                ("base_link", "camera")
            ]
        );
        let camera = &t.transforms[2];
        let q = camera.rotation.unwrap();
        assert!((2.0 * q.z.atan2(q.w) - 0.5).abs() < 1e-12);
        assert_eq!(camera.translation.unwrap().x, 0.1);
    }

    #[test]
    fn the_scan_is_placed_where_it_was_taken() {
        let scan = Scan {
            stamp_s: 1.0,
            pose_in_odom: Pose2::new(2.0, 0.0, std::f64::consts::FRAC_PI_2),
            laser_in_robot: Pose2::new(0.2, 0.0, 0.0),
            angle_min_rad: -1.0,
            angle_increment_rad: 0.5,
            range_min_m: 0.1,
            range_max_m: 10.0,
            ranges_m: vec![1.0, f32::NAN, 10.0, f32::INFINITY, 0.05],
        };
        let msg = laser_scan(&scan, Timestamp::new(1, 0));
        let p = msg.pose.unwrap().position.unwrap();
        assert!((p.x - 2.0).abs() < 1e-12 && (p.y - 0.2).abs() < 1e-12);
        assert_eq!((msg.start_angle, msg.end_angle), (-1.0, 1.0));
        assert_eq!(msg.ranges[0], 1.0);
        assert!(msg.ranges[1..].iter().all(|r| r.is_nan()));
    }
}
