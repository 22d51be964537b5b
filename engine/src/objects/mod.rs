//! The objects of the semantic map (paper, section 3): one Kalman filter per object in the
//! world frame, fed by the detector's range-bearing measurements.
//!
//! Per detection frame: each valid detection becomes a world point with a covariance
//! ([`kalman::measurement_in_world`]); detections the map says are behind a wall are dropped;
//! the rest are associated, nearest first, to the track of the same label with the smallest
//! Mahalanobis distance inside the gate (at most one detection per track per image);
//! unmatched detections start new tracks. Every track the camera should have seen in that
//! image ([`sight::should_see`]) and did not gets a miss. Tracks of the same label whose
//! estimates agree within the merge gate are fused, so that an object first seen twice from
//! far away does not stay two objects.

pub mod corrections;
pub mod detection_rate;
pub mod ellipse;
pub mod kalman;
pub mod sight;
pub mod track;

use drivers::{CameraSpec, Detections};
use nalgebra::{Matrix3, Point2};
use serde::{Deserialize, Serialize};

use crate::map::grid::OccupancyGrid;
use detection_rate::{DetectionRatePrior, DetectionRates, RateBin};
use ellipse::CHI2_2DOF_95;
use kalman::{measurement_in_world, PositionFilter, WorldMeasurement};
use sight::{blocked_by_wall, should_see, SightMargins};
pub use track::{MissesByBin, Track, TrackId};

/// Tuning of the object layer.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ObjectParams {
    /// Association gate on the squared Mahalanobis distance (chi-square, 2 dof; 9.21 = 99 %).
    pub gate_chi2: f64,
    /// Two tracks of the same label closer than this (squared Mahalanobis under the sum of
    /// their covariances) are one object.
    pub merge_chi2: f64,
    /// Two tracks of the same label whose centres are closer than this are one object
    /// whatever their covariances: two objects cannot stand inside each other.
    pub merge_distance_m: f64,
    /// Detections below this confidence are ignored.
    pub min_confidence: f64,
    /// A detection whose line of sight crosses an occupied cell this far short of its point
    /// (beyond three range sigmas) is dropped: the camera cannot see through a wall.
    pub wall_check_short_m: f64,
    /// Margins of the "should have seen it" test behind misses.
    pub miss_fov_margin_rad: f64,
    pub miss_range_margin_m: f64,
    pub miss_stop_short_m: f64,
    /// A track with at least this many detections is taken for an object: the images in
    /// which it should have been seen measure the recogniser's detection rate
    /// ([`detection_rate`]), which weighs every miss.
    pub established_hits: u32,
    /// The detection rate assumed where no established track was expected yet, and its
    /// weight in images; low, so that a miss counts for little until the mission has measured
    /// what the recogniser finds.
    pub detect_prior: f64,
    pub detect_prior_images: f64,
    /// The measured rate is capped here: one miss is worth at most `-ln(1 - max)` nats.
    pub detect_max: f64,
    /// How much each detection after a track's first raises the odds that it exists, in
    /// nats: a false detection rarely lands in the same gate twice. 3 nats, twentyfold.
    pub extra_hit_nats: f64,
}

/// Detection frames further apart than this give no camera rate: the image counts as steady.
const RATE_GAP_S: f64 = 2.0;

impl Default for ObjectParams {
    fn default() -> Self {
        Self {
            gate_chi2: 9.21,
            merge_chi2: CHI2_2DOF_95,
            merge_distance_m: 0.2,
            min_confidence: 0.0,
            wall_check_short_m: 0.35,
            miss_fov_margin_rad: 5.0_f64.to_radians(),
            miss_range_margin_m: 0.2,
            miss_stop_short_m: 0.4,
            established_hits: 5,
            detect_prior: 0.2,
            detect_prior_images: 20.0,
            detect_max: 0.95,
            extra_hit_nats: 3.0,
        }
    }
}

