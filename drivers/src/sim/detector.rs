//! The simulated object detector: an error model of the paper's recogniser (salient regions,
//! bag of visual words, range from the SIFT scale ratio against a reference image), driven by
//! the true scene.
//!
//! Per image (see `docs/worlds.md`, "Object detector", for the formulas):
//! 1. Candidates: world objects whose centre is inside the horizontal field of view, between
//!    `perception_min_m` and `perception_max_m` from the camera, and whose centre ray meets
//!    their own disc before any wall or other object.
//! 2. Motion blur from the camera's angular rate (base turn + head pan) and the base's speed.
//! 3. Each candidate is recognised with a probability below 1 that falls with distance and
//!    blur; its range error follows from a pixel error on its apparent width, its bearing
//!    error is about a degree, both larger when blurred; its label is sometimes confused.
//! 4. Now and then a false detection of a random known label.
//!
//! Every number is a field of [`DetectorModel`] with a documented default.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use super::config::{require, SimError};
use super::scene::Scene;
use crate::detection::Detection;
use crate::spec::CameraSpec;
use crate::types::{wrap_angle, Pose2};
use crate::world::WorldObject;

/// Settings of the simulated object detector (`SimConfig::detector`). Every field has a
/// documented default ([`DetectorModel::default`]); probabilities and losses are in [0, 1].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DetectorModel {
    /// Whether the simulator emits detection frames at all. Default true.
    pub enabled: bool,
    /// Image width, for the focal length f = width / 2 / tan(hfov / 2). Default 640 px
    /// (f ≈ 686 px with the default 50° field of view).
    pub image_width_px: u32,
    /// Probability of recognising a near object in a sharp image. Default 0.9: bag-of-words
    /// recognisers miss some views (specular highlights, unusual angles) even at rest.
    pub p_detect_still: f64,
    /// Fraction of that probability lost at `perception_max_m`; the loss grows with the square
    /// of the position in the perception band, as the object's pixel area (and so its feature
    /// count) shrinks. Default 0.3 (p = 0.63 at the far edge when still).
    pub far_detect_loss: f64,
    /// Camera angular rate (base turn + head pan) that alone blurs the image fully. Default
    /// 2.0 rad/s: with a ~1/30 s exposure and f ≈ 686 px that smears ~45 px, enough to wipe
    /// out SIFT features; the base's 1 rad/s maximum or the head's 60°/s sweep give half that.
    pub blur_full_rad_s: f64,
    /// Linear speed of the base that alone blurs the image fully (image flow plus the shaking
    /// of a driving base). Default 1.0 m/s, so the 0.4 m/s maximum gives blur 0.4.
    pub blur_full_m_s: f64,
    /// Fraction of the detection probability lost in a fully blurred image. Default 0.6.
    pub blur_detect_loss: f64,
    /// How much blur inflates the pixel and bearing errors: σ × (1 + gain × blur).
    /// Default 1.0 (errors double at full blur).
    pub blur_noise_gain: f64,
    /// Error of the object's measured width in the image, one standard deviation, in a sharp
    /// image. Default 3 px (the spread of SIFT scale ratios over a few matched keypoints);
    /// the relative range error is this over the apparent width, ~1 % at 1 m and ~3 % at 3 m
    /// for a 0.2 m radius object.
    pub pixel_sigma_px: f64,
    /// Bearing error, one standard deviation, in a sharp image. Default 1° (0.01745 rad):
    /// the centre of a segmented salient region is off by ~10 px.
    pub bearing_sigma_rad: f64,
    /// Probability that a recognised object is given another label of the world's objects.
    /// Default 0.03.
    pub p_confusion: f64,
    /// Probability of one false detection in a sharp image. Default 0.01.
    pub p_false_per_image: f64,
    /// How much blur raises that probability: p × (1 + gain × blur), at most 1. Default 2.0
    /// (0.03 per fully blurred image: smeared regions look like anything).
    pub blur_false_gain: f64,
    /// Confidence of a true detection of a near object in a sharp image. Default 0.9.
    pub confidence_still: f64,
    /// Confidence lost at `perception_max_m` (linear over the perception band). Default 0.15.
    pub confidence_far_loss: f64,
    /// Confidence lost in a fully blurred image. Default 0.15.
    pub confidence_blur_loss: f64,
    /// Uniform jitter added to a true detection's confidence, ± this. Default 0.05, so true
    /// detections score 0.55-0.95.
    pub confidence_jitter: f64,
    /// False detections score uniformly in [min, max]. Defaults 0.3 and 0.7: lower than most
    /// true ones, but overlapping, so confidence alone cannot sort them.
    pub confidence_false_min: f64,
    pub confidence_false_max: f64,
}

