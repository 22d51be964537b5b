//! The simulator's geometry: wall segments in a parry2d [`Bvh`] (keeps ray casts and contact
//! queries logarithmic in the wall count; willow has ~20k segments) plus object discs.
//! Segments themselves are tested exactly, in f64. Walls have the world's thickness: each is
//! the capsule of points within half of it from its segment, so beams end on the near face and
//! the robot stops at the face.

use parry2d::bounding_volume::Aabb;
use parry2d::math::Vector;
use parry2d::partitioning::{Bvh, BvhBuildStrategy, BvhNode};

use crate::world::geometry::{point_segment_distance, ray_capsule, ray_circle};
use crate::world::World;

/// A cylinder on the floor, seen from above.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Disc {
    pub center: [f64; 2],
    pub radius_m: f64,
}

pub(crate) struct Scene {
    /// Exact wall segments, indexed like the polyline's segments.
    walls: Vec<[[f64; 2]; 2]>,
    /// Half the walls' thickness, metres (0: bare segments).
    half_thickness_m: f64,
    /// parry BVH over the walls' boxes (grown by the half thickness), leaf `i` = `walls[i]`;
    /// `None` when there are no walls.
    bvh: Option<Bvh>,
    discs: Vec<Disc>,
}

impl std::fmt::Debug for Scene {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Scene")
            .field("walls", &self.walls.len())
            .field("discs", &self.discs.len())
            .finish()
    }
}

fn v(p: [f64; 2]) -> Vector {
    Vector::new(p[0] as f32, p[1] as f32)
}

/// Long walls are cut into pieces of at most this length: a diagonal wall's bounding box grows
/// with the square of its length, and loose boxes make every ray visit more of the tree.
const MAX_PIECE_M: f64 = 2.0;

fn split_long(walls: &[[[f64; 2]; 2]]) -> Vec<[[f64; 2]; 2]> {
    let mut out = Vec::with_capacity(walls.len());
    for &[a, b] in walls {
        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
        let pieces = (len / MAX_PIECE_M).ceil().clamp(1.0, 1e6) as usize;
        let at = |k: usize| {
            let f = k as f64 / pieces as f64;
            [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])]
        };
        out.extend((0..pieces).map(|k| [at(k), at(k + 1)]));
    }
    out
}

impl Scene {
    pub fn new(world: &World) -> Self {
        let walls = split_long(&world.walls);
        let half_thickness_m = world.wall_half_thickness_m();
        let grow = Vector::splat(half_thickness_m as f32);
        let bvh = (!walls.is_empty()).then(|| {
            let boxes = walls.iter().map(|s| {
                let (a, b) = (v(s[0]), v(s[1]));
                Aabb::new(a.min(b) - grow, a.max(b) + grow)
            });
            Bvh::from_iter(BvhBuildStrategy::Binned, boxes.enumerate())
        });
        let discs = world
            .objects
            .iter()
            .map(|o| Disc {
                center: [o.x, o.y],
                radius_m: o.radius,
            })
            .collect();
        Self {
            walls,
            half_thickness_m,
            bvh,
            discs,
        }
    }

    pub fn discs(&self) -> &[Disc] {
        &self.discs
    }

    /// Distance along a unit-length ray to the first wall or listed disc, if within `max_m`.
    /// `discs` are indices into [`Scene::discs`] (callers pre-select the ones in range).
    pub fn cast_ray(
        &self,
        origin: [f64; 2],
        dir: [f64; 2],
        max_m: f64,
        discs: &[usize],
    ) -> Option<f64> {
        let wall = self.cast_walls(origin, dir, max_m);
        let disc = discs
            .iter()
            .filter_map(|&i| {
                let d = self.discs.get(i)?;
                ray_circle(origin, dir, d.center, d.radius_m)
            })
            .fold(None, |best: Option<f64>, t| {
                Some(best.map_or(t, |b| b.min(t)))
            });
        match (wall, disc) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
        .filter(|&t| t <= max_m)
    }

