//! Submaps: occupancy grids in the local SLAM frame, each built from a run of consecutive
//! keyframes. Two are active at a time; a keyframe goes into both, and scans are matched
//! against the older (fuller) one, so the matcher always sees at least `N` keyframes of map.
//! A submap is finished after `2N` keyframes: from then on it never changes, and only
//! finished submaps are searched for loop closures. Their precomputed levels
//! (`multires.rs`) are kept for the most recently used few.

use drivers::{LaserScan, Pose2};

use super::multires::Precomputed;
use crate::map::geometry::GrowthRefused;
use crate::map::grid::{OccupancyGrid, OccupancyParams};

#[derive(Debug, Clone)]
pub struct Submap {
    /// The submap's map, in the local SLAM frame.
    pub grid: OccupancyGrid,
    /// The node of its first keyframe: the submap moves with that node in the graph.
    pub anchor: usize,
    pub anchor_in_local: Pose2,
    pub keyframes: usize,
    /// The latest node inserted.
    pub last_node: usize,
    pub finished: bool,
    /// Path length between its keyframes, local frame.
    pub travel_m: f64,
    last_in_local: Pose2,
    sum_xy_local: [f64; 2],
}

impl Submap {
    /// Mean position of its keyframes in the local frame.
    pub fn centre_in_local(&self) -> [f64; 2] {
        let n = self.keyframes.max(1) as f64;
        [self.sum_xy_local[0] / n, self.sum_xy_local[1] / n]
    }
}

#[derive(Debug, Clone)]
pub struct Submaps {
    keyframes_per_submap: usize,
    travel_per_submap_m: f64,
    grid_params: OccupancyParams,
    all: Vec<Submap>,
    /// (submap, precomputed), most recently used last.
    cache: Vec<(usize, Precomputed)>,
    cache_len: usize,
    levels: usize,
}

impl Submaps {
    /// A new submap starts once the newest has `travel_per_submap_m` of path or
    /// `keyframes_per_submap` keyframes, whichever comes first; a submap is finished at
    /// twice either.
    pub fn new(
        grid_params: OccupancyParams,
        travel_per_submap_m: f64,
        keyframes_per_submap: usize,
        levels: usize,
        cache_len: usize,
    ) -> Self {
        Self {
            keyframes_per_submap: keyframes_per_submap.max(1),
            travel_per_submap_m,
            grid_params,
            all: Vec::new(),
            cache: Vec::new(),
            cache_len: cache_len.max(1),
            levels,
        }
    }

    pub fn all(&self) -> &[Submap] {
        &self.all
    }

    /// The oldest submap still active (scans go into it and the newer one).
    pub fn oldest_active(&self) -> Option<usize> {
        self.all.iter().position(|s| !s.finished)
    }

    /// The grid scans are matched against: the oldest active submap, with its version
    /// (which submap, and how many keyframes it holds in steps of `refresh_keyframes`). The
    /// matcher rebuilds its fields only when the version changes, so it matches against the
    /// submap as it was up to `refresh_keyframes - 1` keyframes ago: the older active submap
    /// holds at least `N` keyframes of walls, which the last few hardly change, while
    /// rebuilding the fields for every keyframe was a third of a log replay's time.
    pub fn matching_grid(&self, refresh_keyframes: usize) -> Option<(&OccupancyGrid, u64)> {
        let step = refresh_keyframes.max(1);
        self.all
            .iter()
            .enumerate()
            .find(|(_, s)| !s.finished)
            .map(|(id, s)| (&s.grid, ((id as u64) << 32) | (s.keyframes / step) as u64))
    }

    /// Inserts keyframe `node`, taken at `pose_in_local`, into the active submaps (starting
    /// one if due). A scan the grid cannot grow to hold is refused by every submap.
    pub fn insert(
        &mut self,
        node: usize,
        pose_in_local: &Pose2,
        scan: &LaserScan,
    ) -> Result<(), GrowthRefused> {
        let (n, travel_m) = (self.keyframes_per_submap, self.travel_per_submap_m);
        let start = match self.all.last() {
            None => true,
            Some(newest) => newest.keyframes >= n || newest.travel_m >= travel_m,
        };
        if start {
            self.all.push(Submap {
                grid: OccupancyGrid::new(self.grid_params),
                anchor: node,
                anchor_in_local: *pose_in_local,
                keyframes: 0,
                last_node: node,
                finished: false,
                travel_m: 0.0,
                last_in_local: *pose_in_local,
                sum_xy_local: [0.0; 2],
            });
        }
        let mut refused = None;
        for submap in self.all.iter_mut().filter(|s| !s.finished) {
            if let Err(e) = submap.grid.integrate_scan(scan, pose_in_local) {
                refused = Some(e);
                continue;
            }
            submap.keyframes += 1;
            submap.travel_m += submap.last_in_local.distance_to(pose_in_local);
            submap.last_in_local = *pose_in_local;
            submap.last_node = node;
            submap.sum_xy_local[0] += pose_in_local.x;
            submap.sum_xy_local[1] += pose_in_local.y;
            if submap.keyframes >= 2 * n || submap.travel_m >= 2.0 * travel_m {
                submap.finished = true;
            }
        }
        match refused {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    /// The precomputed levels of finished submap `id` (computed on first use, then cached).
    pub fn precomputed(&mut self, id: usize) -> Option<&Precomputed> {
        let submap = self.all.get(id)?;
        if !submap.finished {
            return None;
        }
        match self.cache.iter().position(|(s, _)| *s == id) {
            Some(at) => {
                let entry = self.cache.remove(at);
                self.cache.push(entry);
            }
            None => {
                if self.cache.len() >= self.cache_len {
                    self.cache.remove(0);
                }
                self.cache
                    .push((id, Precomputed::new(&submap.grid, self.levels)));
            }
        }
        self.cache.last().map(|(_, p)| p)
    }
}