impl ObjectParams {
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [
            ("gate_chi2", self.gate_chi2),
            ("merge_chi2", self.merge_chi2),
            ("merge_distance_m", self.merge_distance_m),
            ("wall_check_short_m", self.wall_check_short_m),
            ("miss_fov_margin_rad", self.miss_fov_margin_rad),
            ("miss_range_margin_m", self.miss_range_margin_m),
            ("miss_stop_short_m", self.miss_stop_short_m),
            ("detect_prior_images", self.detect_prior_images),
            ("extra_hit_nats", self.extra_hit_nats),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("objects.{name} must be finite and >= 0, got {v}"));
            }
        }
        for (name, v) in [
            ("min_confidence", self.min_confidence),
            ("detect_prior", self.detect_prior),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(format!("objects.{name} must be in [0, 1], got {v}"));
            }
        }
        // Below 1, so that a miss is worth a finite number of nats.
        if !(0.0..1.0).contains(&self.detect_max) {
            return Err(format!(
                "objects.detect_max must be in [0, 1), got {}",
                self.detect_max
            ));
        }
        Ok(())
    }

    fn detection_prior(&self) -> DetectionRatePrior {
        DetectionRatePrior {
            p_detect: self.detect_prior,
            images: self.detect_prior_images,
            max_p_detect: self.detect_max,
        }
    }

    fn sight_margins(&self) -> SightMargins {
        SightMargins {
            fov_margin_rad: self.miss_fov_margin_rad,
            range_margin_m: self.miss_range_margin_m,
            stop_short_m: self.miss_stop_short_m,
        }
    }
}

/// Counts of what happened to detections and tracks.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct ObjectStats {
    pub frames: u64,
    pub detections: u64,
    /// NaN, infinite or out-of-range values: dropped, never near a filter.
    pub rejected_invalid: u64,
    /// Seen through a wall of the map.
    pub rejected_behind_wall: u64,
    pub rejected_low_confidence: u64,
    pub tracks_created: u64,
    pub tracks_merged: u64,
    pub tracks_removed: u64,
    /// Tracks that reached `established_hits` detections: with `tracks_created`, how often a
    /// first sighting turns out to be an object.
    pub tracks_established: u64,
    /// Detections that would have started a track where the operator deleted or relabelled
    /// one (`corrections.rs`).
    pub suppressed_detections: u64,
    /// The recogniser's measured detection rate: images in which an established track
    /// should have been seen, and in how many it was, by camera rate and distance.
    pub detection_rates: DetectionRates,
}

/// What one detection frame did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FrameOutcome {
    /// Tracks updated by a detection in this image.
    pub detected: Vec<TrackId>,
    /// Tracks that should have been seen in this image and were not.
    pub missed: Vec<TrackId>,
    /// Tracks that should have been seen in this image and were.
    pub seen_as_expected: Vec<TrackId>,
    pub created: Vec<TrackId>,
    /// `(kept, merged away)` pairs.
    pub merged: Vec<(TrackId, TrackId)>,
}

/// Every object track.
#[derive(Debug, Clone, Default)]
pub struct ObjectMap {
    params: ObjectParams,
    tracks: Vec<Track>,
    next_id: TrackId,
    stats: ObjectStats,
    /// The stamp and camera axis (heading + pan) of the last detection frame.
    last_axis: Option<(f64, f64)>,
    /// The operator's suppressions (`corrections.rs`).
    corrections: corrections::ObjectCorrections,
}

impl ObjectMap {
    pub fn new(params: ObjectParams) -> Self {
        Self {
            params,
            tracks: Vec::new(),
            next_id: 1,
            stats: ObjectStats::default(),
            last_axis: None,
            corrections: Default::default(),
        }
    }

