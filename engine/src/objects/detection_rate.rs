//! How often the recogniser finds an object the camera should see, measured on the mission's
//! own established objects, by camera rate and distance: what a miss is worth as evidence
//! against a track.
//!
//! Why learned: a recogniser's detection probability depends on the recogniser (the simulated
//! one loses 60 % at full blur, a SIFT pipeline far more), the lens and the light, which the
//! engine cannot know. A track seen many times is almost surely an object, so the images in
//! which such tracks should have been seen, and the fraction of them that found it, measure
//! `p_detect` where it matters. A miss in an image of a kind where the recogniser finds
//! objects with probability `p` multiplies the odds that a track exists by `1 - p`; its weight
//! is `-ln(1 - p)` nats. A smeared image that finds nothing says little, a sharp one a lot.

use serde::Serialize;

/// Upper edges of the camera rate bins (base turn and head pan together, rad/s); the last bin
/// is open. The first is the rate below which the OpenCV recogniser still finds 11 of 12
/// objects; the built-in robot's head sweeps at 1.05 rad/s and its base turns at up to 1.
pub const RATE_BIN_EDGES_RAD_S: [f64; RATE_BINS - 1] = [0.35, 0.8, 1.3];
pub const RATE_BINS: usize = 4;
/// The perception band is cut in this many equal slices of distance.
pub const DISTANCE_BINS: usize = 3;

/// Settings of the learned detection rate (`objects.*`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetectionRatePrior {
    /// Detection probability assumed before any image was counted.
    pub p_detect: f64,
    /// Weight of that assumption, in images.
    pub images: f64,
    /// The estimate is capped here, so that no single miss is worth more than
    /// `-ln(1 - max)` nats whatever the counts say.
    pub max_p_detect: f64,
}

/// Images in which an established track should have been seen, and in how many it was
/// detected, per (camera rate bin, distance bin).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, serde::Deserialize)]
pub struct DetectionRates {
    pub expected: [[u64; DISTANCE_BINS]; RATE_BINS],
    pub detected: [[u64; DISTANCE_BINS]; RATE_BINS],
}

/// Which bin of [`DetectionRates`] an image of a point falls in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RateBin {
    rate: usize,
    distance: usize,
}

impl RateBin {
    /// `camera_rate_rad_s` None (unknown) counts as steady; `band_fraction` is the point's
    /// place in the perception band, 0 at its near edge and 1 at its far edge.
    pub fn of(camera_rate_rad_s: Option<f64>, band_fraction: f64) -> Self {
        let rate = camera_rate_rad_s.map_or(0, |r| {
            RATE_BIN_EDGES_RAD_S
                .iter()
                .position(|&edge| r <= edge)
                .unwrap_or(RATE_BINS - 1)
        });
        // Truncation is the binning; the clamp keeps NaN and out-of-band points in range.
        let slice = (band_fraction.clamp(0.0, 1.0) * DISTANCE_BINS as f64) as usize;
        Self {
            rate,
            distance: slice.min(DISTANCE_BINS - 1),
        }
    }
}

/// A track's misses, by the kind of image they came from.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MissesByBin([[u32; DISTANCE_BINS]; RATE_BINS]);

impl MissesByBin {
    /// Misses by (camera rate bin, distance bin), as [`MissesByBin::counts`] gives them (a
    /// saved track).
    pub fn from_counts(counts: [[u32; DISTANCE_BINS]; RATE_BINS]) -> Self {
        Self(counts)
    }

    pub fn counts(&self) -> [[u32; DISTANCE_BINS]; RATE_BINS] {
        self.0
    }

    pub fn add(&mut self, bin: RateBin) {
        let n = &mut self.0[bin.rate][bin.distance];
        *n = n.saturating_add(1);
    }

    /// Misses in every bin together.
    pub fn total(&self) -> u32 {
        self.0
            .iter()
            .flatten()
            .fold(0u32, |sum, n| sum.saturating_add(*n))
    }

