//! The recogniser (paper, section 3): salient regions, SIFT, bag-of-words ranking of the
//! labels, geometric verification of the best candidates, then bearing and range.
//!
//! Range model: a reference picture is a flat picture `width_m` wide, parallel to the image
//! plane; the fitted scale s (frame pixels per reference pixel) gives its depth
//! z = f · width_m / (s · reference width px), and the distance to its centre is
//! z / cos(bearing).

use opencv::core::{Mat, Rect, Size};
use opencv::imgproc;
use opencv::prelude::*;

use super::error::VisionError;
use super::features::{Features, SiftExtractor};
use super::intrinsics::Intrinsics;
use super::library::ObjectLibrary;
use super::saliency::SaliencyProposer;
use super::verify::{Fit, Verifier};
use super::vocabulary::{similarity, Vocabulary};
use crate::detection::{Detection, Detections, ImageCrop};
use crate::types::Pose2;

/// Labels verified per region, best bag-of-words score first.
const CANDIDATES: usize = 3;
/// Inliers a fit needs to count as a detection. With the ratio test, random matches rarely
/// agree on one similarity; a dozen that do are an object (frames without objects stay
/// empty in well over 99 % of cases, see the tests).
pub const MIN_INLIERS: usize = 12;
/// A fit with this many inliers, making up this fraction of the matches, ends the search
/// for a region's object (the labels ranked below it are not verified).
const STRONG_INLIERS: usize = 40;
const STRONG_FRACTION: f64 = 0.6;
/// The fraction of ratio-tested matches that must be inliers.
const MIN_INLIER_FRACTION: f64 = 0.3;
/// Objects stand upright: a fit turned by more than this is a coincidence.
const MAX_ROTATION_RAD: f64 = 0.35;
/// Objects looked for in one salient region.
const MAX_OBJECTS_PER_REGION: usize = 3;
/// Regions are shrunk to at most this many pixels on their longer side before SIFT.
const MAX_SIFT_SIDE_PX: f64 = 320.0;
/// Most SIFT features per region.
const MAX_REGION_FEATURES: usize = 1000;
/// Vocabulary size and k-means settings.
const WORDS: usize = 128;
const KMEANS_ITERATIONS: usize = 8;
const KMEANS_SAMPLES: usize = 4000;
const KMEANS_SEED: u64 = 7;
/// The bag of words of a label also counts its pictures at these scales: far away an object
/// shows its coarse structure only, whose words a full-size picture has few of.
const DOCUMENT_SCALES: [f64; 2] = [0.5, 0.3];
/// Crops are scaled down to this many pixels on their longer side.
const CROP_MAX_PX: i32 = 64;
/// Floors of the reported errors: sub-pixel fits still carry model errors (lens, pose).
const MIN_BEARING_SIGMA_RAD: f64 = 0.005;
const MIN_RELATIVE_RANGE_SIGMA: f64 = 0.02;

/// Frames seen and skipped (bad input), for the logs and the mission's result.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RecogniserStats {
    pub frames: u64,
    pub skipped_frames: u64,
    pub detections: u64,
}

/// A detection with what the pipeline saw, for tests and tools.
#[derive(Debug, Clone)]
pub struct Recognition {
    pub detection: Detection,
    /// Where the reference centre lands in the frame, pixels.
    pub centre_px: (f64, f64),
    /// The object's box in the frame (clipped to it).
    pub box_px: Rect,
    pub fit: Fit,
}

pub struct Recogniser {
    library: ObjectLibrary,
    intrinsics: Intrinsics,
    vocabulary: Vocabulary,
    /// tf-idf histogram of each library object, in library order.
    label_histograms: Vec<Vec<f32>>,
    sift: SiftExtractor,
    saliency: SaliencyProposer,
    verifier: Verifier,
    stats: RecogniserStats,
}

impl std::fmt::Debug for Recogniser {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recogniser")
            .field("labels", &self.library.objects().len())
            .field("intrinsics", &self.intrinsics)
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}

fn descriptors(features: &Features) -> Result<Vec<&[f32]>, VisionError> {
    (0..features.len())
        .map(|i| features.descriptor(i))
        .collect()
}

