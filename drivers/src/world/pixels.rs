//! The solid-pixel grid of a map world: what the map image says is not floor.

/// Map pixels in world orientation: row 0 is the bottom row (lowest y), unlike the image.
/// Pixels outside the grid count as solid, so a map is always closed.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PixelGrid {
    pub resolution_m: f64,
    /// World position of the lower-left corner of pixel (0, 0).
    pub origin_m: [f64; 2],
    pub width: usize,
    pub height: usize,
    /// Row-major, `true` = occupied or unknown.
    pub solid: Vec<bool>,
}

impl PixelGrid {
    pub fn is_solid(&self, x: i64, y: i64) -> bool {
        if x < 0 || y < 0 || x as usize >= self.width || y as usize >= self.height {
            return true;
        }
        self.solid[y as usize * self.width + x as usize]
    }

    /// Pixel containing a world point (may be outside the grid).
    pub fn pixel_of(&self, p: [f64; 2]) -> [i64; 2] {
        [
            ((p[0] - self.origin_m[0]) / self.resolution_m).floor() as i64,
            ((p[1] - self.origin_m[1]) / self.resolution_m).floor() as i64,
        ]
    }

    pub fn pixel_center(&self, px: [i64; 2]) -> [f64; 2] {
        [
            self.origin_m[0] + (px[0] as f64 + 0.5) * self.resolution_m,
            self.origin_m[1] + (px[1] as f64 + 0.5) * self.resolution_m,
        ]
    }

    /// Distance from `p` to the nearest solid pixel square, searched out to `max_m`
    /// (returns `max_m` when none is closer).
    pub fn clearance_m(&self, p: [f64; 2], max_m: f64) -> f64 {
        let res = self.resolution_m;
        let reach = (max_m / res).ceil() as i64 + 1;
        let [cx, cy] = self.pixel_of(p);
        let mut best = max_m;
        for y in cy - reach..=cy + reach {
            for x in cx - reach..=cx + reach {
                if !self.is_solid(x, y) {
                    continue;
                }
                let x0 = self.origin_m[0] + x as f64 * res;
                let y0 = self.origin_m[1] + y as f64 * res;
                let dx = (x0 - p[0]).max(p[0] - (x0 + res)).max(0.0);
                let dy = (y0 - p[1]).max(p[1] - (y0 + res)).max(0.0);
                best = best.min(dx.hypot(dy));
            }
        }
        best
    }

    /// Keeps only the free pixels 4-connected to `seed`; every other pixel becomes solid.
    pub fn restrict_to_component(&mut self, seed: [i64; 2]) {
        let mut keep = vec![false; self.solid.len()];
        let mut stack = Vec::new();
        if !self.is_solid(seed[0], seed[1]) {
            stack.push(seed);
            keep[seed[1] as usize * self.width + seed[0] as usize] = true;
        }
        while let Some([x, y]) = stack.pop() {
            for [nx, ny] in [[x + 1, y], [x - 1, y], [x, y + 1], [x, y - 1]] {
                if self.is_solid(nx, ny) {
                    continue;
                }
                let i = ny as usize * self.width + nx as usize;
                if !keep[i] {
                    keep[i] = true;
                    stack.push([nx, ny]);
                }
            }
        }
        for (solid, keep) in self.solid.iter_mut().zip(keep) {
            *solid = !keep;
        }
    }

    /// Summed-area table of solid pixels, `(width + 1) x (height + 1)`, for O(1) box queries.
    pub fn integral(&self) -> SolidIntegral {
        let w = self.width + 1;
        let mut sums = vec![0u32; w * (self.height + 1)];
        for y in 0..self.height {
            let mut row = 0u32;
            for x in 0..self.width {
                row += u32::from(self.solid[y * self.width + x]);
                sums[(y + 1) * w + x + 1] = sums[y * w + x + 1] + row;
            }
        }
        SolidIntegral {
            width: self.width,
            height: self.height,
            sums,
        }
    }
}

/// See [`PixelGrid::integral`].
#[derive(Debug)]
pub(crate) struct SolidIntegral {
    width: usize,
    height: usize,
    sums: Vec<u32>,
}

impl SolidIntegral {
    /// Whether any pixel in the inclusive box is solid; pixels outside the grid are solid.
    pub fn any_solid(&self, x0: i64, y0: i64, x1: i64, y1: i64) -> bool {
        if x0 > x1 || y0 > y1 {
            return false;
        }
        if x0 < 0 || y0 < 0 || x1 >= self.width as i64 || y1 >= self.height as i64 {
            return true;
        }
        let w = self.width + 1;
        let (x0, y0, x1, y1) = (x0 as usize, y0 as usize, x1 as usize + 1, y1 as usize + 1);
        let total = self.sums[y1 * w + x1] + self.sums[y0 * w + x0];
        total != self.sums[y0 * w + x1] + self.sums[y1 * w + x0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> PixelGrid {
        // 4x3, a solid pixel at (1, 1) and a free island at (3, 2) cut off by solid pixels.
        let solid = [
            [false, false, true, true],
            [false, true, true, true],
            [false, false, true, false],
        ];
        PixelGrid {
            resolution_m: 0.5,
            origin_m: [1.0, 2.0],
            width: 4,
            height: 3,
            solid: solid.iter().flatten().copied().collect(),
        }
    }

    #[test]
    fn integral_box_queries() {
        let g = grid();
        let i = g.integral();
        assert!(i.any_solid(1, 1, 1, 1));
        assert!(!i.any_solid(0, 0, 1, 0));
        assert!(!i.any_solid(3, 2, 3, 2));
        assert!(i.any_solid(-1, 0, 0, 0));
        assert!(i.any_solid(0, 0, 0, 3));
    }

    #[test]
    fn component_and_clearance() {
        let mut g = grid();
        assert_eq!(g.pixel_of([1.1, 2.1]), [0, 0]);
        assert!((g.clearance_m(g.pixel_center([0, 1]), 2.0) - 0.25).abs() < 1e-12);
        g.restrict_to_component([0, 0]);
        assert!(g.is_solid(3, 2));
        assert!(!g.is_solid(0, 2));
    }
}