    /// Nearest wall along the ray: parry's BVH, traversed nearest box first, with a slab test
    /// that needs no division per node (this is the simulator's hot loop), and exact f64
    /// intersections with the candidate segments.
    fn cast_walls(&self, origin: [f64; 2], dir: [f64; 2], max_m: f64) -> Option<f64> {
        let bvh = self.bvh.as_ref()?;
        // A zero component would give 0 * inf = NaN in the slab test; a huge finite inverse works.
        let inv = |d: f64| {
            1.0 / if d.abs() < 1e-12 {
                1e-12_f64.copysign(d)
            } else {
                d
            } as f32
        };
        let (o, inv) = (v(origin), Vector::new(inv(dir[0]), inv(dir[1])));
        // Boxes are f32; pad the bound so rounding cannot cull the true hit.
        let pad = 1e-3_f32;
        let entry = |node: &BvhNode, best: f32| {
            let t1 = (node.mins() - Vector::splat(pad) - o) * inv;
            let t2 = (node.maxs() + Vector::splat(pad) - o) * inv;
            let near = t1.min(t2).max_element().max(0.0);
            let far = t1.max(t2).min_element().min(best);
            if near <= far {
                near
            } else {
                f32::MAX
            }
        };
        let half = self.half_thickness_m;
        let hit = bvh.find_best(max_m as f32 + pad, entry, |leaf, _| {
            let s = self.walls.get(leaf as usize)?;
            ray_capsule(origin, dir, s[0], s[1], half).map(|t| t as f32)
        });
        let (leaf, _) = hit?;
        let s = self.walls.get(leaf as usize)?;
        ray_capsule(origin, dir, s[0], s[1], half).filter(|&t| t <= max_m)
    }

    /// Distance from `p` to the nearest wall face or disc surface, capped at `max_m`
    /// (negative inside a wall or disc).
    pub fn clearance_m(&self, p: [f64; 2], max_m: f64) -> f64 {
        let mut best = max_m;
        let half = self.half_thickness_m;
        if let Some(bvh) = &self.bvh {
            let pad = (max_m + half) as f32 + 1e-3;
            let aabb = Aabb::new(
                Vector::new(p[0] as f32 - pad, p[1] as f32 - pad),
                Vector::new(p[0] as f32 + pad, p[1] as f32 + pad),
            );
            for i in bvh.intersect_aabb(&aabb) {
                if let Some(s) = self.walls.get(i as usize) {
                    best = best.min(point_segment_distance(p, s[0], s[1]) - half);
                }
            }
        }
        for d in &self.discs {
            best = best.min((p[0] - d.center[0]).hypot(p[1] - d.center[1]) - d.radius_m);
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::geometry::ray_capsule;
    use rand::{Rng, SeedableRng};

    /// The BVH ray cast must find the same nearest wall as trying every wall.
    #[test]
    fn bvh_ray_cast_matches_brute_force_on_willow() {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/maps/willow.json");
        matches_brute_force(&World::load(&path, None).unwrap());
    }

    /// The same with thick walls (the BVH's boxes grown by the half thickness).
    #[test]
    fn bvh_ray_cast_matches_brute_force_with_thick_walls() {
        let mut world = World::builtin("office").unwrap().unwrap();
        for thickness_m in [0.1, 0.4] {
            world.wall_thickness_m = thickness_m;
            matches_brute_force(&world);
        }
    }

    fn matches_brute_force(world: &World) {
        let scene = Scene::new(world);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let (lo, hi) = world.bounds();
        let mut mismatches = Vec::new();
        for _ in 0..3000 {
            let o = [
                rng.random_range(lo[0]..hi[0]),
                rng.random_range(lo[1]..hi[1]),
            ];
            let a: f64 = rng.random_range(-3.2..3.2);
            let dir = [a.cos(), a.sin()];
            let brute = scene
                .walls
                .iter()
                .filter_map(|s| ray_capsule(o, dir, s[0], s[1], scene.half_thickness_m))
                .filter(|&t| t <= 8.0)
                .fold(None, |b: Option<f64>, t| Some(b.map_or(t, |b| b.min(t))));
            let fast = scene.cast_walls(o, dir, 8.0);
            let same = match (brute, fast) {
                (Some(x), Some(y)) => (x - y).abs() < 1e-6,
                (None, None) => true,
                _ => false,
            };
            if !same {
                mismatches.push((o, a, brute, fast));
            }
        }
        assert!(
            mismatches.is_empty(),
            "{} mismatches, e.g. {:?}",
            mismatches.len(),
            &mismatches[..mismatches.len().min(3)]
        );
    }
}
