//! Summed-area table of a cell mask: how many marked cells lie in any box, in constant time.
//! Lets a decision skip the ray casts of a candidate that has nothing to gain around it.

use nalgebra::Point2;

use super::geometry::GridGeometry;

#[derive(Debug, Clone)]
pub struct SummedArea {
    geometry: GridGeometry,
    /// `(width + 1) x (height + 1)`, row-major; entry `(x, y)` counts cells in `[0, x) x [0, y)`.
    sums: Vec<u32>,
}

impl SummedArea {
    pub fn new(geometry: &GridGeometry, mask: impl Fn(usize) -> bool) -> Self {
        let (w, h) = (geometry.width, geometry.height);
        let stride = w + 1;
        let mut sums = vec![0u32; stride * (h + 1)];
        for y in 0..h {
            let mut row = 0u32;
            for x in 0..w {
                row += u32::from(mask(y * w + x));
                sums[(y + 1) * stride + x + 1] = sums[y * stride + x + 1] + row;
            }
        }
        Self {
            geometry: *geometry,
            sums,
        }
    }

    /// Marked cells in the square of half-side `half_m` around `center`.
    pub fn count_around(&self, center: Point2<f64>, half_m: f64) -> u32 {
        let g = &self.geometry;
        let lo = g.cell_of(Point2::new(center.x - half_m, center.y - half_m));
        let hi = g.cell_of(Point2::new(center.x + half_m, center.y + half_m));
        let clamp = |v: i64, n: usize| v.clamp(0, n as i64) as usize;
        let x0 = clamp(lo[0] - g.origin[0], g.width);
        let y0 = clamp(lo[1] - g.origin[1], g.height);
        let x1 = clamp(hi[0] - g.origin[0] + 1, g.width);
        let y1 = clamp(hi[1] - g.origin[1] + 1, g.height);
        if x0 >= x1 || y0 >= y1 {
            return 0;
        }
        let stride = g.width + 1;
        let at = |x: usize, y: usize| self.sums[y * stride + x];
        at(x1, y1) + at(x0, y0) - at(x0, y1) - at(x1, y0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_counts_match_brute_force() {
        let g = GridGeometry {
            resolution_m: 1.0,
            origin: [-3, -2],
            width: 9,
            height: 7,
        };
        let mask: Vec<bool> = (0..g.len()).map(|i| (i * 7 + i / 3) % 5 == 0).collect();
        let table = SummedArea::new(&g, |i| mask[i]);
        for &(cx, cy, half) in &[
            (0.5, 0.5, 1.0),
            (-2.5, -1.5, 0.4),
            (5.0, 4.0, 2.0),
            (0.0, 0.0, 100.0),
            (50.0, 50.0, 1.0),
        ] {
            let c = Point2::new(cx, cy);
            let lo = g.cell_of(Point2::new(cx - half, cy - half));
            let hi = g.cell_of(Point2::new(cx + half, cy + half));
            let brute = (0..g.len())
                .filter(|&i| {
                    let cell = g.cell_at(i);
                    mask[i]
                        && (lo[0]..=hi[0]).contains(&cell[0])
                        && (lo[1]..=hi[1]).contains(&cell[1])
                })
                .count() as u32;
            assert_eq!(
                table.count_around(c, half),
                brute,
                "at ({cx}, {cy}) +- {half}"
            );
        }
    }
}