impl Default for DetectorModel {
    fn default() -> Self {
        Self {
            enabled: true,
            image_width_px: 640,
            p_detect_still: 0.9,
            far_detect_loss: 0.3,
            blur_full_rad_s: 2.0,
            blur_full_m_s: 1.0,
            blur_detect_loss: 0.6,
            blur_noise_gain: 1.0,
            pixel_sigma_px: 3.0,
            bearing_sigma_rad: 1.0_f64.to_radians(),
            p_confusion: 0.03,
            p_false_per_image: 0.01,
            blur_false_gain: 2.0,
            confidence_still: 0.9,
            confidence_far_loss: 0.15,
            confidence_blur_loss: 0.15,
            confidence_jitter: 0.05,
            confidence_false_min: 0.3,
            confidence_false_max: 0.7,
        }
    }
}

/// A range estimate below this fraction of the truth is clamped: a scale ratio is positive,
/// and only an absurdly large configured pixel error could reach it.
const MIN_RANGE_FRACTION: f64 = 0.1;

impl DetectorModel {
    /// Checks every field; errors name the field as `detector.<name>`.
    pub(super) fn validate(&self) -> Result<(), SimError> {
        let unit = "in [0, 1]";
        let positive = "positive and finite";
        require(
            "detector.image_width_px",
            f64::from(self.image_width_px),
            positive,
            self.image_width_px > 0,
        )?;
        for (field, v) in [
            ("detector.p_detect_still", self.p_detect_still),
            ("detector.far_detect_loss", self.far_detect_loss),
            ("detector.blur_detect_loss", self.blur_detect_loss),
            ("detector.p_confusion", self.p_confusion),
            ("detector.p_false_per_image", self.p_false_per_image),
            ("detector.confidence_still", self.confidence_still),
            ("detector.confidence_far_loss", self.confidence_far_loss),
            ("detector.confidence_blur_loss", self.confidence_blur_loss),
            ("detector.confidence_false_min", self.confidence_false_min),
            ("detector.confidence_false_max", self.confidence_false_max),
        ] {
            require(field, v, unit, (0.0..=1.0).contains(&v))?;
        }
        // Sigmas must be positive: `Detection::is_valid` refuses a zero sigma.
        for (field, v) in [
            ("detector.blur_full_rad_s", self.blur_full_rad_s),
            ("detector.blur_full_m_s", self.blur_full_m_s),
            ("detector.pixel_sigma_px", self.pixel_sigma_px),
            ("detector.bearing_sigma_rad", self.bearing_sigma_rad),
        ] {
            require(field, v, positive, v > 0.0)?;
        }
        for (field, v) in [
            ("detector.blur_noise_gain", self.blur_noise_gain),
            ("detector.blur_false_gain", self.blur_false_gain),
        ] {
            require(field, v, "non-negative and finite", v >= 0.0)?;
        }
        require(
            "detector.confidence_jitter",
            self.confidence_jitter,
            "in [0, 0.5]",
            (0.0..=0.5).contains(&self.confidence_jitter),
        )?;
        require(
            "detector.confidence_false_max",
            self.confidence_false_max,
            "at least confidence_false_min",
            self.confidence_false_max >= self.confidence_false_min,
        )?;
        Ok(())
    }

    /// Blur factor in [0, 1] of an image taken while the camera turns at `camera_rate_rad_s`
    /// (base turn rate + head pan rate) and the base moves at `linear_m_s`.
    pub fn blur(&self, camera_rate_rad_s: f64, linear_m_s: f64) -> f64 {
        (camera_rate_rad_s.abs() / self.blur_full_rad_s + linear_m_s.abs() / self.blur_full_m_s)
            .min(1.0)
    }

    /// Focal length in pixels of a camera with this horizontal field of view.
    pub fn focal_length_px(&self, hfov_rad: f64) -> f64 {
        f64::from(self.image_width_px) / 2.0 / (hfov_rad / 2.0).tan()
    }

    /// Where `distance_m` lies in the perception band: 0 at the near edge, 1 at the far edge.
    fn band_position(camera: &CameraSpec, distance_m: f64) -> f64 {
        let width = camera.perception_max_m - camera.perception_min_m;
        if width > 0.0 {
            ((distance_m - camera.perception_min_m) / width).clamp(0.0, 1.0)
        } else {
            0.0
        }
    }

