//! The built-in simulator: a [`RobotDriver`](crate::RobotDriver) over a [`World`], stepped by
//! its caller.
//!
//! Models (defaults in [`SimConfig`]; see also `docs/worlds.md`):
//! - Base: differential drive. Commands are clamped to the robot's speed limits, then the
//!   actual velocity approaches them within the acceleration limits; the pose follows the exact
//!   arc. A step that would make the footprint disc touch a wall or object is not taken: the
//!   robot stays put, its velocity drops to zero, and one collision is counted per contact
//!   episode (the episode ends once the robot is clear again by a small margin).
//! - Odometry: every step, the true motion of the step distorted by the drift model of
//!   [`OdometryNoise`](crate::OdometryNoise) (on by default) and added up; every frame's
//!   `pose_in_odom` is that drifting pose. The true pose is for metrics only ([`Simulator::true_pose`]).
//! - Camera: every step, the head's pan angle (tilt 0); the head turns toward its target at
//!   `pan_rate_rad_s`.
//! - Laser: every `laser_period_s`, from t = 0; ray cast against walls and objects, Gaussian
//!   range noise of `range_noise_m`, clamped below at `range_min_m`; no return (infinity)
//!   beyond `range_max_m`.
//! - Object detector (`detector.rs`, settings in [`DetectorModel`]): every
//!   `detection_period_s`, from t = 0, a `Detections` frame, empty when nothing was
//!   recognised. Objects whose centre is in the camera's field of view and perception band and
//!   not hidden behind a wall or another object are recognised with a probability below 1
//!   that falls with distance and motion blur (from the base's speed and the camera's turn
//!   rate, base plus head); the range comes from the apparent size (error growing with the
//!   square of the distance), the bearing is off by about a degree, both worse when blurred;
//!   labels are sometimes confused, and an image now and then holds a false detection.
//! - Randomness: ChaCha8 seeded with `seed`; the laser draws from stream 0 and the detector
//!   from a stream of its own, the odometry drift from a third, so enabling, disabling or
//!   retuning the detector or the drift never changes the laser noise. The same seed, world and commands give bit-identical frames.
//!
//! Frames queue until [`poll`](crate::RobotDriver::poll) drains them; callers that step without
//! polling should poll regularly.

mod camera_image;
mod commands;
mod config;
mod detector;
mod kinematics;
mod laser;
mod scene;

#[cfg(test)]
mod tests;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::Normal;

use crate::detection::Detections;
use crate::odometry_noise::relative_pose;
use crate::types::{CameraState, Odometry, Pose2, SensorFrame, VelocityCommand};
use crate::world::World;

pub use camera_image::CameraImageConfig;
pub use config::{SimConfig, SimError};
pub use detector::DetectorModel;

use detector::{Detector, Shot};
use kinematics::{approach, integrate_arc};
use scene::Scene;

/// Contact ends once the robot is this far clear of everything (or twice a full-speed step,
/// if larger), so creeping against a wall is one collision, not one per step.
const CONTACT_RELEASE_M: f64 = 0.05;

/// ChaCha stream of the detector's generator (stream 0, the laser's, keeps the sequence it
/// had before the detector existed). Any constant other than 0 would do; this one spells
/// "detector" loosely.
const DETECTOR_STREAM: u64 = 0xde7e_c702;
/// ChaCha stream of the odometry drift, for the same reason.
const ODOMETRY_STREAM: u64 = 0x0d0_e7a1;
/// ChaCha stream of the synthetic camera (lighting and noise), apart from the others.
#[cfg(feature = "vision")]
const CAMERA_STREAM: u64 = 0xca3e_7a00;

/// Where a continued mission's simulator starts (`Simulator::resumed`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimResume {
    /// The robot's true pose when the mission was saved.
    pub pose: Pose2,
    /// Simulator steps so far: the clock starts at `steps * dt_s`.
    pub steps: u64,
    pub distance_m: f64,
    pub collisions: u64,
}

/// A simulated robot in a world.
pub struct Simulator {
    world: World,
    config: SimConfig,
    scene: Scene,
    rng: ChaCha8Rng,
    noise: Normal<f64>,
    detector: Detector,
    /// The synthetic camera and OpenCV recogniser, when `config.camera` asks for them.
    #[cfg(feature = "vision")]
    camera: Option<camera_image::SimCamera>,
    steps: u64,
    scans: u64,
    detection_frames: u64,
    pose: Pose2,
    /// The drifting pose odometry reports.
    pose_in_odom: Pose2,
    odom_rng: ChaCha8Rng,
    /// The clamped command; the guard's limit is applied when it is used.
    command: VelocityCommand,
    /// Too many unknown readings ahead slow or stop the robot (drivers' shared rule).
    guard: crate::scan_guard::ScanGuard,
    velocity: VelocityCommand,
    pan_rad: f64,
    pan_target_rad: f64,
    /// How fast the head turned over the last step; with the base's turn rate it blurs images.
    pan_rate_rad_s: f64,
    in_contact: bool,
    collisions: u64,
    distance_m: f64,
    rejected_commands: u64,
    queue: Vec<SensorFrame>,
}

