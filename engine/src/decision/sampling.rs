//! Where candidate poses come from (paper, section 4): first the free space of a half-disc in
//! front of the robot with random orientations; failing that, poses placed in reachable free
//! space so that they observe an unseen area or a frontier region anywhere on the map.

use drivers::{CameraSpec, LaserSpec, Pose2};
use nalgebra::Point2;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::map::components::Component;
use crate::map::geometry::GridGeometry;
use crate::planning::blacklist::Blacklist;
use crate::planning::costmap::{Costmap, Traversal};
use crate::planning::travel_costs::TravelCosts;

/// Draws per wanted candidate before giving up on a region of the map.
const ATTEMPTS_PER_CANDIDATE: usize = 30;

/// A sampled pose a robot could stand at and reach, with its travel cost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampledPose {
    pub pose: Pose2,
    pub travel_m: f64,
}

/// Where the robot could stand and what it may use.
#[derive(Debug)]
pub struct Sampler<'a> {
    pub costmap: &'a Costmap,
    pub travel: &'a dyn TravelCosts,
    pub blacklist: &'a Blacklist,
}

/// A region to look at and the distances from which the sensor meant for it can see it.
#[derive(Debug, Clone, Copy)]
pub struct Target<'a> {
    pub region: &'a Component,
    pub distance_min_m: f64,
    pub distance_max_m: f64,
}

impl<'a> Target<'a> {
    /// Unseen floor, seen from inside the camera's perception distances.
    pub fn for_camera(region: &'a Component, camera: &CameraSpec) -> Self {
        Self {
            region,
            distance_min_m: camera.perception_min_m + 0.1,
            distance_max_m: (camera.perception_max_m - 0.3).max(camera.perception_min_m + 0.2),
        }
    }

    /// A frontier, from close enough for the laser to see past it.
    pub fn for_laser(region: &'a Component, laser: &LaserSpec) -> Self {
        Self {
            region,
            distance_min_m: 0.4,
            distance_max_m: 2.5_f64.min(laser.range_max_m),
        }
    }
}

/// Every remaining area as a target: unseen floor for the camera, then, when the laser's
/// objective has weight, frontier regions for the laser.
pub fn all_targets<'a>(
    unseen: &'a [Component],
    frontier_regions: &'a [Component],
    lambda_map: f64,
    camera: &CameraSpec,
    laser: &LaserSpec,
) -> Vec<Target<'a>> {
    let mut targets: Vec<Target<'a>> = unseen
        .iter()
        .map(|region| Target::for_camera(region, camera))
        .collect();
    if lambda_map > 0.0 {
        targets.extend(
            frontier_regions
                .iter()
                .map(|region| Target::for_laser(region, laser)),
        );
    }
    targets
}

