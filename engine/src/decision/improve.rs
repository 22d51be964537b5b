//! Where to look from to make an object's estimate more certain (paper, section 4, last
//! paragraph): viewing positions along the small axis of its uncertainty ellipse.
//!
//! Why the small axis: a range-bearing measurement is precise across the line of sight
//! (bearing) and imprecise along it (range, from the image scale). Looking along the ellipse's
//! small axis puts the precise direction on its long axis, which is the one to shrink.

use drivers::{CameraSpec, Pose2};
use nalgebra::{Point2, Rotation2, Vector2};
use serde::{Deserialize, Serialize};

use crate::map::grid::OccupancyGrid;
use crate::objects::sight::line_of_sight_free;
use crate::objects::Track;
use crate::planning::costmap::{Costmap, Traversal};
use crate::planning::travel::TravelMap;

/// Tuning of the uncertainty-reduction phase.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ImprovementParams {
    /// Run the phase after exploration.
    pub enabled: bool,
    /// An object whose 95 % ellipse has a semi-major axis above this is uncertain.
    pub max_semi_major_m: f64,
    /// An object with fewer detections than this is uncertain whatever its ellipse: a single
    /// detection may be a false one.
    pub min_hits: u32,
    /// Visits per object at most.
    pub max_visits: u32,
    /// Distances from the object at which viewing positions are tried (clipped to the
    /// camera's perception band).
    pub view_distances_m: [f64; 4],
    /// Directions tried around each end of the small axis, in tiers: the closest pose of the
    /// first tier that has any wins, so the small axis is preferred and the other directions
    /// are a fallback (an object seen along a narrow corridor has its small axis across it).
    pub view_offsets_rad: [[f64; 2]; 5],
    /// Images to wait for, once the head is on the object, before deciding.
    pub look_images: u32,
    /// Longest look, whatever arrives.
    pub look_timeout_s: f64,
    /// A track whose probability of being an object (`ObjectMap::existence_probability`) is
    /// below this is removed when the phase starts, on the way and after each look: the
    /// camera has looked where it should be, in images where the recogniser finds objects,
    /// and not seen it.
    pub disprove_below_p: f64,
    /// At the end of the phase, remove tracks that still have fewer than `min_hits`
    /// detections: a sighting that could not be confirmed is not put on the map.
    pub drop_unconfirmed: bool,
}

impl Default for ImprovementParams {
    fn default() -> Self {
        let deg = std::f64::consts::PI / 180.0;
        Self {
            enabled: true,
            max_semi_major_m: 0.05,
            min_hits: 3,
            max_visits: 2,
            view_distances_m: [0.9, 1.4, 2.0, 2.6],
            view_offsets_rad: [
                [0.0, 0.0],
                [20.0 * deg, -20.0 * deg],
                [40.0 * deg, -40.0 * deg],
                [60.0 * deg, -60.0 * deg],
                [80.0 * deg, -80.0 * deg],
            ],
            look_images: 4,
            look_timeout_s: 8.0,
            disprove_below_p: 0.02,
            drop_unconfirmed: true,
        }
    }
}

impl ImprovementParams {
    pub fn validate(&self) -> Result<(), String> {
        let finite_pos = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!(
                    "improvement.{name} must be positive and finite, got {v}"
                ))
            }
        };
        finite_pos("max_semi_major_m", self.max_semi_major_m)?;
        finite_pos("look_timeout_s", self.look_timeout_s)?;
        if !(0.0..1.0).contains(&self.disprove_below_p) {
            return Err(format!(
                "improvement.disprove_below_p must be in [0, 1), got {}",
                self.disprove_below_p
            ));
        }
        for d in self.view_distances_m {
            finite_pos("view_distances_m", d)?;
        }
        if let Some(o) = self
            .view_offsets_rad
            .iter()
            .flatten()
            .find(|o| !o.is_finite())
        {
            return Err(format!(
                "improvement.view_offsets_rad must be finite, got {o}"
            ));
        }
        if self.look_images == 0 {
            return Err("improvement.look_images must be at least 1".into());
        }
        Ok(())
    }

    /// Whether the images already disprove a track that exists with `existence_probability`.
    pub fn is_disproved(&self, existence_probability: f64) -> bool {
        existence_probability < self.disprove_below_p
    }

    /// Whether a track needs another look.
    pub fn is_uncertain(&self, track: &Track) -> bool {
        track.visits < self.max_visits && self.needs_look(track)
    }

    /// Whether more images would still tell something: too few detections to believe, or an
    /// ellipse too wide (whatever the visits so far).
    pub fn needs_look(&self, track: &Track) -> bool {
        // The operator confirmed it: nothing to look for.
        !track.confirmed
            && (track.hits < self.min_hits
                || track.map_ellipse().semi_major_m > self.max_semi_major_m)
    }
}

/// The line of sight to an object is checked up to this far short of it: its own cells are
/// occupied on the map.
pub const SIGHT_STOP_SHORT_M: f64 = 0.4;

/// The distances an object is looked at from: the perception band off its edges, where even
/// a good recogniser misses objects now and then.
pub fn viewing_band_m(camera: &CameraSpec) -> (f64, f64) {
    (
        camera.perception_min_m + 0.15,
        camera.perception_max_m - 0.25,
    )
}

/// A reachable pose that looks at an object, and the travel to it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewingPose {
    pub pose: Pose2,
    pub travel_m: f64,
}

/// The map a viewing pose must fit: where the robot can stand, how far it travels there, and
/// what blocks the camera.
#[derive(Debug, Clone, Copy)]
pub struct ViewingMap<'a> {
    pub grid: &'a OccupancyGrid,
    pub costmap: &'a Costmap,
    pub travel: &'a TravelMap,
}

