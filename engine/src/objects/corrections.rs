//! The operator's corrections of the objects: delete a false one, confirm one, relabel one.
//!
//! - **Delete** removes the track and leaves a *suppression* where it stood: detections of
//!   its label whose point falls inside start no new track there (counted in
//!   `ObjectStats::suppressed_detections`), so the same misfire of the recogniser does not put
//!   the object straight back. The operator saw `hits` detections and judged them false;
//!   only as much evidence again, twice over (and at least twice `established_hits`), lifts
//!   the suppression, and the next detection there starts a track as any other would.
//! - **Confirm** marks the track as the operator's: its existence is certain (probability 1,
//!   so no image disproves it), the improvement phase no longer visits it and never drops it
//!   as unconfirmed, and no other track absorbs it. Detections still refine its position.
//! - **Relabel** changes the label and keeps the filter (position and ellipse); the track is
//!   confirmed by it, and its old label is suppressed where it stands (the recogniser will go
//!   on seeing the old label there).

use nalgebra::Point2;
use serde::Serialize;

use super::{ObjectMap, TrackId};

/// Suppressions kept at most; the oldest goes first (a mission with more deletions than this
/// has bigger problems than one misfire coming back).
pub const MAX_SUPPRESSIONS: usize = 256;
/// Labels are at most this many characters.
pub const MAX_LABEL_CHARS: usize = 64;
/// A suppression covers at least this radius around the deleted track...
const SUPPRESS_MIN_RADIUS_M: f64 = 0.5;
/// ... and at most this one, however wide its ellipse was.
const SUPPRESS_MAX_RADIUS_M: f64 = 1.5;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CorrectionError {
    #[error("no object {0}")]
    UnknownObject(TrackId),
    #[error("label: {0}")]
    BadLabel(String),
}

/// Where new tracks of a label may not start for now.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Suppression {
    pub label: String,
    pub center_in_map: [f64; 2],
    pub radius_m: f64,
    /// Detections suppressed so far, and how many lift it.
    pub hits: u32,
    pub lift_at_hits: u32,
}

/// The operator's part of the object map.
#[derive(Debug, Clone, Default)]
pub(super) struct ObjectCorrections {
    pub(super) suppressions: Vec<Suppression>,
}

/// A label as the operator may give it: trimmed, 1 to 64 characters, no control characters.
pub fn check_label(label: &str) -> Result<String, CorrectionError> {
    let label = label.trim();
    if label.is_empty() {
        return Err(CorrectionError::BadLabel("must not be empty".into()));
    }
    let chars = label.chars().count();
    if chars > MAX_LABEL_CHARS {
        return Err(CorrectionError::BadLabel(format!(
            "{chars} characters, at most {MAX_LABEL_CHARS}"
        )));
    }
    if label.chars().any(char::is_control) {
        return Err(CorrectionError::BadLabel(
            "must not hold control characters".into(),
        ));
    }
    Ok(label.to_string())
}

impl ObjectMap {
    /// The operator deletes `id`: gone, its label suppressed where it stood. Returns the
    /// deleted track's label.
    pub fn delete_by_operator(&mut self, id: TrackId) -> Result<String, CorrectionError> {
        let track = self.remove(id).ok_or(CorrectionError::UnknownObject(id))?;
        let lift = track
            .hits
            .max(self.params.established_hits)
            .saturating_mul(2);
        let radius_m = (track.ellipse().semi_major_m + self.params.merge_distance_m)
            .clamp(SUPPRESS_MIN_RADIUS_M, SUPPRESS_MAX_RADIUS_M);
        self.suppress(&track.label, track.mean(), radius_m, lift);
        Ok(track.label)
    }

    /// The operator confirms `id`; returns its label.
    pub fn confirm(&mut self, id: TrackId) -> Result<String, CorrectionError> {
        let track = self.get_mut(id).ok_or(CorrectionError::UnknownObject(id))?;
        track.confirmed = true;
        Ok(track.label.clone())
    }

