//! Discs the planner may not cross although the map shows them free. The engine puts one
//! where a path closed in front of the robot: a gap about as wide as the robot, whose edges
//! the laser drew a cell closer as the robot came near, looks open again from afar, and
//! without it every later decision sends the robot back across the building to the same gap.
//! Cells the robot has crossed stay passable: it fits there (map/trodden.rs).

use nalgebra::Point2;

use super::costmap::{padded_index, Traversal};
use crate::map::changes::CellWindow;
use crate::map::geometry::GridGeometry;

/// The engine keeps at most this many, dropping the oldest: a mission that closes this many
/// gaps has a map that keeps changing under it, and the newest failures say the most.
pub const MAX_KEEPOUTS: usize = 256;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Keepout {
    pub center_in_map: Point2<f64>,
    pub radius_m: f64,
}

impl Keepout {
    /// The cells of `g` the disc may hold; `None` when it lies off the grid.
    pub(crate) fn window(&self, g: &GridGeometry) -> Option<CellWindow> {
        CellWindow::around(g, self.center_in_map, self.radius_m)
    }
}

/// The cells of `keepouts` inside `window`, with their dense indices: what [`block`] closes
/// before it looks at the trodden cells.
fn cells_within<'a>(
    keepouts: &'a [Keepout],
    g: &'a GridGeometry,
    window: CellWindow,
) -> impl Iterator<Item = usize> + 'a {
    keepouts.iter().flat_map(move |k| {
        let clipped = k.window(g).and_then(|w| w.intersection(window));
        clipped.into_iter().flat_map(move |w| {
            (w.y0..=w.y1).flat_map(move |y| {
                (w.x0..=w.x1).filter_map(move |x| {
                    let cell = [g.origin[0] + x as i64, g.origin[1] + y as i64];
                    let inside = (g.center_of(cell) - k.center_in_map).norm() <= k.radius_m;
                    inside.then_some(y * g.width + x)
                })
            })
        })
    })
}

/// Blocks every cell of `window` inside one of `keepouts` that the robot has not crossed
/// (`trodden`), in the costmap's classes and padded factors.
pub(crate) fn block(
    keepouts: &[Keepout],
    g: &GridGeometry,
    window: CellWindow,
    trodden: &[bool],
    traversal: &mut [Traversal],
    padded_factors: &mut [f32],
) {
    for i in cells_within(keepouts, g, window) {
        if !trodden[i] {
            traversal[i] = Traversal::Blocked;
            padded_factors[padded_index(i, g.width)] = f32::INFINITY;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testgrid::TestGrid;

    #[test]
    fn a_disc_off_the_grid_has_no_window_and_one_across_its_edge_is_clipped() {
        let grid = TestGrid::from_ascii(0.1, &["....", "...."]).to_occupancy();
        let g = *grid.geometry();
        let off = Keepout {
            center_in_map: Point2::new(5.0, 5.0),
            radius_m: 0.5,
        };
        assert_eq!(off.window(&g), None);
        let edge = Keepout {
            center_in_map: Point2::new(0.0, 0.0),
            radius_m: 0.15,
        };
        let w = edge.window(&g).expect("overlaps the grid");
        assert_eq!((w.x0, w.y0), (0, 0));
        assert!(w.x1 <= 1 && w.y1 <= 1, "{w:?}");
        let bad = Keepout {
            center_in_map: Point2::new(0.1, 0.1),
            radius_m: f64::NAN,
        };
        assert_eq!(bad.window(&g), None);
    }
}
