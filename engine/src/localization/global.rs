//! Finding the robot on a known map from one scan ("start a new mission on a known map",
//! docs/saved-state.md): a global search over the map's free space, then the scan matcher
//! at the best few, and a verdict. Every free cell on a lattice of `step_m`, at every
//! heading `angle_step_rad` apart, is scored by the mean of the coarse likelihood field at
//! the scan's points (the correlative matcher's score); the best poses that are apart from
//! each other are refined by [`ScanMatcher`] and judged by the fraction of the scan's points
//! that land on a wall. A best match below `min_hit_fraction` is refused as no match; a
//! second one elsewhere (further than `distinct_m` or `distinct_rad`) that scores within
//! `ambiguity_margin` of it is refused as ambiguous: a symmetric building, or a scan that sees
//! only a corridor, cannot say where the robot is, and a wrong guess would ruin the map.

use drivers::{LaserScan, Pose2};
use nalgebra::Point2;

use super::field::LikelihoodField;
use super::matcher::ScanMatcher;
use super::points::scan_points;
use super::walls;
use super::LocalizationParams;
use crate::map::grid::{Occupancy, OccupancyGrid};

/// Settings of the global search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GlobalParams {
    /// Lattice of positions tried, metres.
    pub step_m: f64,
    /// Headings tried, radians apart.
    pub angle_step_rad: f64,
    /// Poses refined at most (the best distinct ones of the search).
    pub refine: usize,
    /// A refined match needs at least this fraction of the scan's points on a wall.
    pub min_hit_fraction: f64,
    /// A second match elsewhere within this much hit fraction of the best: ambiguous.
    pub ambiguity_margin: f64,
    pub distinct_m: f64,
    pub distinct_rad: f64,
    /// Positions tried at most (the lattice is coarsened beyond), to bound the search on a
    /// huge map.
    pub max_positions: usize,
}

impl Default for GlobalParams {
    fn default() -> Self {
        Self {
            step_m: 0.2,
            angle_step_rad: 2.0_f64.to_radians(),
            refine: 24,
            min_hit_fraction: 0.8,
            ambiguity_margin: 0.05,
            distinct_m: 1.0,
            distinct_rad: 0.5,
            max_positions: 200_000,
        }
    }
}

/// Where the scan was taken, and how well it fits there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GlobalMatch {
    pub pose: Pose2,
    pub hit_fraction: f64,
    /// The best match elsewhere, if any was found, and its hit fraction.
    pub runner_up: Option<(Pose2, f64)>,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GlobalError {
    #[error("the map has no free space to stand in")]
    NoFreeSpace,
    #[error("the scan has {points} usable points, at least {min} are needed")]
    TooFewPoints { points: usize, min: usize },
    #[error("no place on the map fits the scan (best: {best_fraction:.2} of its points on a wall at ({:.2}, {:.2}, {:.2}), at least {min:.2} needed)", best.x, best.y, best.theta)]
    NoMatch {
        best: Pose2,
        best_fraction: f64,
        min: f64,
    },
    #[error("the scan fits two places: ({:.2}, {:.2}, {:.2}) with {fa:.2} of its points on a wall and ({:.2}, {:.2}, {:.2}) with {fb:.2}", a.x, a.y, a.theta, b.x, b.y, b.theta)]
    Ambiguous {
        a: Pose2,
        fa: f64,
        b: Pose2,
        fb: f64,
    },
}