impl Sampler<'_> {
    fn geometry(&self) -> &GridGeometry {
        self.costmap.geometry()
    }

    /// A pose is usable if its cell is clear of obstacles by the inflation radius, reachable
    /// and not blacklisted.
    fn usable(&self, position: Point2<f64>) -> Option<f64> {
        let g = self.geometry();
        let i = g.index(g.cell_of(position))?;
        if self.costmap.traversal(i) != Traversal::Clear || self.blacklist.contains(position) {
            return None;
        }
        let cost = self.travel.cost_at(i);
        cost.is_finite().then_some(f64::from(cost))
    }

    /// Up to `count` poses uniformly in the half-disc of `radius_m` in front of `robot`, with
    /// uniformly random headings.
    pub fn local(
        &self,
        robot: &Pose2,
        radius_m: f64,
        count: usize,
        rng: &mut ChaCha8Rng,
    ) -> Vec<SampledPose> {
        let mut out = Vec::with_capacity(count);
        for _ in 0..count * ATTEMPTS_PER_CANDIDATE {
            if out.len() == count {
                break;
            }
            let r = radius_m * rng.random::<f64>().sqrt();
            let bearing = robot.theta
                + rng.random_range(-std::f64::consts::FRAC_PI_2..=std::f64::consts::FRAC_PI_2);
            let p = Point2::new(robot.x + r * bearing.cos(), robot.y + r * bearing.sin());
            let heading = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
            if let Some(travel_m) = self.usable(p) {
                out.push(SampledPose {
                    pose: Pose2::new(p.x, p.y, heading),
                    travel_m,
                });
            }
        }
        out
    }

    /// Up to `count` poses that observe the targets: pick a target (uniformly, so small areas
    /// get their chance), a cell in it, then a standpoint at a distance the sensor works at,
    /// facing the cell.
    pub fn global(
        &self,
        targets: &[Target<'_>],
        count: usize,
        rng: &mut ChaCha8Rng,
    ) -> Vec<SampledPose> {
        let mut out = Vec::with_capacity(count);
        if targets.is_empty() {
            return out;
        }
        let g = *self.geometry();
        for _ in 0..count * ATTEMPTS_PER_CANDIDATE {
            if out.len() == count {
                break;
            }
            let t = &targets[rng.random_range(0..targets.len())];
            if t.region.is_empty() {
                continue;
            }
            let cell = g.cell_at(t.region.cells[rng.random_range(0..t.region.len())]);
            let seen = g.center_of(cell);
            let d = rng.random_range(t.distance_min_m..=t.distance_max_m.max(t.distance_min_m));
            let bearing = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
            let p = Point2::new(seen.x + d * bearing.cos(), seen.y + d * bearing.sin());
            if let Some(travel_m) = self.usable(p) {
                let facing = (seen.y - p.y).atan2(seen.x - p.x);
                out.push(SampledPose {
                    pose: Pose2::new(p.x, p.y, facing),
                    travel_m,
                });
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::components::components;
    use crate::planning::costmap::CostmapParams;
    use crate::planning::travel::TravelMap;
    use crate::testgrid::TestGrid;
    use rand::SeedableRng;

    /// Two 2 m x 2 m rooms at 10 cm joined by a 1 m door; robot in the left room facing right.
    fn two_rooms() -> (Costmap, TravelMap) {
        let mut rows = vec!["#".repeat(43)];
        for r in 0..20 {
            let door = if (5..15).contains(&r) { '.' } else { '#' };
            rows.push(format!("#{}{door}{}#", ".".repeat(20), ".".repeat(20)));
        }
        rows.push("#".repeat(43));
        let refs: Vec<&str> = rows.iter().map(String::as_str).collect();
        let grid = TestGrid::from_ascii(0.1, &refs).to_occupancy();
        let cm = Costmap::build(&grid, CostmapParams::for_robot(0.2));
        let travel = TravelMap::compute(&cm, Point2::new(1.0, 1.0));
        (cm, travel)
    }

    #[test]
    fn local_samples_are_in_front_reachable_and_clear() {
        let (cm, travel) = two_rooms();
        let blacklist = Blacklist::default();
        let s = Sampler {
            costmap: &cm,
            travel: &travel,
            blacklist: &blacklist,
        };
        let robot = Pose2::new(1.0, 1.0, 0.0);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let poses = s.local(&robot, 1.5, 50, &mut rng);
        assert_eq!(poses.len(), 50);
        for p in &poses {
            assert!(p.pose.x >= 1.0 - 1e-9, "behind the robot: {:?}", p.pose);
            assert!(p.pose.distance_to(&robot) <= 1.5 + 1e-9);
            assert!(p.travel_m.is_finite());
            let i = cm
                .geometry()
                .index(cm.geometry().cell_of(p.pose.position()))
                .expect("inside");
            assert_eq!(cm.traversal(i), Traversal::Clear);
        }
    }

    #[test]
    fn blacklisted_area_gets_no_sample_and_same_seed_same_samples() {
        let (cm, travel) = two_rooms();
        let mut blacklist = Blacklist::default();
        blacklist.add(Point2::new(1.5, 1.0), 0.6);
        let s = Sampler {
            costmap: &cm,
            travel: &travel,
            blacklist: &blacklist,
        };
        let robot = Pose2::new(1.0, 1.0, 0.0);
        let a = s.local(&robot, 1.5, 20, &mut ChaCha8Rng::seed_from_u64(7));
        let b = s.local(&robot, 1.5, 20, &mut ChaCha8Rng::seed_from_u64(7));
        assert_eq!(a, b);
        assert!(a.iter().all(|p| !blacklist.contains(p.pose.position())));
    }

    #[test]
    fn global_samples_face_their_target_from_the_sensor_distance() {
        let (cm, travel) = two_rooms();
        let g = *cm.geometry();
        // Target: a patch in the middle of the right room.
        let mut mask = vec![false; g.len()];
        for cy in 9..12 {
            for cx in 31..34 {
                mask[g.index([cx, cy]).expect("inside")] = true;
            }
        }
        let regions = components(&g, &mask, 1);
        let targets = [Target {
            region: &regions[0],
            distance_min_m: 0.5,
            distance_max_m: 1.0,
        }];
        let blacklist = Blacklist::default();
        let s = Sampler {
            costmap: &cm,
            travel: &travel,
            blacklist: &blacklist,
        };
        let poses = s.global(&targets, 30, &mut ChaCha8Rng::seed_from_u64(3));
        assert_eq!(poses.len(), 30);
        let center = regions[0].centroid;
        for p in &poses {
            let d = (p.pose.position() - center).norm();
            assert!((0.3..=1.25).contains(&d), "{d}");
            let facing = (center.y - p.pose.y).atan2(center.x - p.pose.x);
            assert!(drivers::wrap_angle(facing - p.pose.theta).abs() < 0.6);
        }
    }
}
