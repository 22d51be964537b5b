//! Picks a start pose for a map that comes without one.

use super::pixels::PixelGrid;
use super::ROBOT_RADIUS_M;

/// Clearance beyond the robot radius, so the robot does not start touching a wall.
const START_MARGIN_M: f64 = 0.1;

pub(crate) const NO_START_REASON: &str =
    "no free spot where the robot (radius 0.25 m + 0.1 m margin) fits; give a start pose";

/// Most candidate pixels given the exact (per-pixel) clearance test before the search gives
/// up: boxes decide most pixels in constant time, and this bounds the rest on a map built to
/// defeat them.
const MAX_EXACT_CHECKS: usize = 100_000;

/// Centre of the free pixel nearest the map centre where the robot disc fits, searching square
/// rings outwards and taking the nearest fitting pixel of the first ring that has one.
pub(crate) fn find_start(pixels: &PixelGrid) -> Option<[f64; 2]> {
    let need = ROBOT_RADIUS_M + START_MARGIN_M;
    let centre = [
        pixels.origin_m[0] + pixels.width as f64 * pixels.resolution_m / 2.0,
        pixels.origin_m[1] + pixels.height as f64 * pixels.resolution_m / 2.0,
    ];
    let c = pixels.pixel_of(centre);
    let integral = pixels.integral();
    // Pixels of the square around the disc (all clear: it fits) and inside it (any solid:
    // it does not), in pixels from the centre pixel.
    let outer = (need / pixels.resolution_m).ceil() as i64;
    let inner = ((need / std::f64::consts::SQRT_2) / pixels.resolution_m).floor() as i64 - 1;
    let mut exact_checks = 0usize;
    let mut fits = |x: i64, y: i64| {
        if pixels.is_solid(x, y) {
            return false;
        }
        if !integral.any_solid(x - outer, y - outer, x + outer, y + outer) {
            return true;
        }
        if inner >= 0 && integral.any_solid(x - inner, y - inner, x + inner, y + inner) {
            return false;
        }
        exact_checks += 1;
        exact_checks <= MAX_EXACT_CHECKS
            && pixels.clearance_m(pixels.pixel_center([x, y]), need) >= need
    };
    let max_ring = pixels.width.max(pixels.height) as i64;
    for ring in 0..=max_ring {
        let mut best: Option<(f64, [f64; 2])> = None;
        for [x, y] in ring_pixels(c, ring) {
            if !fits(x, y) {
                continue;
            }
            let p = pixels.pixel_center([x, y]);
            let d = (p[0] - centre[0]).hypot(p[1] - centre[1]);
            if best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, p));
            }
        }
        if let Some((_, p)) = best {
            return Some(p);
        }
    }
    None
}

/// The pixels at Chebyshev distance `ring` from `c`.
fn ring_pixels(c: [i64; 2], ring: i64) -> impl Iterator<Item = [i64; 2]> {
    let (x0, x1, y0, y1) = (c[0] - ring, c[0] + ring, c[1] - ring, c[1] + ring);
    let rows = (x0..=x1).flat_map(move |x| {
        let bottom = std::iter::once([x, y0]);
        bottom.chain((ring > 0).then_some([x, y1]))
    });
    let cols = (y0 + 1..y1).flat_map(move |y| [[x0, y], [x1, y]]);
    rows.chain(cols)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rings_cover_each_pixel_once() {
        let mut all: Vec<[i64; 2]> = (0..4).flat_map(|r| ring_pixels([0, 0], r)).collect();
        assert_eq!(all.len(), 49);
        all.sort_unstable();
        all.dedup();
        assert_eq!(all.len(), 49);
    }
}