/// Finds where `scan` was taken on `grid` (poses in the grid's frame).
pub fn locate(
    grid: &OccupancyGrid,
    scan: &LaserScan,
    localization: &LocalizationParams,
    params: &GlobalParams,
) -> Result<GlobalMatch, GlobalError> {
    let points = scan_points(scan, localization.max_range_m, localization.max_points);
    if points.len() < localization.min_points {
        return Err(GlobalError::TooFewPoints {
            points: points.len(),
            min: localization.min_points,
        });
    }
    let g = *grid.geometry();
    let res = g.resolution_m;
    let free: Vec<usize> = (0..g.len())
        .filter(|&i| grid.state_at_index(i) == Occupancy::Free)
        .collect();
    if free.is_empty() {
        return Err(GlobalError::NoFreeSpace);
    }
    // The coarse field over the whole map, as the matcher builds its window's.
    let [x0, y0] = g.origin_m();
    let reach = points.iter().map(|p| p[0].hypot(p[1])).fold(0.0, f64::max);
    let (lo, hi) = (
        Point2::new(x0 - reach, y0 - reach),
        Point2::new(
            x0 + g.width as f64 * res + reach,
            y0 + g.height as f64 * res + reach,
        ),
    );
    let sigma_coarse = localization.sigma_cells * res * localization.coarse_scale.max(1) as f64;
    let mut wall_points = Vec::new();
    walls::gather(grid, lo, hi, &mut wall_points);
    let mut field = LikelihoodField::default();
    let coarse_res = res * localization.coarse_scale.max(1) as f64;
    field.rebuild(true, &wall_points, res, coarse_res, sigma_coarse, lo, hi);

    // Lattice positions: free cells, every `step` cells, coarsened to bound the count.
    let mut step = (params.step_m / res).round().max(1.0) as usize;
    while free.len() / (step * step) > params.max_positions {
        step *= 2;
    }
    let positions: Vec<Point2<f64>> = free
        .iter()
        .map(|&i| g.cell_at(i))
        .filter(|c| c[0].rem_euclid(step as i64) == 0 && c[1].rem_euclid(step as i64) == 0)
        .map(|c| g.center_of(c))
        .collect();
    let n_angles = (std::f64::consts::TAU / params.angle_step_rad.max(1e-3)).ceil() as usize;
    let mut scored: Vec<(f64, Pose2)> = Vec::with_capacity(positions.len() * n_angles);
    let mut rotated = vec![[0.0; 2]; points.len()];
    let inv_n = 1.0 / points.len() as f64;
    for k in 0..n_angles {
        let theta = k as f64 * std::f64::consts::TAU / n_angles as f64;
        let (s, c) = theta.sin_cos();
        for (r, p) in rotated.iter_mut().zip(&points) {
            *r = [c * p[0] - s * p[1], s * p[0] + c * p[1]];
        }
        for at in &positions {
            let sum: f64 = rotated
                .iter()
                .map(|r| field.nearest(at.x + r[0], at.y + r[1]))
                .sum();
            scored.push((
                sum * inv_n,
                Pose2::new(at.x, at.y, drivers::wrap_angle(theta)),
            ));
        }
    }
    // Best first; ties by position and heading, so that the result does not depend on the
    // sort's stability.
    scored.sort_by(|a, b| {
        b.0.total_cmp(&a.0)
            .then(a.1.x.total_cmp(&b.1.x))
            .then(a.1.y.total_cmp(&b.1.y))
            .then(a.1.theta.total_cmp(&b.1.theta))
    });
    let apart = |a: &Pose2, b: &Pose2| {
        a.distance_to(b) > params.distinct_m
            || drivers::wrap_angle(a.theta - b.theta).abs() > params.distinct_rad
    };
    let mut seeds: Vec<Pose2> = Vec::new();
    for (_, pose) in &scored {
        if seeds.len() >= params.refine {
            break;
        }
        if seeds.iter().all(|s| apart(s, pose)) {
            seeds.push(*pose);
        }
    }
    // Each seed refined by the scan matcher, with a window that covers the lattice's step.
    let local = LocalizationParams {
        search_xy_m: (step as f64 * res).max(localization.search_xy_m),
        search_theta_rad: params.angle_step_rad.max(localization.search_theta_rad),
        min_hit_fraction: 0.0,
        max_anisotropy: f64::INFINITY,
        ..*localization
    };
    let mut matcher = ScanMatcher::default();
    let mut refined: Vec<(f64, Pose2)> = seeds
        .iter()
        .filter_map(|seed| {
            let m = matcher
                .match_points(
                    &local,
                    grid,
                    &points,
                    seed,
                    [local.search_xy_m, local.search_theta_rad],
                )
                .ok()?;
            Some((on_walls(&field, &points, &m.pose), m.pose))
        })
        .collect();
    refined.sort_by(|a, b| b.0.total_cmp(&a.0));
    let Some(&(best_fraction, best)) = refined.first() else {
        return Err(GlobalError::NoMatch {
            best: seeds.first().copied().unwrap_or_default(),
            best_fraction: 0.0,
            min: params.min_hit_fraction,
        });
    };
    let runner_up = refined.iter().find(|(_, p)| apart(p, &best)).copied();
    if best_fraction < params.min_hit_fraction {
        return Err(GlobalError::NoMatch {
            best,
            best_fraction,
            min: params.min_hit_fraction,
        });
    }
    if let Some((fb, b)) = runner_up {
        if fb >= best_fraction - params.ambiguity_margin {
            return Err(GlobalError::Ambiguous {
                a: best,
                fa: best_fraction,
                b,
                fb,
            });
        }
    }
    Ok(GlobalMatch {
        pose: best,
        hit_fraction: best_fraction,
        runner_up: runner_up.map(|(f, p)| (p, f)),
    })
}

