//! One object in the semantic map: its label, its filtered position, and the evidence for it.

use drivers::ImageCrop;
use nalgebra::Point2;

use super::ellipse::Ellipse;
use super::kalman::PositionFilter;

/// Identifies a track for its whole life; never reused.
pub type TrackId = u64;

#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    pub id: TrackId,
    pub label: String,
    pub filter: PositionFilter,
    /// Detections associated with this track.
    pub hits: u32,
    /// Images in which the track should have been seen (in the field of view, within the
    /// perception distances, in line of sight on the map) but was not detected.
    pub misses: u32,
    pub first_seen_s: f64,
    pub last_seen_s: f64,
    pub best_confidence: f64,
    /// The crop of the most confident detection, where the detector gave one.
    pub image: Option<ImageCrop>,
    /// Times the uncertainty-reduction phase came to look at it.
    pub visits: u32,
}

impl Track {
    pub fn mean(&self) -> Point2<f64> {
        self.filter.mean
    }

    /// The 95 % uncertainty ellipse.
    pub fn ellipse(&self) -> Ellipse {
        Ellipse::at_95(self.filter.mean, &self.filter.covariance)
    }
}
