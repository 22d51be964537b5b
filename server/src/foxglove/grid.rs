//! The occupancy grid and the view-map as `foxglove.Grid`: the same cells, in the same
//! order and at the same origin as `GET /api/map`'s layers (row 0 is the bottom row, at the
//! grid's origin), each cell also coloured (`red`, `green`, `blue`, `alpha`) so that the 3D
//! panel shows the map with no setting.

use ::foxglove::bytes::Bytes;
use ::foxglove::schemas::packed_element_field::NumericType;
use ::foxglove::schemas::{Grid, PackedElementField, Timestamp, Vector2};

use super::geometry::pose_2d;
use crate::export::semantic_map::{CELL_FREE, CELL_OCCUPIED};
use crate::serve::live::GridLayers;

/// Bytes per cell: the layer's own value, then red, green, blue, alpha.
pub const CELL_STRIDE: usize = 5;

/// Which of the published layers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layer {
    /// Field `occupancy`: 0 free, 100 occupied, 255 unknown (as `/api/map`).
    Occupancy,
    /// Field `viewed`: 1 where the camera has seen the floor, else 0.
    Viewed,
}

impl Layer {
    pub fn field(self) -> &'static str {
        match self {
            Layer::Occupancy => "occupancy",
            Layer::Viewed => "viewed",
        }
    }

    /// The colour of a cell of this layer: the page's greys for the map, a see-through
    /// blue over it for the camera's coverage.
    fn rgba(self, value: u8) -> [u8; 4] {
        match (self, value) {
            (Layer::Occupancy, CELL_FREE) => [235, 235, 235, 255],
            (Layer::Occupancy, CELL_OCCUPIED) => [20, 20, 20, 255],
            (Layer::Occupancy, _) => [120, 120, 120, 90],
            (Layer::Viewed, 0) => [0, 0, 0, 0],
            (Layer::Viewed, _) => [60, 130, 250, 110],
        }
    }
}

/// One layer of `layers` as a grid in frame `map`.
pub fn grid_message(layers: &GridLayers, layer: Layer, timestamp: Timestamp) -> Grid {
    let g = &layers.geometry;
    let cells = match layer {
        Layer::Occupancy => &layers.occupancy,
        Layer::Viewed => &layers.view,
    };
    let mut data = Vec::with_capacity(cells.len() * CELL_STRIDE);
    for &value in cells {
        data.push(value);
        data.extend_from_slice(&layer.rgba(value));
    }
    let [x_m, y_m] = g.origin_m();
    let field = |name: &str, offset: u32| PackedElementField {
        name: name.into(),
        offset,
        r#type: NumericType::Uint8 as i32,
    };
    Grid {
        timestamp: Some(timestamp),
        frame_id: "map".into(),
        pose: Some(pose_2d(x_m, y_m, 0.0, 0.0)),
        column_count: u32::try_from(g.width).unwrap_or(u32::MAX),
        cell_size: Some(Vector2 {
            x: g.resolution_m,
            y: g.resolution_m,
        }),
        row_stride: u32::try_from(g.width * CELL_STRIDE).unwrap_or(u32::MAX),
        cell_stride: CELL_STRIDE as u32,
        fields: vec![
            field(layer.field(), 0),
            field("red", 1),
            field("green", 2),
            field("blue", 3),
            field("alpha", 4),
        ],
        data: Bytes::from(data),
    }
}

/// The layer's own values back out of a grid message (what a client reads), row 0 first.
pub fn layer_values(grid: &Grid) -> Vec<u8> {
    grid.data
        .chunks_exact(grid.cell_stride.max(1) as usize)
        .map(|cell| cell[0])
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::export::semantic_map::CELL_UNKNOWN;
    use engine::map::geometry::GridGeometry;

    #[test]
    fn cells_keep_the_maps_order_and_origin() {
        // 3 x 2 cells, origin at cell (-4, 2) of 0.1 m: the corner (-0.4, 0.2).
        let geometry = GridGeometry {
            resolution_m: 0.1,
            origin: [-4, 2],
            width: 3,
            height: 2,
        };
        let occupancy = vec![
            CELL_FREE,
            CELL_OCCUPIED,
            CELL_UNKNOWN,
            CELL_FREE,
            CELL_FREE,
            7,
        ];
        let layers =
            GridLayers::default().next(geometry, occupancy.clone(), vec![0, 1, 0, 0, 0, 1], 1);
        let grid = grid_message(&layers, Layer::Occupancy, Timestamp::new(1, 0));
        assert_eq!(grid.column_count, 3);
        assert_eq!(grid.row_stride, 15);
        assert_eq!(grid.data.len(), 6 * CELL_STRIDE);
        // Byte i's cell: row i / row_stride, column (i % row_stride) / cell_stride.
        assert_eq!(layer_values(&grid), occupancy);
        assert_eq!(
            grid.data[CELL_STRIDE + 1..CELL_STRIDE * 2],
            [20, 20, 20, 255]
        );
        let p = grid.pose.and_then(|p| p.position).unwrap();
        assert!((p.x + 0.4).abs() < 1e-12 && (p.y - 0.2).abs() < 1e-12);
        assert_eq!(grid.cell_size.unwrap().x, 0.1);
        assert_eq!(grid.fields[0].name, "occupancy");
        let viewed = grid_message(&layers, Layer::Viewed, Timestamp::new(1, 0));
        assert_eq!(layer_values(&viewed), vec![0, 1, 0, 0, 0, 1]);
        assert_eq!(viewed.data[4], 0, "unseen floor is transparent");
    }
}
