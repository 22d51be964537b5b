//! Tests of the recogniser on synthetic frames (figures quoted in README.md and
//! docs/object-library.md come from `recognition_at_1_2_3_m` and `blur_limit`, run with
//! `--nocapture`).

use std::sync::OnceLock;

use opencv::core::{Mat, Scalar, Size, Vector, CV_8UC3};
use opencv::prelude::*;
use opencv::{imgcodecs, videoio};

use super::*;

const HFOV_RAD: f64 = 50.0 * std::f64::consts::PI / 180.0;

fn intrinsics() -> Intrinsics {
    Intrinsics::from_hfov(640, 480, HFOV_RAD).unwrap()
}

/// Built once: generating the pictures and their features takes a fraction of a second.
fn library() -> &'static ObjectLibrary {
    static LIBRARY: OnceLock<ObjectLibrary> = OnceLock::new();
    LIBRARY.get_or_init(|| ObjectLibrary::builtin().unwrap())
}

fn recogniser() -> Recogniser {
    Recogniser::new(library().clone(), intrinsics()).unwrap()
}

fn sharp(seed: u64) -> Degradation {
    Degradation {
        gain: 1.0,
        offset: 0.0,
        blur_px: 0.0,
        noise_sigma: 3.0,
        noise_seed: seed,
    }
}

/// A frame with `label` at `distance_m` and `bearing_rad` (camera frame).
fn frame_with(label: &str, distance_m: f64, bearing_rad: f64, degradation: &Degradation) -> Mat {
    let object = library().get(label).unwrap();
    let sprite = Sprite {
        picture: &object.references[0].image,
        width_m: object.width_m,
        depth_m: distance_m * bearing_rad.cos(),
        lateral_m: distance_m * bearing_rad.sin(),
    };
    compose(&intrinsics(), &[sprite], degradation).unwrap()
}

#[test]
fn every_library_object_is_recognised_at_1_2_3_m_within_10_percent() {
    let mut rec = recogniser();
    let mut worst = 0.0_f64;
    for (i, object) in library().objects().iter().enumerate() {
        for (j, distance_m) in [1.0, 2.0, 3.0].into_iter().enumerate() {
            // Off the axis too: the range model must hold across the image.
            let bearing_rad = [0.0, 0.2, -0.3][(i + j) % 3];
            let frame = frame_with(
                &object.label,
                distance_m,
                bearing_rad,
                &sharp((i * 3 + j) as u64),
            );
            let found = rec.recognise(&frame).unwrap();
            let labels: Vec<&str> = found.iter().map(|r| r.detection.label.as_str()).collect();
            assert_eq!(
                labels,
                [object.label.as_str()],
                "{} at {distance_m} m",
                object.label
            );
            let d = &found[0].detection;
            let error = (d.range_m - distance_m).abs() / distance_m;
            eprintln!(
                "{:<13} {distance_m} m bearing {:+.2}: range {:.3} m ({:+.1} %), bearing error {:.2}°, inliers {}, confidence {:.2}",
                object.label,
                bearing_rad,
                d.range_m,
                100.0 * (d.range_m - distance_m) / distance_m,
                (d.bearing_rad - bearing_rad).to_degrees().abs(),
                found[0].fit.inliers,
                d.confidence
            );
            worst = worst.max(error);
            assert!(
                error < 0.10,
                "{} at {distance_m} m: range {}",
                object.label,
                d.range_m
            );
            assert!((d.bearing_rad - bearing_rad).abs() < 1.0_f64.to_radians());
            assert!(d.is_valid());
            assert!(d.image.is_some());
        }
    }
    eprintln!("worst range error {:.2} %", 100.0 * worst);
}