impl Recogniser {
    /// Builds the vocabulary and the label histograms once, from the library's features.
    pub fn new(library: ObjectLibrary, intrinsics: Intrinsics) -> Result<Self, VisionError> {
        let mut sift = SiftExtractor::new()?;
        let mut scaled: Vec<Vec<Features>> = Vec::new();
        for object in library.objects() {
            let mut per_object = Vec::new();
            for r in &object.references {
                for f in DOCUMENT_SCALES {
                    let mut small = Mat::default();
                    imgproc::resize(
                        &r.image,
                        &mut small,
                        Size::default(),
                        f,
                        f,
                        imgproc::INTER_AREA,
                    )?;
                    let mut grey = Mat::default();
                    imgproc::cvt_color_def(&small, &mut grey, imgproc::COLOR_BGR2GRAY)?;
                    per_object.push(sift.extract(&grey, MAX_REGION_FEATURES)?);
                }
            }
            scaled.push(per_object);
        }
        let mut documents: Vec<Vec<&[f32]>> = Vec::new();
        for (object, extra) in library.objects().iter().zip(&scaled) {
            let mut doc = Vec::new();
            for r in &object.references {
                doc.extend(descriptors(&r.features)?);
            }
            for f in extra {
                doc.extend(descriptors(f)?);
            }
            documents.push(doc);
        }
        let all: Vec<&[f32]> = documents.iter().flatten().copied().collect();
        let step = all.len().div_ceil(KMEANS_SAMPLES).max(1);
        let samples: Vec<&[f32]> = all.iter().step_by(step).copied().collect();
        let vocabulary =
            Vocabulary::train(&samples, &documents, WORDS, KMEANS_ITERATIONS, KMEANS_SEED);
        let label_histograms = documents
            .iter()
            .map(|d| vocabulary.histogram(d.iter().copied()))
            .collect();
        drop(documents);
        Ok(Self {
            library,
            intrinsics,
            vocabulary,
            label_histograms,
            sift,
            saliency: SaliencyProposer::new()?,
            verifier: Verifier::new()?,
            stats: RecogniserStats::default(),
        })
    }

    pub fn library(&self) -> &ObjectLibrary {
        &self.library
    }

    pub fn intrinsics(&self) -> &Intrinsics {
        &self.intrinsics
    }

    pub fn stats(&self) -> RecogniserStats {
        self.stats
    }

    /// Counts a frame that could not be used (a camera error, say) as skipped.
    pub fn count_skipped(&mut self) {
        self.stats.frames += 1;
        self.stats.skipped_frames += 1;
    }

    /// A [`Detections`] frame for an image taken at `stamp_s` from `pose_in_odom` with the head
    /// at `pan_rad`; the bearings are in the camera frame, as the engine expects.
    pub fn detect_frame(
        &mut self,
        frame: &Mat,
        stamp_s: f64,
        pose_in_odom: Pose2,
        pan_rad: f64,
    ) -> Result<Detections, VisionError> {
        let detections = self
            .recognise(frame)?
            .into_iter()
            .map(|r| r.detection)
            .collect();
        Ok(Detections {
            stamp_s,
            pose_in_odom,
            pan_rad,
            detections,
        })
    }

    /// Every library object verified in `frame` (8-bit BGR or grey, the intrinsics' size).
    /// A frame that is empty or of the wrong size or type is an error and counted as skipped.
    pub fn recognise(&mut self, frame: &Mat) -> Result<Vec<Recognition>, VisionError> {
        self.stats.frames += 1;
        let grey = match self.checked_grey(frame) {
            Ok(g) => g,
            Err(e) => {
                self.stats.skipped_frames += 1;
                return Err(e);
            }
        };
        let mut found: Vec<Recognition> = Vec::new();
        for region in self.saliency.propose(&grey)? {
            // SIFT's cost grows with the area (it doubles the image first): a large region is
            // shrunk, and its objects, being large, keep plenty of features.
            let longer = f64::from(region.width.max(region.height));
            let shrink = (MAX_SIFT_SIDE_PX / longer).min(1.0);
            let roi = Mat::roi(&grey, region)?;
            let mut crop = Mat::default();
            if shrink < 1.0 {
                imgproc::resize(
                    &roi,
                    &mut crop,
                    Size::default(),
                    shrink,
                    shrink,
                    imgproc::INTER_AREA,
                )?;
            } else {
                crop = roi.try_clone()?;
            }
            let mut features = self.sift.extract(&crop, MAX_REGION_FEATURES)?;
            if features.len() < MIN_INLIERS {
                continue;
            }
            let back = (1.0 / shrink) as f32;
            for p in &mut features.points_px {
                p.x = p.x * back + region.x as f32;
                p.y = p.y * back + region.y as f32;
            }
            for recognition in self.recognise_region(frame, &features)? {
                merge(&mut found, recognition);
            }
        }
        found.sort_by(|a, b| a.detection.bearing_rad.total_cmp(&b.detection.bearing_rad));
        self.stats.detections += found.len() as u64;
        Ok(found)
    }

