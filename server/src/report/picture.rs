//! The report's map picture: the off-screen renderer's snapshot of the final map (or the
//! live one), with the rooms, embedded in the page as a PNG. Without a graphics adapter (or
//! with a map that has nothing to draw yet) the report says why instead.

use super::Picture;
use crate::snapshot::layers::Layers;
use crate::snapshot::request::SnapshotRequest;
use crate::snapshot::MapSnapshot;

/// Wide enough to read object labels in a building of a few hundred square metres.
pub const WIDTH_PX: u32 = 1600;

/// What the owner needs: the map, what the camera saw, the rooms, the path and the objects;
/// not the planner's candidates, frontiers or current path.
pub const LAYERS: &str =
    "occupancy,viewmap,rooms,trajectory,goals,robot,objects,labels,scale,legend,zones";

/// The picture's snapshot request.
pub fn request() -> SnapshotRequest {
    SnapshotRequest {
        width_px: WIDTH_PX,
        height_px: None,
        // The constant's names are the layer table's own (tested below).
        layers: Layers::parse(LAYERS).unwrap_or_else(|_| Layers::default_set()),
        view_m: None,
    }
}

/// Renders `map` on `renderer` (or says why there is no renderer).
pub fn render(renderer: Result<&mut renderer::Renderer, &str>, map: &MapSnapshot) -> Picture {
    let renderer = match renderer {
        Ok(r) => r,
        Err(why) => return Picture::Unavailable(format!("no renderer: {why}")),
    };
    let prepared = match crate::snapshot::prepare(map, &request()) {
        Ok(p) => p,
        Err(why) => return Picture::Unavailable(why),
    };
    match renderer.render_png(&prepared.scene, prepared.width_px, prepared.height_px) {
        Ok(png) => Picture::Png(png),
        Err(e) => Picture::Unavailable(format!("rendering: {e}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_layers_are_known_names_with_the_rooms_and_without_the_candidates() {
        let layers = Layers::parse(LAYERS).expect("known layer names");
        use crate::snapshot::layers::Layer;
        assert!(layers.has(Layer::Rooms) && layers.has(Layer::Objects));
        assert!(!layers.has(Layer::Candidates) && !layers.has(Layer::Frontiers));
    }
}
