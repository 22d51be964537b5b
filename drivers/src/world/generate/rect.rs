//! Axis-aligned rectangles in whole centimetres: the generator's one unit, so that walls
//! computed from different rooms meet exactly and the output never depends on float rounding.

/// Centimetres.
pub(super) type Cm = i64;

/// `[x0, x1] x [y0, y1]`, x0 < x1 and y0 < y1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Rect {
    pub x0: Cm,
    pub y0: Cm,
    pub x1: Cm,
    pub y1: Cm,
}

impl Rect {
    pub fn new(x0: Cm, y0: Cm, x1: Cm, y1: Cm) -> Self {
        Self { x0, y0, x1, y1 }
    }

    pub fn width(&self) -> Cm {
        self.x1 - self.x0
    }

    pub fn height(&self) -> Cm {
        self.y1 - self.y0
    }

    pub fn area_m2(&self) -> f64 {
        (self.width() * self.height()) as f64 / 1e4
    }

    /// Corners counter-clockwise from the lower left.
    pub fn corners(&self) -> [[Cm; 2]; 4] {
        [
            [self.x0, self.y0],
            [self.x1, self.y0],
            [self.x1, self.y1],
            [self.x0, self.y1],
        ]
    }

    /// The four sides as segments.
    pub fn sides(&self) -> [[[Cm; 2]; 2]; 4] {
        let c = self.corners();
        [[c[0], c[1]], [c[1], c[2]], [c[2], c[3]], [c[3], c[0]]]
    }

    /// Distance from a point to this rectangle (0 inside), cm.
    pub fn distance_to(&self, p: [f64; 2]) -> f64 {
        let dx = (self.x0 as f64 - p[0]).max(p[0] - self.x1 as f64).max(0.0);
        let dy = (self.y0 as f64 - p[1]).max(p[1] - self.y1 as f64).max(0.0);
        dx.hypot(dy)
    }

    /// Gap between two rectangles (0 when they touch or overlap), cm.
    pub fn gap_to(&self, other: &Rect) -> f64 {
        let dx = (other.x0 - self.x1).max(self.x0 - other.x1).max(0);
        let dy = (other.y0 - self.y1).max(self.y0 - other.y1).max(0);
        (dx as f64).hypot(dy as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_and_gaps() {
        let r = Rect::new(0, 0, 100, 50);
        assert_eq!(r.area_m2(), 0.5);
        assert_eq!(r.distance_to([50.0, 25.0]), 0.0);
        assert_eq!(r.distance_to([130.0, 90.0]), 50.0);
        assert_eq!(r.gap_to(&Rect::new(100, 0, 200, 50)), 0.0);
        assert_eq!(r.gap_to(&Rect::new(130, 90, 200, 150)), 50.0);
    }
}