    /// Probability of recognising a visible object at `distance_m` in an image with `blur`.
    pub fn detect_probability(&self, camera: &CameraSpec, distance_m: f64, blur: f64) -> f64 {
        let u = Self::band_position(camera, distance_m);
        self.p_detect_still
            * (1.0 - self.far_detect_loss * u * u)
            * (1.0 - self.blur_detect_loss * blur)
    }

    /// Range error (one standard deviation) of an object of `radius_m` at `distance_m`: the
    /// pixel error over the apparent width f · 2r / d, times the distance.
    pub fn range_sigma_m(
        &self,
        camera: &CameraSpec,
        distance_m: f64,
        radius_m: f64,
        blur: f64,
    ) -> f64 {
        let width_px = self.focal_length_px(camera.hfov_rad) * 2.0 * radius_m / distance_m;
        let pixel_sigma_px = self.pixel_sigma_px * (1.0 + self.blur_noise_gain * blur);
        distance_m * pixel_sigma_px / width_px
    }

    /// Bearing error (one standard deviation) in an image with `blur`.
    pub fn bearing_sigma_for(&self, blur: f64) -> f64 {
        self.bearing_sigma_rad * (1.0 + self.blur_noise_gain * blur)
    }

    /// Probability of a false detection in an image with `blur`.
    pub fn false_probability(&self, blur: f64) -> f64 {
        (self.p_false_per_image * (1.0 + self.blur_false_gain * blur)).min(1.0)
    }
}

/// The camera when an image is taken (true geometry, which the detector sees and the engine
/// does not).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Shot {
    /// True robot pose; the camera sits at its centre.
    pub pose: Pose2,
    pub pan_rad: f64,
    /// Base turn rate plus head pan rate over the last step.
    pub camera_rate_rad_s: f64,
    pub linear_m_s: f64,
}

/// What a detection is of: a real object, or what a false detection pretends to be.
struct Target {
    /// The label reported (already confused, where it was).
    label: String,
    /// True distance and bearing (camera frame) of the centre.
    distance_m: f64,
    bearing_rad: f64,
    radius_m: f64,
    real: bool,
}

/// The detector's state: its own random stream and what it knows of the world's labels.
pub(crate) struct Detector {
    rng: ChaCha8Rng,
    /// The world's distinct labels, sorted, for confusions and false detections.
    labels: Vec<String>,
    /// Mean object radius: the size a false detection pretends to have, for its sigmas.
    nominal_radius_m: f64,
}

impl std::fmt::Debug for Detector {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Detector")
            .field("labels", &self.labels)
            .field("nominal_radius_m", &self.nominal_radius_m)
            .finish_non_exhaustive()
    }
}

/// A uniform draw in [0, 1).
fn unit(rng: &mut ChaCha8Rng) -> f64 {
    rng.random::<f64>()
}

fn gaussian(rng: &mut ChaCha8Rng, sigma: f64) -> f64 {
    sigma * rng.sample::<f64, _>(StandardNormal)
}

impl Detector {
    /// `rng` must be a stream of its own, so detections never shift the laser noise.
    pub fn new(objects: &[WorldObject], rng: ChaCha8Rng) -> Self {
        let mut labels: Vec<String> = objects.iter().map(|o| o.label.clone()).collect();
        labels.sort();
        labels.dedup();
        let nominal_radius_m = if objects.is_empty() {
            // Only used for false detections, which need a label, so never with no objects.
            0.2
        } else {
            objects.iter().map(|o| o.radius).sum::<f64>() / objects.len() as f64
        };
        Self {
            rng,
            labels,
            nominal_radius_m,
        }
    }

    /// What the detector reports for one image, sorted by bearing (image columns, right to
    /// left), so a false detection's place in the list gives it away no more than its score.
    pub fn detect(
        &mut self,
        model: &DetectorModel,
        camera: &CameraSpec,
        scene: &Scene,
        objects: &[WorldObject],
        shot: Shot,
    ) -> Vec<Detection> {
        let blur = model.blur(shot.camera_rate_rad_s, shot.linear_m_s);
        let axis_rad = shot.pose.theta + shot.pan_rad;
        let origin = [shot.pose.x, shot.pose.y];
        let mut out = Vec::new();
        for (i, object) in objects.iter().enumerate() {
            let Some((distance_m, bearing_rad)) = visible(scene, camera, origin, axis_rad, i)
            else {
                continue;
            };
            if unit(&mut self.rng) >= model.detect_probability(camera, distance_m, blur) {
                continue;
            }
            let target = Target {
                label: self.maybe_confused(model, &object.label),
                distance_m,
                bearing_rad,
                radius_m: object.radius,
                real: true,
            };
            out.push(self.measure(model, camera, target, blur));
        }
        if !self.labels.is_empty() && unit(&mut self.rng) < model.false_probability(blur) {
            let k = self.rng.random_range(0..self.labels.len());
            let label = self.labels.get(k).cloned().unwrap_or_default();
            let half_fov = camera.hfov_rad / 2.0;
            let bearing_rad = self.rng.random_range(-half_fov..=half_fov);
            let distance_m = self
                .rng
                .random_range(camera.perception_min_m..=camera.perception_max_m);
            // A false detection is measured like a real object of the nominal size at its
            // (imagined) place, so its sigmas look as plausible as a real one's.
            let target = Target {
                label,
                distance_m,
                bearing_rad,
                radius_m: self.nominal_radius_m,
                real: false,
            };
            out.push(self.measure(model, camera, target, blur));
        }
        out.sort_by(|a, b| a.bearing_rad.total_cmp(&b.bearing_rad));
        out
    }

