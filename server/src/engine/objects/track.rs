//! One object in the semantic map: its label, its filtered position, and the evidence for it.

use drivers::ImageCrop;
use nalgebra::Point2;
use serde::Serialize;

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

    /// A plain summary for reports and exports.
    pub fn summary(&self) -> TrackSummary {
        let c = self.filter.covariance;
        TrackSummary {
            id: self.id,
            label: self.label.clone(),
            mean: [self.filter.mean.x, self.filter.mean.y],
            covariance: [c[(0, 0)], c[(0, 1)], c[(1, 1)]],
            ellipse: self.ellipse(),
            hits: self.hits,
            misses: self.misses,
            first_seen_s: self.first_seen_s,
            last_seen_s: self.last_seen_s,
            best_confidence: self.best_confidence,
            visits: self.visits,
            has_image: self.image.is_some(),
        }
    }
}

/// A track without its image, for JSON.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrackSummary {
    pub id: TrackId,
    pub label: String,
    pub mean: [f64; 2],
    /// `[xx, xy, yy]` in m².
    pub covariance: [f64; 3],
    pub ellipse: Ellipse,
    pub hits: u32,
    pub misses: u32,
    pub first_seen_s: f64,
    pub last_seen_s: f64,
    pub best_confidence: f64,
    pub visits: u32,
    pub has_image: bool,
}