impl std::fmt::Debug for Simulator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulator")
            .field("world", &self.world.name)
            .field("time_s", &self.time_s())
            .field("pose", &self.pose)
            .field("collisions", &self.collisions)
            .finish_non_exhaustive()
    }
}

impl Simulator {
    /// A simulator with the robot at the world's start pose, with its first odometry, camera
    /// and laser frames (t = 0) already queued.
    pub fn new(world: World, config: SimConfig) -> Result<Self, SimError> {
        Self::starting(world, config, None)
    }

    /// A simulator that goes on with a saved mission (docs/saved-state.md): the same world with
    /// the robot at `at.pose`, the clock at `at.steps` steps and the distance and collisions
    /// counted on from the saved ones. Odometry starts again at the true pose; its drift and
    /// the noise are drawn afresh from `config.seed`.
    pub fn resumed(mut world: World, config: SimConfig, at: SimResume) -> Result<Self, SimError> {
        let ok = at.pose.is_finite() && at.distance_m.is_finite() && at.distance_m >= 0.0;
        if !ok {
            return Err(SimError::World {
                world: world.name.clone(),
                reason: "the saved pose or distance is not finite".into(),
            });
        }
        world.start = at.pose;
        Self::starting(world, config, Some(at))
    }

    fn starting(world: World, config: SimConfig, at: Option<SimResume>) -> Result<Self, SimError> {
        config.validate()?;
        check_world(&world)?;
        let scene = Scene::new(&world);
        let start = world.start;
        let radius_m = config.robot.radius_m;
        if scene.clearance_m([start.x, start.y], radius_m) < radius_m {
            return Err(SimError::World {
                world: world.name.clone(),
                reason: format!(
                    "start ({:.2}, {:.2}) leaves the robot (radius {radius_m} m) touching a wall or object",
                    start.x, start.y
                ),
            });
        }
        let noise = Normal::new(0.0, config.robot.laser.range_noise_m).map_err(|_| {
            crate::field_check::FieldError::new(
                config::SECTION,
                "robot.laser.range_noise_m",
                "non-negative and finite",
                config.robot.laser.range_noise_m,
            )
        })?;
        let mut detector_rng = ChaCha8Rng::seed_from_u64(config.seed);
        detector_rng.set_stream(DETECTOR_STREAM);
        let mut odom_rng = ChaCha8Rng::seed_from_u64(config.seed);
        odom_rng.set_stream(ODOMETRY_STREAM);
        #[cfg(feature = "vision")]
        let camera = match &config.camera {
            Some(c) => {
                let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
                rng.set_stream(CAMERA_STREAM);
                Some(camera_image::SimCamera::new(
                    c,
                    &config.robot.camera,
                    &world.objects,
                    rng,
                )?)
            }
            None => None,
        };
        #[cfg(not(feature = "vision"))]
        if config.camera.is_some() {
            return Err(SimError::Camera(
                "this build has no OpenCV recogniser (built without the drivers feature `vision`)"
                    .into(),
            ));
        }
        let mut sim = Self {
            #[cfg(feature = "vision")]
            camera,
            rng: ChaCha8Rng::seed_from_u64(config.seed),
            noise,
            detector: Detector::new(&world.objects, detector_rng),
            steps: 0,
            scans: 0,
            detection_frames: 0,
            pose: start,
            pose_in_odom: start,
            odom_rng,
            command: VelocityCommand::STOP,
            guard: Default::default(),
            velocity: VelocityCommand::STOP,
            pan_rad: 0.0,
            pan_target_rad: 0.0_f64.clamp(
                config.robot.camera.pan_min_rad,
                config.robot.camera.pan_max_rad,
            ),
            pan_rate_rad_s: 0.0,
            in_contact: false,
            collisions: 0,
            distance_m: 0.0,
            rejected_commands: 0,
            queue: Vec::new(),
            world,
            config,
            scene,
        };
        sim.pan_rad = sim.pan_target_rad;
        if let Some(at) = at {
            sim.steps = at.steps;
            sim.distance_m = at.distance_m;
            sim.collisions = at.collisions;
            // The frames due from now on, not the ones before the clock's new start.
            let slack_s = sim.time_s() + sim.config.dt_s / 2.0;
            sim.scans = (slack_s / sim.config.laser_period_s).floor() as u64;
            sim.detection_frames = (slack_s / sim.config.detection_period_s).floor() as u64;
        }
        sim.emit_frames();
        Ok(sim)
    }