    fn checked_grey(&self, frame: &Mat) -> Result<Mat, VisionError> {
        let (w, h) = (self.intrinsics.width_px, self.intrinsics.height_px);
        if frame.empty() {
            return Err(VisionError::BadFrame("empty image".into()));
        }
        if u32::try_from(frame.cols()) != Ok(w) || u32::try_from(frame.rows()) != Ok(h) {
            return Err(VisionError::BadFrame(format!(
                "{} x {} pixels, the camera's intrinsics are for {w} x {h}",
                frame.cols(),
                frame.rows()
            )));
        }
        let mut grey = Mat::default();
        match frame.typ() {
            opencv::core::CV_8UC3 => {
                imgproc::cvt_color_def(frame, &mut grey, imgproc::COLOR_BGR2GRAY)?
            }
            opencv::core::CV_8UC1 => grey = frame.try_clone()?,
            t => {
                return Err(VisionError::BadFrame(format!(
                    "pixel type {t}, expected 8-bit BGR or grey"
                )))
            }
        }
        Ok(grey)
    }

    /// The objects in one region: rank the labels by bag-of-words similarity, verify the
    /// best few, keep the fit with most inliers, drop the features inside that object and
    /// look again (a region may hold several objects, one partly hiding another).
    fn recognise_region(
        &self,
        frame: &Mat,
        features: &Features,
    ) -> Result<Vec<Recognition>, VisionError> {
        let mut remaining = features.clone();
        let mut out = Vec::new();
        for _ in 0..MAX_OBJECTS_PER_REGION {
            if remaining.len() < MIN_INLIERS {
                break;
            }
            let Some(found) = self.best_candidate(frame, &remaining)? else {
                break;
            };
            remaining = remaining.outside(found.box_px)?;
            out.push(found);
        }
        Ok(out)
    }

    /// The verified candidate with most inliers among the `CANDIDATES` best-ranked labels.
    fn best_candidate(
        &self,
        frame: &Mat,
        features: &Features,
    ) -> Result<Option<Recognition>, VisionError> {
        let histogram = self.vocabulary.histogram(descriptors(features)?);
        let mut ranked: Vec<(usize, f32)> = self
            .label_histograms
            .iter()
            .map(|h| similarity(&histogram, h))
            .enumerate()
            .collect();
        ranked.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        let mut best: Option<(Fit, usize, usize, f32)> = None;
        for &(index, score) in ranked.iter().take(CANDIDATES) {
            let Some(object) = self.library.objects().get(index) else {
                continue;
            };
            for (k, reference) in object.references.iter().enumerate() {
                let Some(fit) = self
                    .verifier
                    .fit(features, &reference.features, MIN_INLIERS)?
                else {
                    continue;
                };
                let plausible = fit.rotation_rad.abs() <= MAX_ROTATION_RAD
                    && (fit.inliers as f64) >= MIN_INLIER_FRACTION * fit.matches as f64
                    && fit.scale.is_finite()
                    && fit.scale > 1e-3;
                if plausible && best.is_none_or(|(b, ..)| fit.inliers > b.inliers) {
                    best = Some((fit, index, k, score));
                }
            }
            // A fit this strong is not beaten by a lower-ranked label: skip their matching.
            if best.is_some_and(|(b, ..)| {
                b.inliers >= STRONG_INLIERS
                    && b.inliers as f64 >= STRONG_FRACTION * b.matches as f64
            }) {
                break;
            }
        }
        let Some((fit, index, k, score)) = best else {
            return Ok(None);
        };
        let Some(object) = self.library.objects().get(index) else {
            return Ok(None);
        };
        let Some(reference) = object.references.get(k) else {
            return Ok(None);
        };
        self.measure(
            frame,
            &object.label,
            object.width_m,
            reference.image.size()?,
            fit,
            score,
        )
        .map(Some)
    }