    /// The object map of a saved mission: its tracks, the next id to give (ids are never
    /// reused) and its counts (the measured detection rates weigh every later miss). Refused,
    /// naming the track and the field, when an id repeats or is not below `next_id`, a
    /// label is empty, or a position or covariance is not finite or not symmetric positive
    /// semi-definite.
    pub fn restore(
        params: ObjectParams,
        tracks: Vec<Track>,
        next_id: TrackId,
        stats: ObjectStats,
    ) -> Result<Self, String> {
        let mut ids = std::collections::BTreeSet::new();
        for (i, t) in tracks.iter().enumerate() {
            let bad =
                |field: &str, why: String| format!("tracks[{i}] (id {}): {field} {why}", t.id);
            if t.id == 0 || t.id >= next_id || !ids.insert(t.id) {
                return Err(bad(
                    "id",
                    format!("repeats, is 0 or is not below next_id {next_id}"),
                ));
            }
            if t.label.is_empty() {
                return Err(bad("label", "is empty".into()));
            }
            if !(t.filter.mean.x.is_finite() && t.filter.mean.y.is_finite()) {
                return Err(bad("mean", "is not finite".into()));
            }
            for (name, c) in [
                ("covariance", &t.filter.covariance),
                ("frame_covariance", &t.frame_covariance),
            ] {
                let psd = c.iter().all(|v| v.is_finite())
                    && (c[(0, 1)] - c[(1, 0)]).abs() <= 1e-9 * (1.0 + c[(0, 1)].abs())
                    && c[(0, 0)] >= 0.0
                    && c[(1, 1)] >= 0.0
                    && c[(0, 0)] * c[(1, 1)] - c[(0, 1)] * c[(1, 0)] >= -1e-12;
                if !psd {
                    return Err(bad(
                        name,
                        "is not a finite symmetric positive semi-definite matrix".into(),
                    ));
                }
            }
            let times_ok = t.first_seen_s.is_finite()
                && t.last_seen_s.is_finite()
                && t.first_seen_s <= t.last_seen_s;
            if !times_ok {
                return Err(bad(
                    "first_seen_s/last_seen_s",
                    "are not finite and in order".into(),
                ));
            }
            if !(0.0..=1.0).contains(&t.best_confidence) {
                return Err(bad(
                    "best_confidence",
                    format!("{} is not in [0, 1]", t.best_confidence),
                ));
            }
        }
        Ok(Self {
            params,
            tracks,
            next_id,
            stats,
            last_axis: None,
            // Not saved (docs/saved-state.md): a continued mission's deletions are not kept.
            corrections: Default::default(),
        })
    }

    /// The id the next new track gets.
    pub fn next_id(&self) -> TrackId {
        self.next_id
    }

    /// Moves every track by the rigid move `f` gives for its position (the map moved under
    /// it): its mean and, turned, its covariances.
    pub fn move_tracks(&mut self, f: impl Fn(&Point2<f64>) -> drivers::Pose2) {
        for track in &mut self.tracks {
            let m = f(&track.filter.mean);
            track.filter.mean = crate::slam::apply_move(&m, &track.filter.mean);
            track.filter.covariance = crate::slam::rotate_covariance(&m, &track.filter.covariance);
            track.frame_covariance = crate::slam::rotate_covariance(&m, &track.frame_covariance);
        }
        self.move_suppressions(&f);
    }

    pub fn tracks(&self) -> &[Track] {
        &self.tracks
    }

    pub fn get(&self, id: TrackId) -> Option<&Track> {
        self.tracks.iter().find(|t| t.id == id)
    }

    pub fn get_mut(&mut self, id: TrackId) -> Option<&mut Track> {
        self.tracks.iter_mut().find(|t| t.id == id)
    }

    pub fn stats(&self) -> ObjectStats {
        self.stats
    }

    pub fn params(&self) -> &ObjectParams {
        &self.params
    }

    /// Removes a track from the map (a detection the robot could not confirm).
    pub fn remove(&mut self, id: TrackId) -> Option<Track> {
        let i = self.tracks.iter().position(|t| t.id == id)?;
        self.stats.tracks_removed += 1;
        Some(self.tracks.remove(i))
    }

    /// Whether the camera in this frame's pose should have seen `track`.
    pub fn should_see(
        &self,
        grid: &OccupancyGrid,
        camera: &CameraSpec,
        frame: &Detections,
        track: &Track,
    ) -> bool {
        should_see(
            grid,
            camera,
            &self.params.sight_margins(),
            &frame.pose_in_odom,
            frame.pan_rad,
            track.mean(),
        )
    }