    /// Advances one `dt_s` and queues that step's frames.
    pub fn step(&mut self) {
        let dt = self.config.dt_s;
        let command = self.guard.limit(self.command);
        let linear = approach(
            self.velocity.linear_m_s,
            command.linear_m_s,
            self.config.max_linear_accel_m_s2 * dt,
        );
        let angular = approach(
            self.velocity.angular_rad_s,
            command.angular_rad_s,
            self.config.max_angular_accel_rad_s2 * dt,
        );
        let next = integrate_arc(self.pose, linear, angular, dt);
        let before = self.pose;
        let radius = self.config.robot.radius_m;
        if self.blocked(self.pose, next) {
            if !self.in_contact {
                self.collisions += 1;
                self.in_contact = true;
            }
            self.velocity = VelocityCommand::STOP;
        } else {
            self.distance_m += (next.x - self.pose.x).hypot(next.y - self.pose.y);
            self.pose = next;
            self.velocity = VelocityCommand {
                linear_m_s: linear,
                angular_rad_s: angular,
            };
            if self.in_contact {
                let release = CONTACT_RELEASE_M.max(2.0 * self.config.robot.max_linear_m_s * dt);
                let clear = self.scene.clearance_m([next.x, next.y], radius + release);
                self.in_contact = clear < radius + release;
            }
        }
        let true_delta = relative_pose(&before, &self.pose);
        let odom_delta = self
            .config
            .odometry
            .distort(&true_delta, &mut self.odom_rng);
        self.pose_in_odom = if self.config.odometry.enabled {
            let p = self.pose_in_odom.compose(&odom_delta);
            Pose2::new(p.x, p.y, crate::wrap_angle(p.theta))
        } else {
            // Bit for bit the true pose, not the same up to rounding.
            self.pose
        };
        let cam = &self.config.robot.camera;
        let pan_before_rad = self.pan_rad;
        self.pan_rad = approach(self.pan_rad, self.pan_target_rad, cam.pan_rate_rad_s * dt);
        self.pan_rate_rad_s = (self.pan_rad - pan_before_rad) / dt;
        self.steps += 1;
        self.emit_frames();
    }

    /// Whether the footprint touches anything on the way from `from` to `to`. Steps are short
    /// (0.02 m at default limits), but a config with a long step is checked along the chord so
    /// the robot cannot jump through a wall.
    fn blocked(&self, from: Pose2, to: Pose2) -> bool {
        let radius = self.config.robot.radius_m;
        let length = (to.x - from.x).hypot(to.y - from.y);
        let samples = (2.0 * length / radius).ceil().clamp(1.0, 10_000.0) as usize;
        (1..=samples).any(|k| {
            let f = k as f64 / samples as f64;
            let p = [from.x + f * (to.x - from.x), from.y + f * (to.y - from.y)];
            self.scene.clearance_m(p, radius) < radius
        })
    }

    fn emit_frames(&mut self) {
        let stamp_s = self.time_s();
        let pose_in_odom = self.pose_in_odom;
        // The camera sits on the head's pan axis, wherever it is mounted.
        let head_in_robot = self.config.robot.camera.head_in_robot;
        let head_in_odom = pose_in_odom.compose(&head_in_robot);
        self.queue.push(SensorFrame::Odometry(Odometry {
            stamp_s,
            pose: pose_in_odom,
            linear_m_s: self.velocity.linear_m_s,
            angular_rad_s: self.velocity.angular_rad_s,
        }));
        self.queue.push(SensorFrame::Camera(CameraState {
            stamp_s,
            pan_rad: self.pan_rad,
            tilt_rad: 0.0,
            pose_in_odom: head_in_odom,
        }));
        // Scan n is due at n * period; the half-step slack absorbs rounding in the times.
        let due_s = self.scans as f64 * self.config.laser_period_s;
        if stamp_s + self.config.dt_s / 2.0 >= due_s {
            let scan = laser::scan(
                &self.scene,
                &self.config.robot.laser,
                self.pose,
                pose_in_odom,
                stamp_s,
                &self.noise,
                &mut self.rng,
            );
            self.guard.observe(&scan);
            self.queue.push(SensorFrame::Laser(scan));
            self.scans += 1;
        }
        // Detection frame n is due at n * period, as for scans; empty frames are sent too.
        let due_s = self.detection_frames as f64 * self.config.detection_period_s;
        if self.config.detector.enabled && stamp_s + self.config.dt_s / 2.0 >= due_s {
            let shot = Shot {
                pose: self.pose.compose(&head_in_robot),
                pan_rad: self.pan_rad,
                camera_rate_rad_s: self.velocity.angular_rad_s + self.pan_rate_rad_s,
                linear_m_s: self.velocity.linear_m_s,
            };
            if let Some(detections) = self.detect(shot) {
                self.queue.push(SensorFrame::Detections(Detections {
                    stamp_s,
                    pose_in_odom: head_in_odom,
                    pan_rad: self.pan_rad,
                    detections,
                }));
            }
            self.detection_frames += 1;
        }
    }

