//! The operator's zones in a headless mission: from the world file to the engine's, the truth
//! bounded by the boundary (coverage figures are then relative to the floor inside it), and the
//! simulator's true pose checked against the keep-outs at every step.

use drivers::{Pose2, TruthGrid, World, WorldZoneKind};
use engine::map::zones::{Zone, ZoneKind};
use nalgebra::Point2;
use serde::Serialize;

/// The world file's zones as the engine's, numbered from 1 in file order.
pub fn from_world(world: &World) -> Vec<Zone> {
    world
        .zones
        .iter()
        .zip(1..)
        .map(|(z, id)| Zone {
            id,
            kind: match z.kind {
                WorldZoneKind::KeepOut => ZoneKind::KeepOut,
                WorldZoneKind::Boundary => ZoneKind::Boundary,
            },
            vertices_in_map: z.polygon.clone(),
        })
        .collect()
}

/// The boundary among `zones`, if any.
pub fn boundary(zones: &[Zone]) -> Option<&Zone> {
    zones.iter().find(|z| z.kind == ZoneKind::Boundary)
}

/// `truth` with the free cells whose centres lie outside `boundary` taken out.
pub fn bounded_truth(truth: &TruthGrid, boundary: &Zone) -> TruthGrid {
    let mut out = truth.clone();
    let res = truth.resolution_m;
    for y in 0..truth.height {
        for x in 0..truth.width {
            let i = y * truth.width + x;
            if !out.free[i] {
                continue;
            }
            let centre = Point2::new(
                (truth.origin_cell[0] + x as i64) as f64 * res + 0.5 * res,
                (truth.origin_cell[1] + y as i64) as f64 * res + 0.5 * res,
            );
            if !boundary.contains(centre) {
                out.free[i] = false;
            }
        }
    }
    out
}

/// What the result JSON says about the zones (`zones`, present only when there are some).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ZonesReport {
    /// What the coverage figures (`laser_coverage`, `camera_coverage`, `free_area_m2`, the
    /// `_reachable` ones and the series) are relative to: `boundary` (the true floor inside
    /// the boundary polygon) or `world` (all of it).
    pub coverage_region: &'static str,
    /// The boundary polygon's area, square metres (`null` without a boundary).
    pub boundary_area_m2: Option<f64>,
    pub keep_out_zones: usize,
    /// Steps at which the true footprint overlapped a keep-out polygon (its centre inside
    /// one, or closer to one than the robot's radius). 0 is the requirement.
    pub keep_out_entries: u64,
    /// The least distance from the true centre to a keep-out polygon over the mission,
    /// metres (0 inside one; `null` without keep-outs).
    pub closest_keep_out_m: Option<f64>,
}

/// The keep-outs, watched against the true pose.
#[derive(Debug, Clone)]
pub struct KeepOutWatch {
    keep_outs: Vec<Zone>,
    radius_m: f64,
    entries: u64,
    closest_m: f64,
}

impl KeepOutWatch {
    pub fn new(zones: &[Zone], radius_m: f64) -> Self {
        Self {
            keep_outs: zones
                .iter()
                .filter(|z| z.kind == ZoneKind::KeepOut)
                .cloned()
                .collect(),
            radius_m,
            entries: 0,
            closest_m: f64::INFINITY,
        }
    }

    /// Distance from `p` to the nearest keep-out polygon (0 inside one).
    pub fn distance_m(&self, p: Point2<f64>) -> f64 {
        self.keep_outs
            .iter()
            .map(|z| {
                if z.contains(p) {
                    0.0
                } else {
                    z.distance_to_edge_m(p)
                }
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Watches `zones` from now on, the counts so far kept.
    pub fn replace_zones(&mut self, zones: &[Zone], radius_m: f64) {
        let counts = (self.entries, self.closest_m);
        *self = Self::new(zones, radius_m);
        (self.entries, self.closest_m) = counts;
    }

    /// Steps with the footprint over a keep-out so far.
    pub fn entries(&self) -> u64 {
        self.entries
    }

    pub fn observe(&mut self, true_pose: &Pose2) {
        if self.keep_outs.is_empty() {
            return;
        }
        let d = self.distance_m(true_pose.position());
        self.closest_m = self.closest_m.min(d);
        if d < self.radius_m {
            self.entries += 1;
        }
    }

    pub fn report(&self, zones: &[Zone]) -> ZonesReport {
        let boundary = boundary(zones);
        ZonesReport {
            coverage_region: if boundary.is_some() {
                "boundary"
            } else {
                "world"
            },
            boundary_area_m2: boundary.map(|b| b.area_m2().abs()),
            keep_out_zones: self.keep_outs.len(),
            keep_out_entries: self.entries,
            closest_keep_out_m: (!self.keep_outs.is_empty()).then_some(self.closest_m),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(kind: ZoneKind, x0: f64, side: f64) -> Zone {
        Zone {
            id: 1,
            kind,
            vertices_in_map: vec![[x0, 0.0], [x0 + side, 0.0], [x0 + side, side], [x0, side]],
        }
    }

    #[test]
    fn the_truth_is_bounded_and_the_watch_counts_footprint_overlaps() {
        let truth = TruthGrid {
            resolution_m: 0.5,
            origin_cell: [0, 0],
            width: 4,
            height: 2,
            free: vec![true; 8],
        };
        let bounded = bounded_truth(&truth, &square(ZoneKind::Boundary, 0.0, 1.0));
        assert_eq!(bounded.free_count(), 4);
        let zones = [square(ZoneKind::KeepOut, 2.0, 1.0)];
        let mut watch = KeepOutWatch::new(&zones, 0.25);
        watch.observe(&Pose2::new(1.5, 0.5, 0.0));
        watch.observe(&Pose2::new(1.8, 0.5, 0.0));
        watch.observe(&Pose2::new(2.5, 0.5, 0.0));
        let report = watch.report(&zones);
        assert_eq!(report.keep_out_entries, 2);
        assert_eq!(report.closest_keep_out_m, Some(0.0));
        assert_eq!(report.coverage_region, "world");
    }
}