    /// How fast the camera turned (base and head) since the last detection frame, `None`
    /// when unknown; remembers this frame's axis.
    fn camera_rate(&mut self, frame: &Detections) -> Option<f64> {
        let axis_rad = frame.pose_in_odom.theta + frame.pan_rad;
        let rate = match self.last_axis {
            Some((t_s, last_rad)) if frame.stamp_s > t_s && frame.stamp_s - t_s <= RATE_GAP_S => {
                Some(drivers::wrap_angle(axis_rad - last_rad).abs() / (frame.stamp_s - t_s))
            }
            _ => None,
        };
        self.last_axis = Some((frame.stamp_s, axis_rad));
        rate
    }

    /// The bin of `track` in `frame` (for its misses and the detection rate).
    fn rate_bin(
        &self,
        camera: &CameraSpec,
        frame: &Detections,
        rate: Option<f64>,
        track: &Track,
    ) -> RateBin {
        let range_m = (track.mean() - frame.pose_in_odom.position()).norm();
        let band_m = camera.perception_max_m - camera.perception_min_m;
        let fraction = if band_m > 0.0 {
            (range_m - camera.perception_min_m) / band_m
        } else {
            0.0
        };
        RateBin::of(rate, fraction)
    }

    /// The evidence the misses of `track` hold against it, in nats (natural log of the
    /// factor by which they lower the odds that it exists), each miss weighed by the detection
    /// rate measured so far for images of its kind.
    pub fn evidence_against_nats(&self, track: &Track) -> f64 {
        let prior = self.params.detection_prior();
        track
            .misses_by_bin
            .iter()
            .map(|(bin, n)| f64::from(*n) * self.stats.detection_rates.miss_nats(bin, &prior))
            .sum()
    }

    /// The probability that `track` is an object and not a false detection: the odds of a
    /// first sighting as this mission has measured them (tracks that became established
    /// against those that did not, each count plus one), raised by every further detection
    /// (`extra_hit_nats`) and lowered by the misses (`evidence_against_nats`).
    pub fn existence_probability(&self, track: &Track) -> f64 {
        // The operator's word is not weighed against images.
        if track.confirmed {
            return 1.0;
        }
        let established = self.stats.tracks_established as f64;
        let others = (self.stats.tracks_created as f64 - established).max(0.0);
        let prior_log_odds = ((established + 1.0) / (others + 1.0)).ln();
        let log_odds = prior_log_odds
            + f64::from(track.hits.saturating_sub(1)) * self.params.extra_hit_nats
            - self.evidence_against_nats(track);
        1.0 / (1.0 + (-log_odds).exp())
    }

    /// Integrates one detection frame (the caller has checked the frame's pose and stamp are
    /// finite; each detection is checked here).
    pub fn integrate(
        &mut self,
        frame: &Detections,
        grid: &OccupancyGrid,
        camera: &CameraSpec,
    ) -> FrameOutcome {
        let zero = Matrix3::zeros();
        self.integrate_with_pose_covariance(frame, &zero, &zero, grid, camera)
    }