    /// The detections of one image: from the synthetic camera and the recogniser when there
    /// is one (`None` when it skipped the frame: no frame goes out), else from the model.
    fn detect(&mut self, shot: Shot) -> Option<Vec<crate::detection::Detection>> {
        #[cfg(feature = "vision")]
        if let Some(camera) = &mut self.camera {
            let before = camera.skipped_frames();
            let found = camera.detect(&self.scene, shot);
            if camera.skipped_frames() > before {
                tracing::warn!(
                    skipped = camera.skipped_frames(),
                    stamp_s = self.time_s(),
                    "synthetic camera: frame skipped"
                );
            }
            return found;
        }
        Some(self.detector.detect(
            &self.config.detector,
            &self.config.robot.camera,
            &self.scene,
            &self.world.objects,
            shot,
        ))
    }

    /// Camera frames the recogniser could not use (always 0 with the error model).
    pub fn camera_skipped_frames(&self) -> u64 {
        #[cfg(feature = "vision")]
        if let Some(camera) = &self.camera {
            return camera.skipped_frames();
        }
        0
    }

    /// The image the synthetic camera would take now (for tests and tools); `None` without
    /// a synthetic camera.
    #[cfg(feature = "vision")]
    pub fn camera_frame(
        &mut self,
    ) -> Option<Result<crate::vision::opencv::core::Mat, crate::vision::VisionError>> {
        let shot = Shot {
            pose: self.pose.compose(&self.config.robot.camera.head_in_robot),
            pan_rad: self.pan_rad,
            camera_rate_rad_s: self.velocity.angular_rad_s + self.pan_rate_rad_s,
            linear_m_s: self.velocity.linear_m_s,
        };
        let camera = self.camera.as_mut()?;
        Some(camera.frame(&self.scene, shot))
    }

    pub fn time_s(&self) -> f64 {
        self.steps as f64 * self.config.dt_s
    }

    /// Steps taken since the mission's start (a continued mission counts on).
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Where the robot really is: for metrics and tests only, never for the engine.
    pub fn true_pose(&self) -> Pose2 {
        self.pose
    }

    /// The drifting pose odometry reports now.
    pub fn pose_in_odom(&self) -> Pose2 {
        self.pose_in_odom
    }

    /// Contact events so far, counted on entering contact.
    pub fn collisions(&self) -> u64 {
        self.collisions
    }

    /// Whether the robot is in a contact episode now.
    pub fn in_contact(&self) -> bool {
        self.in_contact
    }

    pub fn distance_travelled_m(&self) -> f64 {
        self.distance_m
    }

    /// Commands with NaN (or, for a velocity, infinite) values, which were turned into a stop
    /// (velocity) or ignored (pan).
    pub fn rejected_commands(&self) -> u64 {
        self.rejected_commands
    }

    /// The base's actual velocity (after acceleration limits and collisions).
    pub fn velocity(&self) -> VelocityCommand {
        self.velocity
    }

    pub fn world(&self) -> &World {
        &self.world
    }

    pub fn config(&self) -> &SimConfig {
        &self.config
    }

    pub fn pan_rad(&self) -> f64 {
        self.pan_rad
    }
}

/// The world's fields are public, so a caller may have edited a loaded world; never let
/// non-finite or negative geometry into the scene.
fn check_world(world: &World) -> Result<(), SimError> {
    let bad = |reason: String| SimError::World {
        world: world.name.clone(),
        reason,
    };
    if !world.start.is_finite() {
        return Err(bad("start pose is not finite".into()));
    }
    if world
        .walls
        .iter()
        .flatten()
        .flatten()
        .any(|v| !v.is_finite())
    {
        return Err(bad("a wall coordinate is not finite".into()));
    }
    if !(world.wall_thickness_m.is_finite() && world.wall_thickness_m >= 0.0) {
        return Err(bad(format!(
            "wall thickness {} m is not finite and non-negative",
            world.wall_thickness_m
        )));
    }
    for o in &world.objects {
        if !(o.x.is_finite() && o.y.is_finite() && o.radius.is_finite() && o.radius > 0.0) {
            return Err(bad(format!(
                "object {} has a bad position or radius",
                o.label
            )));
        }
    }
    Ok(())
}