    /// The operator relabels `id` (which confirms it); returns the old label.
    pub fn relabel(&mut self, id: TrackId, label: &str) -> Result<String, CorrectionError> {
        let label = check_label(label)?;
        let (merge_distance_m, established) =
            (self.params.merge_distance_m, self.params.established_hits);
        let track = self.get_mut(id).ok_or(CorrectionError::UnknownObject(id))?;
        track.confirmed = true;
        if track.label == label {
            return Ok(label);
        }
        let old = std::mem::replace(&mut track.label, label);
        let (at, lift) = (track.mean(), track.hits.max(established).saturating_mul(2));
        let radius_m = (track.ellipse().semi_major_m + merge_distance_m)
            .clamp(SUPPRESS_MIN_RADIUS_M, SUPPRESS_MAX_RADIUS_M);
        self.suppress(&old, at, radius_m, lift);
        Ok(old)
    }

    /// Where the operator's deletions and relabellings keep new tracks from starting.
    pub fn suppressions(&self) -> &[Suppression] {
        &self.corrections.suppressions
    }

    /// Puts back saved suppressions (a continued mission, docs/saved-state.md), each checked:
    /// its label as the operator may give one, a finite centre, a radius and counts as
    /// `suppress` makes them; at most [`MAX_SUPPRESSIONS`].
    pub fn restore_suppressions(&mut self, saved: Vec<Suppression>) -> Result<(), String> {
        if saved.len() > MAX_SUPPRESSIONS {
            return Err(format!(
                "{} suppressions: at most {MAX_SUPPRESSIONS}",
                saved.len()
            ));
        }
        for (i, s) in saved.iter().enumerate() {
            check_label(&s.label).map_err(|e| format!("suppressions[{i}].{e}"))?;
            let [x, y] = s.center_in_map;
            let far = crate::explorer::MAX_POSE_COORD_M;
            if !(x.is_finite() && y.is_finite() && x.abs() <= far && y.abs() <= far) {
                return Err(format!(
                    "suppressions[{i}].center_in_map: ({x}, {y}) is not finite within {far} m"
                ));
            }
            if !(SUPPRESS_MIN_RADIUS_M..=SUPPRESS_MAX_RADIUS_M).contains(&s.radius_m) {
                return Err(format!(
                    "suppressions[{i}].radius_m: {} is not in [{SUPPRESS_MIN_RADIUS_M}, {SUPPRESS_MAX_RADIUS_M}]",
                    s.radius_m
                ));
            }
            if s.lift_at_hits == 0 || s.hits >= s.lift_at_hits {
                return Err(format!(
                    "suppressions[{i}]: hits {} must be below lift_at_hits {} (at least 1)",
                    s.hits, s.lift_at_hits
                ));
            }
        }
        self.corrections.suppressions = saved;
        Ok(())
    }

    fn suppress(&mut self, label: &str, at: Point2<f64>, radius_m: f64, lift_at_hits: u32) {
        let list = &mut self.corrections.suppressions;
        if list.len() >= MAX_SUPPRESSIONS {
            list.remove(0);
        }
        list.push(Suppression {
            label: label.to_string(),
            center_in_map: [at.x, at.y],
            radius_m,
            hits: 0,
            lift_at_hits: lift_at_hits.max(1),
        });
    }

    /// Whether a detection of `label` at `point` may not start a track: it lies in a
    /// suppression of that label, which counts it (and is lifted at its count).
    pub(super) fn suppressed(&mut self, label: &str, point: Point2<f64>) -> bool {
        let list = &mut self.corrections.suppressions;
        let Some(k) = list.iter().position(|s| {
            s.label == label
                && (point - Point2::new(s.center_in_map[0], s.center_in_map[1])).norm()
                    <= s.radius_m
        }) else {
            return false;
        };
        let s = &mut list[k];
        s.hits += 1;
        if s.hits >= s.lift_at_hits {
            list.remove(k);
        }
        self.stats.suppressed_detections += 1;
        true
    }

    /// Moves the suppressions with the map (as `move_tracks` moves the tracks).
    pub(super) fn move_suppressions(&mut self, f: &impl Fn(&Point2<f64>) -> drivers::Pose2) {
        for s in &mut self.corrections.suppressions {
            let at = Point2::new(s.center_in_map[0], s.center_in_map[1]);
            let moved = crate::slam::apply_move(&f(&at), &at);
            s.center_in_map = [moved.x, moved.y];
        }
    }
}

#[cfg(test)]
mod tests;