    /// [`integrate`](Self::integrate) for a frame whose pose (in the map) is uncertain with
    /// covariance `pose_covariance` (x, y, θ): each measurement's covariance gains
    /// `J Σ_pose Jᵀ`, `J` the derivative of the world point by the pose. `frame_covariance`
    /// is the map frame's own uncertainty, shared by all sightings: a new track keeps it once
    /// (through the same `J`), it is never fused.
    pub fn integrate_with_pose_covariance(
        &mut self,
        frame: &Detections,
        pose_covariance: &Matrix3<f64>,
        frame_covariance: &Matrix3<f64>,
        grid: &OccupancyGrid,
        camera: &CameraSpec,
    ) -> FrameOutcome {
        self.stats.frames += 1;
        let camera_at = frame.pose_in_odom.position();
        let mut measurements: Vec<(usize, WorldMeasurement)> = Vec::new();
        for (i, d) in frame.detections.iter().enumerate() {
            self.stats.detections += 1;
            if !d.is_valid() {
                self.stats.rejected_invalid += 1;
                continue;
            }
            if d.confidence < self.params.min_confidence {
                self.stats.rejected_low_confidence += 1;
                continue;
            }
            let bearing_in_world = frame.pose_in_odom.theta + frame.pan_rad + d.bearing_rad;
            let mut m = measurement_in_world(
                camera_at,
                bearing_in_world,
                d.range_m,
                d.range_sigma_m,
                d.bearing_sigma_rad,
            );
            m.covariance += pose_uncertainty(&m, camera_at, pose_covariance);
            if !(m.point.coords.iter().all(|v| v.is_finite())
                && m.covariance.iter().all(|v| v.is_finite()))
            {
                self.stats.rejected_invalid += 1;
                continue;
            }
            let short_m = 3.0 * d.range_sigma_m + self.params.wall_check_short_m;
            if blocked_by_wall(grid, camera_at, m.point, short_m) {
                self.stats.rejected_behind_wall += 1;
                continue;
            }
            measurements.push((i, m));
        }

        // Every (detection, track) pair inside the gate, nearest first.
        let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
        for (k, (i, m)) in measurements.iter().enumerate() {
            let label = &frame.detections[*i].label;
            for (t, track) in self.tracks.iter().enumerate() {
                if &track.label != label {
                    continue;
                }
                if let Some(d2) = track.filter.mahalanobis_sq(m) {
                    if d2 <= self.params.gate_chi2 {
                        pairs.push((d2, k, t));
                    }
                }
            }
        }
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
        let mut measurement_used = vec![false; measurements.len()];
        let mut track_used = vec![false; self.tracks.len()];
        // Before this image's detections, so that the image that makes a track established
        // does not count towards the rate.
        let established: Vec<bool> = self
            .tracks
            .iter()
            .map(|t| t.hits >= self.params.established_hits)
            .collect();
        let mut outcome = FrameOutcome::default();
        for (_, k, t) in pairs {
            if measurement_used[k] || track_used[t] {
                continue;
            }
            let (i, m) = &measurements[k];
            let d = &frame.detections[*i];
            let track = &mut self.tracks[t];
            if track.filter.update(m) {
                measurement_used[k] = true;
                track_used[t] = true;
                track.hits += 1;
                if track.hits == self.params.established_hits {
                    self.stats.tracks_established += 1;
                }
                track.last_seen_s = frame.stamp_s;
                if d.confidence > track.best_confidence {
                    track.best_confidence = d.confidence;
                    if d.image.is_some() {
                        track.image = d.image.clone();
                    }
                }
                outcome.detected.push(track.id);
            }
        }
        // Misses, before new tracks exist (a new track was seen by definition). Every image
        // counts, each miss kept with the kind of image it came from: a smeared image that
        // finds nothing weighs little once the rate for such images is measured.
        let rate = self.camera_rate(frame);
        for t in 0..self.tracks.len() {
            if !self.should_see(grid, camera, frame, &self.tracks[t]) {
                continue;
            }
            let bin = self.rate_bin(camera, frame, rate, &self.tracks[t]);
            if established[t] {
                self.stats.detection_rates.record(bin, track_used[t]);
            }
            let track = &mut self.tracks[t];
            if track_used[t] {
                outcome.seen_as_expected.push(track.id);
            } else {
                track.misses_by_bin.add(bin);
                outcome.missed.push(track.id);
            }
        }
        for (k, (i, m)) in measurements.iter().enumerate() {
            if measurement_used[k] {
                continue;
            }
            let d = &frame.detections[*i];
            if self.suppressed(&d.label, m.point) {
                continue;
            }
            let id = self.next_id;
            self.next_id += 1;
            self.stats.tracks_created += 1;
            self.tracks.push(Track {
                id,
                label: d.label.clone(),
                filter: PositionFilter::from_measurement(m),
                frame_covariance: pose_uncertainty(m, camera_at, frame_covariance),
                hits: 1,
                misses_by_bin: MissesByBin::default(),
                first_seen_s: frame.stamp_s,
                last_seen_s: frame.stamp_s,
                best_confidence: d.confidence,
                image: d.image.clone(),
                visits: 0,
                confirmed: false,
            });
            outcome.created.push(id);
        }
        outcome.merged = self.merge_duplicates();
        outcome.merged.extend(self.absorb_confusions());
        outcome
    }

