//! One object in the semantic map: its label, its filtered position, and the evidence for it.

use drivers::ImageCrop;
use nalgebra::{Matrix2, Point2};

pub use super::detection_rate::MissesByBin;
use super::ellipse::Ellipse;
use super::kalman::PositionFilter;

/// Identifies a track for its whole life; never reused.
pub type TrackId = u64;

#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    pub id: TrackId,
    pub label: String,
    /// Position relative to the map: what more sightings shrink.
    pub filter: PositionFilter,
    /// The map frame's uncertainty at the object when it was first seen (the localiser's
    /// `map_frame_covariance` through the sighting's geometry). Shared by every sighting, so
    /// it is kept once, never fused: more images do not make the map itself truer.
    pub frame_covariance: Matrix2<f64>,
    /// Detections associated with this track.
    pub hits: u32,
    /// Images in which the track should have been seen (in the field of view, within the
    /// perception distances, in line of sight on the map) but was not detected, by the kind
    /// of image (camera rate, distance) they came from, which says what each is worth
    /// (`ObjectMap::evidence_against_nats`).
    pub misses_by_bin: MissesByBin,
    pub first_seen_s: f64,
    pub last_seen_s: f64,
    pub best_confidence: f64,
    /// The crop of the most confident detection, where the detector gave one.
    pub image: Option<ImageCrop>,
    /// Times the uncertainty-reduction phase came to look at it.
    pub visits: u32,
    /// The operator confirmed it (`corrections.rs`): it exists, whatever the images say.
    pub confirmed: bool,
}

impl Track {
    /// Images in which the track should have been seen and was not.
    pub fn misses(&self) -> u32 {
        self.misses_by_bin.total()
    }

    pub fn mean(&self) -> Point2<f64> {
        self.filter.mean
    }

    /// Covariance of the position in the building: relative to the map plus the map's own.
    pub fn covariance(&self) -> Matrix2<f64> {
        self.filter.covariance + self.frame_covariance
    }

    /// The 95 % uncertainty ellipse in the building (what is reported and drawn).
    pub fn ellipse(&self) -> Ellipse {
        Ellipse::at_95(self.filter.mean, &self.covariance())
    }

    /// The 95 % ellipse relative to the map: what revisiting the object can shrink, so what
    /// the improvement phase judges and aims at.
    pub fn map_ellipse(&self) -> Ellipse {
        Ellipse::at_95(self.filter.mean, &self.filter.covariance)
    }
}
