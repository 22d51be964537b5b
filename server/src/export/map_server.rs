//! The occupancy grid in ROS map_server format (a PGM image and its YAML), so that the map
//! opens in ROS tools (`map_server`, rviz).

use engine::map::geometry::GridGeometry;
use engine::map::visibility::CellStates;
use engine::Occupancy;

/// The PGM (binary, 8-bit): free 254, occupied 0, unknown 205, as map_saver writes them; the
/// image's first row is the map's top row. `grid` is the engine's grid or a published copy.
pub fn pgm<G: CellStates + ?Sized>(grid: &G) -> Vec<u8> {
    let g = grid.geometry();
    let mut out = format!(
        "P5\n# mission-control map, {} m/cell\n{} {}\n255\n",
        g.resolution_m, g.width, g.height
    )
    .into_bytes();
    out.reserve(g.len());
    for row in (0..g.height).rev() {
        for col in 0..g.width {
            out.push(match grid.state_at(row * g.width + col) {
                Occupancy::Free => 254,
                Occupancy::Occupied => 0,
                Occupancy::Unknown => 205,
            });
        }
    }
    out
}

/// The YAML that goes with [`pgm`], naming it `image`.
pub fn yaml(g: &GridGeometry, image: &str) -> String {
    let [x0, y0] = g.origin_m();
    format!(
        "image: {image}\nmode: trinary\nresolution: {}\norigin: [{}, {}, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
        g.resolution_m, x0, y0,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use engine::testgrid::TestGrid;

    #[test]
    fn pgm_rows_are_top_first_with_map_saver_values() {
        let grid = TestGrid::from_ascii(0.1, &["#?", ".."]).to_occupancy();
        let bytes = pgm(&grid);
        let header = b"P5\n# mission-control map, 0.1 m/cell\n2 2\n255\n";
        assert_eq!(&bytes[..header.len()], header);
        assert_eq!(&bytes[header.len()..], &[0, 205, 254, 254]);
        let y = yaml(grid.geometry(), "map.pgm");
        assert!(y.contains("image: map.pgm") && y.contains("resolution: 0.1"));
        assert!(y.contains("origin: [0, 0, 0.0]"));
    }
}