/// A field value above this is a point within about one coarse sigma of a wall.
const ON_WALL_VALUE: f64 = 0.5;

/// The fraction of all `points` (not only those on the known map: a pose that puts half the
/// scan outside the map must not score as one that explains all of it) that land on a wall
/// with the robot at `pose`.
fn on_walls(field: &LikelihoodField, points: &[[f64; 2]], pose: &Pose2) -> f64 {
    let (s, c) = pose.theta.sin_cos();
    let on = points
        .iter()
        .filter(|p| {
            let (x, y) = (pose.x + c * p[0] - s * p[1], pose.y + s * p[0] + c * p[1]);
            field.nearest(x, y) > ON_WALL_VALUE
        })
        .count();
    on as f64 / points.len().max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testgrid::TestGrid;

    /// A 180° scan of 181 beams from `pose`, ray-marched to the first occupied cell.
    fn scan_from(grid: &OccupancyGrid, pose: &Pose2) -> LaserScan {
        let g = *grid.geometry();
        let ranges_m = (0..181)
            .map(|i| {
                let a = pose.theta - std::f64::consts::FRAC_PI_2 + (i as f64).to_radians();
                let mut r = 0.0;
                while r < 8.0 {
                    let p = Point2::new(pose.x + r * a.cos(), pose.y + r * a.sin());
                    if grid.state(g.cell_of(p)) == Occupancy::Occupied {
                        return r as f32;
                    }
                    r += 0.01;
                }
                f32::INFINITY
            })
            .collect();
        LaserScan {
            stamp_s: 0.0,
            pose_in_odom: *pose,
            laser_in_robot: Pose2::default(),
            angle_min_rad: -std::f64::consts::FRAC_PI_2,
            angle_increment_rad: 1.0_f64.to_radians(),
            range_min_m: 0.05,
            range_max_m: 8.0,
            ranges_m,
        }
    }

    /// An L-shaped room: no symmetry, so one place fits.
    fn l_room() -> OccupancyGrid {
        let mut rows = Vec::new();
        for y in 0..60 {
            let row: String = (0..80)
                .map(|x| {
                    let wall = x == 0
                        || y == 0
                        || x == 79
                        || y == 59
                        || (x >= 50 && y >= 30 && (x == 50 || y == 30));
                    let outside = x > 50 && y > 30;
                    if outside {
                        '?'
                    } else if wall {
                        '#'
                    } else {
                        '.'
                    }
                })
                .collect();
            rows.push(row);
        }
        let refs: Vec<&str> = rows.iter().map(String::as_str).collect();
        TestGrid::from_ascii(0.05, &refs).to_occupancy()
    }

    #[test]
    fn a_scan_in_an_asymmetric_room_is_found_where_it_was_taken() {
        let grid = l_room();
        let truth = Pose2::new(1.2, 0.9, 0.7);
        let scan = scan_from(&grid, &truth);
        let m = locate(
            &grid,
            &scan,
            &LocalizationParams::default(),
            &GlobalParams::default(),
        )
        .expect("found");
        assert!(m.pose.distance_to(&truth) < 0.1, "{m:?}");
        assert!(
            drivers::wrap_angle(m.pose.theta - truth.theta).abs() < 0.05,
            "{m:?}"
        );
    }

    #[test]
    fn a_scan_in_a_symmetric_room_is_refused_as_ambiguous() {
        // A plain rectangle: the scan fits where it was taken and turned by half a turn
        // about the room's centre.
        let rows: Vec<String> = (0..40)
            .map(|y| {
                (0..60)
                    .map(|x| {
                        if x == 0 || y == 0 || x == 59 || y == 39 {
                            '#'
                        } else {
                            '.'
                        }
                    })
                    .collect()
            })
            .collect();
        let refs: Vec<&str> = rows.iter().map(String::as_str).collect();
        let grid = TestGrid::from_ascii(0.05, &refs).to_occupancy();
        let scan = scan_from(&grid, &Pose2::new(0.8, 0.6, 0.3));
        let e = locate(
            &grid,
            &scan,
            &LocalizationParams::default(),
            &GlobalParams::default(),
        )
        .expect_err("ambiguous");
        assert!(matches!(e, GlobalError::Ambiguous { .. }), "{e}");
    }
}