/// The reachable viewing pose closest by travel: along either end of the ellipse's small axis
/// (or, failing that, tier by tier, directions farther from it), at the configured distances
/// within the perception band, standing on clear cells, with a free line of sight to the
/// object on the map, facing it.
pub fn closest_viewing_pose(
    track: &Track,
    params: &ImprovementParams,
    camera: &CameraSpec,
    map: ViewingMap<'_>,
) -> Option<ViewingPose> {
    let minor = track.map_ellipse().minor_axis();
    let minor = Vector2::new(minor[0], minor[1]);
    let band_m = viewing_band_m(camera);
    params.view_offsets_rad.iter().find_map(|tier| {
        let directions = [1.0, -1.0]
            .into_iter()
            .flat_map(|end| tier.map(|offset| Rotation2::new(offset) * (minor * end)));
        closest_along(
            track.mean(),
            directions,
            &params.view_distances_m,
            band_m,
            map,
        )
    })
}

/// The closest by travel of the poses at `distances_m` (within `band_m`) from `center` along
/// `directions`, facing `center`.
fn closest_along(
    center: Point2<f64>,
    directions: impl Iterator<Item = Vector2<f64>>,
    distances_m: &[f64],
    (lo, hi): (f64, f64),
    map: ViewingMap<'_>,
) -> Option<ViewingPose> {
    let g = *map.costmap.geometry();
    let mut best: Option<ViewingPose> = None;
    for direction in directions {
        for &d in distances_m {
            if !(lo..=hi).contains(&d) {
                continue;
            }
            let at: Point2<f64> = center + direction * d;
            let Some(index) = g.index(g.cell_of(at)) else {
                continue;
            };
            if map.costmap.traversal(index) != Traversal::Clear {
                continue;
            }
            let Some(travel_m) = map.travel.cost_to(at) else {
                continue;
            };
            if best.is_some_and(|b| b.travel_m <= travel_m)
                || !line_of_sight_free(map.grid, at, center, SIGHT_STOP_SHORT_M)
            {
                continue;
            }
            let theta = (center.y - at.y).atan2(center.x - at.x);
            best = Some(ViewingPose {
                pose: Pose2::new(at.x, at.y, theta),
                travel_m,
            });
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::objects::kalman::{measurement_in_world, PositionFilter};
    use crate::planning::costmap::CostmapParams;
    use crate::testgrid::TestGrid;

    fn open_room() -> OccupancyGrid {
        // 8 x 8 m at 0.1 m, walls around.
        TestGrid::walled_square(0.1, 78).to_occupancy()
    }

    fn track_seen_from_west() -> Track {
        let m = measurement_in_world(Point2::new(2.0, 4.0), 0.0, 2.0, 0.1, 0.01);
        Track {
            id: 1,
            label: "chair".into(),
            filter: PositionFilter::from_measurement(&m),
            frame_covariance: nalgebra::Matrix2::zeros(),
            hits: 1,
            misses_by_bin: crate::objects::MissesByBin::default(),
            first_seen_s: 0.0,
            last_seen_s: 0.0,
            best_confidence: 0.8,
            image: None,
            visits: 0,
            confirmed: false,
        }
    }

    #[test]
    fn viewing_poses_lie_on_the_small_axis_and_face_the_object() {
        let grid = open_room();
        let costmap = Costmap::build(&grid, CostmapParams::for_robot(0.25));
        let robot = Point2::new(4.0, 1.5);
        let travel = TravelMap::compute(&costmap, robot);
        let track = track_seen_from_west();
        let params = ImprovementParams::default();
        let camera = drivers::RobotSpec::default().camera;
        let map = ViewingMap {
            grid: &grid,
            costmap: &costmap,
            travel: &travel,
        };
        let v = closest_viewing_pose(&track, &params, &camera, map).expect("a viewing pose");
        // Long axis along x (seen from the west), so the view comes from the south, the end
        // nearer the robot, and looks north.
        let from_object = v.pose.position() - track.mean();
        assert!(from_object.y < 0.0, "{v:?}");
        assert!(from_object.x.abs() < from_object.y.abs(), "{v:?}");
        assert!((v.pose.theta - std::f64::consts::FRAC_PI_2).abs() < 0.8);
        let d = from_object.norm();
        assert!(d >= camera.perception_min_m && d <= camera.perception_max_m);
        assert!(v.travel_m > 0.0);
    }

    #[test]
    fn uncertain_means_a_wide_ellipse_or_few_hits_and_not_visited_too_often() {
        let params = ImprovementParams::default();
        let mut t = track_seen_from_west();
        assert!(params.is_uncertain(&t));
        t.hits = 10;
        assert!(
            params.is_uncertain(&t),
            "0.1 m range sigma: semi-major 0.24 m"
        );
        t.filter.covariance = nalgebra::Matrix2::identity() * 1e-4;
        assert!(!params.is_uncertain(&t));
        // The map frame's own uncertainty is no reason to come back: looking again cannot
        // shrink it.
        t.frame_covariance = nalgebra::Matrix2::identity() * 0.05_f64.powi(2);
        assert!(t.ellipse().semi_major_m > params.max_semi_major_m);
        assert!(!params.is_uncertain(&t));
        t.hits = 1;
        t.visits = params.max_visits;
        assert!(!params.is_uncertain(&t));
    }

    #[test]
    fn validation_names_the_field() {
        let bad = ImprovementParams {
            max_semi_major_m: f64::NAN,
            ..ImprovementParams::default()
        };
        assert!(bad
            .validate()
            .unwrap_err()
            .contains("improvement.max_semi_major_m"));
        assert!(ImprovementParams::default().validate().is_ok());
    }
}