    pub fn merge(&mut self, other: &Self) {
        for (row, other_row) in self.0.iter_mut().zip(&other.0) {
            for (n, m) in row.iter_mut().zip(other_row) {
                *n = n.saturating_add(*m);
            }
        }
    }

    /// Every bin with its count.
    pub fn iter(&self) -> impl Iterator<Item = (RateBin, &u32)> {
        self.0.iter().enumerate().flat_map(|(rate, row)| {
            row.iter()
                .enumerate()
                .map(move |(distance, n)| (RateBin { rate, distance }, n))
        })
    }
}

impl DetectionRates {
    /// Counts one image in which an established track should have been seen.
    pub fn record(&mut self, bin: RateBin, detected: bool) {
        self.expected[bin.rate][bin.distance] += 1;
        if detected {
            self.detected[bin.rate][bin.distance] += 1;
        }
    }

    /// The detection probability in `bin`: the counts, pulled towards the prior.
    pub fn p_detect(&self, bin: RateBin, prior: &DetectionRatePrior) -> f64 {
        let expected = self.expected[bin.rate][bin.distance] as f64;
        let detected = self.detected[bin.rate][bin.distance] as f64;
        let p = (detected + prior.p_detect * prior.images) / (expected + prior.images);
        p.clamp(0.0, prior.max_p_detect)
    }

    /// What a miss in `bin` is worth against a track, in nats.
    pub fn miss_nats(&self, bin: RateBin, prior: &DetectionRatePrior) -> f64 {
        -(1.0 - self.p_detect(bin, prior)).ln()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PRIOR: DetectionRatePrior = DetectionRatePrior {
        p_detect: 0.3,
        images: 20.0,
        max_p_detect: 0.95,
    };

    #[test]
    fn bins_follow_the_rate_and_the_distance() {
        assert_eq!(RateBin::of(None, 0.0), RateBin::of(Some(0.0), 0.1));
        assert_eq!(RateBin::of(Some(0.2), 0.5).rate, 0);
        assert_eq!(RateBin::of(Some(1.0), 0.5).rate, 2);
        assert_eq!(RateBin::of(Some(9.0), 0.5).rate, RATE_BINS - 1);
        assert_eq!(RateBin::of(Some(0.2), 0.99).distance, DISTANCE_BINS - 1);
        assert_eq!(RateBin::of(Some(0.2), 1.5).distance, DISTANCE_BINS - 1);
        assert_eq!(RateBin::of(Some(0.2), f64::NAN).distance, 0);
        assert_eq!(RateBin::of(Some(f64::NAN), 0.2).rate, RATE_BINS - 1);
    }

    #[test]
    fn a_miss_where_the_recogniser_finds_objects_weighs_more() {
        let mut rates = DetectionRates::default();
        let sharp = RateBin::of(Some(0.1), 0.2);
        let smeared = RateBin::of(Some(1.5), 0.2);
        let before = rates.miss_nats(sharp, &PRIOR);
        assert!((rates.p_detect(sharp, &PRIOR) - 0.3).abs() < 1e-12);
        for i in 0..200 {
            rates.record(sharp, i % 10 != 0);
            rates.record(smeared, i % 10 == 0);
        }
        let p_sharp = rates.p_detect(sharp, &PRIOR);
        assert!((p_sharp - (180.0 + 6.0) / 220.0).abs() < 1e-12, "{p_sharp}");
        assert!(rates.miss_nats(sharp, &PRIOR) > before);
        assert!(rates.miss_nats(smeared, &PRIOR) < before);
        // Other bins keep the prior.
        let far = RateBin::of(Some(0.1), 0.9);
        assert!((rates.p_detect(far, &PRIOR) - 0.3).abs() < 1e-12);
    }

    #[test]
    fn the_cap_bounds_what_one_miss_is_worth() {
        let mut rates = DetectionRates::default();
        let bin = RateBin::of(Some(0.0), 0.0);
        for _ in 0..100_000 {
            rates.record(bin, true);
        }
        let nats = rates.miss_nats(bin, &PRIOR);
        assert!((nats - -(0.05_f64).ln()).abs() < 1e-9, "{nats}");
    }
}