    fn measure(
        &self,
        frame: &Mat,
        label: &str,
        width_m: f64,
        reference_px: Size,
        fit: Fit,
        score: f32,
    ) -> Result<Recognition, VisionError> {
        let intr = &self.intrinsics;
        let (w, h) = (
            f64::from(reference_px.width),
            f64::from(reference_px.height),
        );
        let centre_px = fit.apply(w / 2.0, h / 2.0);
        let width_px = fit.scale * w;
        let bearing_rad = intr.bearing_rad(centre_px.0);
        let depth_m = intr.focal_px * width_m / width_px;
        let range_m = depth_m / bearing_rad.cos();
        // Centre error ~ residual / sqrt(n); scale error ~ residual / (sqrt(n) · spread).
        let n = (fit.inliers as f64).sqrt();
        let centre_sigma_px = 1.0 + 2.0 * fit.rms_px / n;
        let bearing_sigma_rad = (centre_sigma_px / intr.focal_px).max(MIN_BEARING_SIGMA_RAD);
        let relative =
            (2.0 * fit.rms_px / (n * fit.spread_px.max(1.0))).max(MIN_RELATIVE_RANGE_SIGMA);
        let confidence = (fit.inliers as f64 / (fit.inliers as f64 + 15.0))
            * (0.7 + 0.3 * f64::from(score).clamp(0.0, 1.0));
        let corners = [(0.0, 0.0), (w, 0.0), (0.0, h), (w, h)].map(|(x, y)| fit.apply(x, y));
        let (x0, x1) = corners
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), c| (a.min(c.0), b.max(c.0)));
        let (y0, y1) = corners
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), c| (a.min(c.1), b.max(c.1)));
        let frame_rect = Rect::new(0, 0, frame.cols(), frame.rows());
        let box_px = Rect::new(
            x0 as i32,
            y0 as i32,
            (x1 - x0).ceil() as i32,
            (y1 - y0).ceil() as i32,
        ) & frame_rect;
        let image = crop(frame, box_px)?;
        Ok(Recognition {
            detection: Detection {
                label: label.to_owned(),
                bearing_rad,
                range_m,
                bearing_sigma_rad,
                range_sigma_m: range_m * relative,
                confidence: confidence.clamp(0.0, 1.0),
                image,
            },
            centre_px,
            box_px,
            fit,
        })
    }
}

/// Keeps one recognition per object: a second one of the same label centred within half the
/// object's width of the first is the same object seen from another region.
fn merge(found: &mut Vec<Recognition>, new: Recognition) {
    let same = found.iter().position(|r| {
        let half = f64::from(r.box_px.width.max(new.box_px.width)) / 2.0;
        r.detection.label == new.detection.label
            && (r.centre_px.0 - new.centre_px.0).hypot(r.centre_px.1 - new.centre_px.1) < half
    });
    match same {
        Some(i) if found[i].fit.inliers >= new.fit.inliers => {}
        Some(i) => found[i] = new,
        None => found.push(new),
    }
}

/// The object's pixels, RGB, at most `CROP_MAX_PX` on the longer side.
fn crop(frame: &Mat, box_px: Rect) -> Result<Option<ImageCrop>, VisionError> {
    if box_px.width < 1 || box_px.height < 1 || frame.typ() != opencv::core::CV_8UC3 {
        return Ok(None);
    }
    let roi = Mat::roi(frame, box_px)?;
    let longer = box_px.width.max(box_px.height);
    let f = f64::from(CROP_MAX_PX.min(longer)) / f64::from(longer);
    let size = Size::new(
        ((f64::from(box_px.width) * f).round() as i32).max(1),
        ((f64::from(box_px.height) * f).round() as i32).max(1),
    );
    let mut small = Mat::default();
    imgproc::resize(&roi, &mut small, size, 0.0, 0.0, imgproc::INTER_AREA)?;
    let mut rgb = Mat::default();
    imgproc::cvt_color_def(&small, &mut rgb, imgproc::COLOR_BGR2RGB)?;
    Ok(Some(ImageCrop {
        width_px: u32::try_from(size.width).unwrap_or(0),
        height_px: u32::try_from(size.height).unwrap_or(0),
        rgb: rgb.data_bytes()?.to_vec(),
    }))
}