    /// Folds into an established track every track of another label, not established itself,
    /// whose centre lies within `merge_distance_m` of it: two objects cannot stand inside each
    /// other, so such a sighting is the established object with its label confused (the
    /// recogniser's label is wrong now and then; the established track's many detections say
    /// which is right). Reported as merges, the established track kept.
    fn absorb_confusions(&mut self) -> Vec<(TrackId, TrackId)> {
        let n = self.params.established_hits;
        let mut absorbed = Vec::new();
        let mut i = 0;
        while i < self.tracks.len() {
            let t = &self.tracks[i];
            // The operator's label is not a confusion.
            let into = (t.hits < n && !t.confirmed)
                .then(|| {
                    self.tracks.iter().find(|e| {
                        e.hits >= n
                            && e.label != t.label
                            && (e.mean() - t.mean()).norm() < self.params.merge_distance_m
                    })
                })
                .flatten()
                .map(|e| e.id);
            match into {
                Some(kept) => {
                    let gone = self.tracks.remove(i);
                    self.stats.tracks_merged += 1;
                    absorbed.push((kept, gone.id));
                }
                None => i += 1,
            }
        }
        absorbed
    }

    /// Fuses tracks of the same label that agree; the older track (smaller id) is kept.
    fn merge_duplicates(&mut self) -> Vec<(TrackId, TrackId)> {
        let mut merged = Vec::new();
        let mut a = 0;
        while a < self.tracks.len() {
            let mut b = a + 1;
            while b < self.tracks.len() {
                let (ta, tb) = (&self.tracks[a], &self.tracks[b]);
                let overlap = (ta.mean() - tb.mean()).norm() < self.params.merge_distance_m;
                let agree = ta.label == tb.label
                    && (overlap
                        || agree_sq(&ta.filter, &tb.filter)
                            .is_some_and(|d2| d2 <= self.params.merge_chi2));
                let fused = agree.then(|| ta.filter.fuse(&tb.filter)).flatten();
                if let Some(filter) = fused {
                    let gone = self.tracks.remove(b);
                    let kept = &mut self.tracks[a];
                    kept.filter = filter;
                    kept.hits += gone.hits;
                    kept.confirmed |= gone.confirmed;
                    kept.misses_by_bin.merge(&gone.misses_by_bin);
                    kept.first_seen_s = kept.first_seen_s.min(gone.first_seen_s);
                    kept.last_seen_s = kept.last_seen_s.max(gone.last_seen_s);
                    if gone.best_confidence > kept.best_confidence {
                        kept.best_confidence = gone.best_confidence;
                        if gone.image.is_some() {
                            kept.image = gone.image;
                        }
                    }
                    self.stats.tracks_merged += 1;
                    merged.push((kept.id, gone.id));
                } else {
                    b += 1;
                }
            }
            a += 1;
        }
        merged
    }
}

fn agree_sq(a: &PositionFilter, b: &PositionFilter) -> Option<f64> {
    let d = b.mean - a.mean;
    let inv = (a.covariance + b.covariance).try_inverse()?;
    Some((d.transpose() * inv * d)[(0, 0)])
}

#[cfg(test)]
mod tests;

/// The pose's share of a measurement's covariance. The point is
/// `camera + r (cos b, sin b)` with `b = θ + pan + bearing` and the camera at the robot's
/// position, so `∂point/∂(x, y, θ) = [[1, 0, -(py - cy)], [0, 1, px - cx]]`.
fn pose_uncertainty(
    m: &WorldMeasurement,
    camera_at: nalgebra::Point2<f64>,
    pose_covariance: &Matrix3<f64>,
) -> nalgebra::Matrix2<f64> {
    let (dx, dy) = (m.point.x - camera_at.x, m.point.y - camera_at.y);
    let j = nalgebra::Matrix2x3::new(1.0, 0.0, -dy, 0.0, 1.0, dx);
    let c = j * pose_covariance * j.transpose();
    if c.iter().all(|v| v.is_finite()) {
        (c + c.transpose()) * 0.5
    } else {
        nalgebra::Matrix2::zeros()
    }
}