    /// `label`, or with probability `p_confusion` another of the world's labels (uniformly).
    fn maybe_confused(&mut self, model: &DetectorModel, label: &str) -> String {
        if unit(&mut self.rng) >= model.p_confusion || self.labels.len() < 2 {
            return label.to_owned();
        }
        let own = self.labels.iter().position(|l| l == label);
        let mut k = self.rng.random_range(0..self.labels.len() - 1);
        if own.is_some_and(|own| k >= own) {
            k += 1;
        }
        self.labels
            .get(k)
            .cloned()
            .unwrap_or_else(|| label.to_owned())
    }

    /// A detection of `target` with the model's errors in an image with `blur`.
    fn measure(
        &mut self,
        model: &DetectorModel,
        camera: &CameraSpec,
        target: Target,
        blur: f64,
    ) -> Detection {
        let Target {
            label,
            distance_m,
            bearing_rad,
            radius_m,
            real,
        } = target;
        let bearing_sigma_rad = model.bearing_sigma_for(blur);
        let range_sigma_m = model.range_sigma_m(camera, distance_m, radius_m, blur);
        let bearing = wrap_angle(bearing_rad + gaussian(&mut self.rng, bearing_sigma_rad));
        let relative_sigma = range_sigma_m / distance_m;
        let range_m = (distance_m * (1.0 + gaussian(&mut self.rng, relative_sigma)))
            .max(MIN_RANGE_FRACTION * distance_m);
        let confidence = if real {
            let u = DetectorModel::band_position(camera, distance_m);
            let jitter = model.confidence_jitter * (2.0 * unit(&mut self.rng) - 1.0);
            model.confidence_still
                - model.confidence_far_loss * u
                - model.confidence_blur_loss * blur
                + jitter
        } else {
            model.confidence_false_min
                + (model.confidence_false_max - model.confidence_false_min) * unit(&mut self.rng)
        };
        Detection {
            label,
            bearing_rad: bearing,
            range_m,
            bearing_sigma_rad,
            range_sigma_m,
            confidence: confidence.clamp(0.0, 1.0),
            image: None,
        }
    }
}

/// Distance and bearing (from the optical axis) of object `index`'s centre, if the camera at
/// `origin` looking along `axis_rad` can see it: centre inside the field of view and the
/// perception band, and the ray to the centre meets the object's own disc before any wall or
/// other object.
fn visible(
    scene: &Scene,
    camera: &CameraSpec,
    origin: [f64; 2],
    axis_rad: f64,
    index: usize,
) -> Option<(f64, f64)> {
    let disc = scene.discs().get(index)?;
    let (dx, dy) = (disc.center[0] - origin[0], disc.center[1] - origin[1]);
    let distance_m = dx.hypot(dy);
    if !(camera.perception_min_m..=camera.perception_max_m).contains(&distance_m)
        || distance_m <= 0.0
    {
        return None;
    }
    let bearing_rad = wrap_angle(dy.atan2(dx) - axis_rad);
    if bearing_rad.abs() > camera.hfov_rad / 2.0 {
        return None;
    }
    let dir = [dx / distance_m, dy / distance_m];
    // Where the ray enters this object's disc (0 if the camera is inside it).
    let entry_m = (distance_m - disc.radius_m).max(0.0);
    let others: Vec<usize> = scene
        .discs()
        .iter()
        .enumerate()
        .filter(|&(j, d)| {
            j != index
                && (d.center[0] - origin[0]).hypot(d.center[1] - origin[1]) - d.radius_m <= entry_m
        })
        .map(|(j, _)| j)
        .collect();
    scene
        .cast_ray(origin, dir, entry_m, &others)
        .is_none()
        .then_some((distance_m, bearing_rad))
}
