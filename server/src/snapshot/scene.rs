//! A [`MapSnapshot`] as the renderer's scene: the colours and the drawing of each layer.

use renderer::{
    Anchor, EllipseShape, GridLayer, Label, LegendEntry, Marker, PointMarker, Polyline, Rgba,
    Scene, View,
};

use super::layers::{Layer, Layers};
use super::{GoalKind, MapSnapshot};
use crate::export::semantic_map::{CELL_FREE, CELL_OCCUPIED};
use engine::rooms::RoomKind;

pub const UNKNOWN: Rgba = Rgba::rgb(205, 205, 205);
pub const FREE: Rgba = Rgba::rgb(255, 255, 255);
pub const OCCUPIED: Rgba = Rgba::rgb(25, 25, 25);
pub const FRONTIER: Rgba = Rgba::rgb(255, 140, 0);
/// Floor seen by the camera: a translucent green over the free cells.
pub const VIEWED: Rgba = Rgba::new(60, 180, 90, 90);
pub const TRAJECTORY: Rgba = Rgba::rgb(30, 90, 200);
pub const PATH: Rgba = Rgba::rgb(150, 60, 200);
pub const VISION: Rgba = Rgba::rgb(0, 150, 70);
pub const FRONTIER_GOAL: Rgba = Rgba::rgb(215, 40, 40);
pub const IMPROVEMENT: Rgba = Rgba::rgb(0, 175, 190);
pub const ROBOT: Rgba = Rgba::rgb(255, 200, 0);
pub const OBJECT_FILL: Rgba = Rgba::new(230, 50, 120, 130);
pub const OBJECT_OUTLINE: Rgba = Rgba::rgb(160, 0, 70);
pub const DOOR: Rgba = Rgba::rgb(120, 60, 0);
const ROOM_COLOURS: [Rgba; 6] = [
    Rgba::rgb(31, 119, 180),
    Rgba::rgb(44, 160, 44),
    Rgba::rgb(148, 103, 189),
    Rgba::rgb(140, 86, 75),
    Rgba::rgb(227, 119, 194),
    Rgba::rgb(23, 190, 207),
];

// Palette indices of the grid layer.
const I_UNKNOWN: u8 = 0;
const I_FREE: u8 = 1;
const I_OCCUPIED: u8 = 2;
const I_FRONTIER: u8 = 3;

/// Also the page's colour of candidates by `dominant` (sent in the stream's `hello`).
pub fn goal_colour(kind: GoalKind) -> Rgba {
    match kind {
        GoalKind::Vision => VISION,
        GoalKind::Frontier => FRONTIER_GOAL,
        GoalKind::Improvement => IMPROVEMENT,
    }
}

/// The raster layers of a scene and their legend entries: the part that does not depend on
/// the image size (and the costly one: a pass over every cell), so it is made once per
/// snapshot.
#[derive(Debug, Clone, Default)]
pub struct Rasters {
    pub grids: Vec<GridLayer>,
    pub legend: Vec<LegendEntry>,
}

/// The scene for `layers`, fitted to the map or showing `view_m`; `size_px` is the image
/// size, from which marker sizes follow.
pub fn to_scene(
    map: &MapSnapshot,
    layers: Layers,
    view_m: Option<([f64; 2], [f64; 2])>,
    size_px: [u32; 2],
) -> Scene {
    scene_with(map, layers, view_m, size_px, rasters(map, layers))
}

/// [`to_scene`] with the raster layers already made by [`rasters`].
pub fn scene_with(
    map: &MapSnapshot,
    layers: Layers,
    view_m: Option<([f64; 2], [f64; 2])>,
    size_px: [u32; 2],
    rasters: Rasters,
) -> Scene {
    let text_px = renderer::default_text_px(size_px[0], size_px[1]);
    // Marker sizes follow the text so that a figure reads the same at any size.
    let unit = text_px;
    let mut s = Scene {
        background: UNKNOWN,
        view: match view_m {
            Some((min_m, max_m)) => View::Rect { min_m, max_m },
            None => View::FitContent { margin_px: unit },
        },
        text_px: Some(text_px),
        scale_bar: layers.has(Layer::Scale),
        grids: rasters.grids,
        ..Scene::default()
    };
    let mut legend = rasters.legend;
    if layers.has(Layer::Rooms) {
        rooms(&mut s, map, unit);
        if !map.doors.is_empty() {
            legend.push(entry(DOOR, "door"));
        }
    }
    if layers.has(Layer::Zones) {
        super::zones::draw(&mut s, &map.zones, unit, &mut legend);
    }
    let lines = [
        (
            Layer::Trajectory,
            &map.trajectory,
            TRAJECTORY,
            (unit / 6.0).max(1.5),
            "trajectory",
        ),
        (
            Layer::Path,
            &map.path,
            PATH,
            (unit / 8.0).max(1.0),
            "current path",
        ),
    ];
    for (layer, points, colour, width_px, text) in lines {
        if layers.has(layer) && points.len() > 1 {
            s.polylines.push(Polyline {
                points_m: points.clone(),
                colour,
                width_px,
            });
            legend.push(entry(colour, text));
        }
    }
    let kinds_shown = goal_kinds(map, layers);
    if layers.has(Layer::Candidates) {
        s.points
            .extend(map.candidates.iter().map(|(p, k)| PointMarker {
                position_m: [p.x, p.y],
                colour: goal_colour(*k).with_alpha(200),
                radius_px: (unit / 5.0).max(2.0),
            }));
    }
    if layers.has(Layer::Goals) {
        s.markers.extend(map.goals.iter().map(|(p, k)| Marker {
            position_m: [p.x, p.y],
            heading_rad: p.theta,
            size_px: unit,
            fill: goal_colour(*k),
            outline: Rgba::BLACK,
        }));
    }
    for (kind, text) in [
        (GoalKind::Vision, "vision-led goal"),
        (GoalKind::Frontier, "frontier-led goal"),
        (GoalKind::Improvement, "improvement visit"),
    ] {
        if kinds_shown.contains(&kind) {
            legend.push(entry(goal_colour(kind), text));
        }
    }
    if layers.has(Layer::Objects) {
        s.ellipses.extend(map.objects.iter().map(|o| EllipseShape {
            centre_m: o.mean,
            semi_major_m: o.ellipse.semi_major_m,
            semi_minor_m: o.ellipse.semi_minor_m,
            angle_rad: o.ellipse.angle_rad,
            fill: OBJECT_FILL,
            outline: OBJECT_OUTLINE,
            outline_px: (unit / 10.0).max(1.0),
        }));
        // The ellipses are centimetres across: a dot marks each object at any zoom.
        s.points.extend(map.objects.iter().map(|o| PointMarker {
            position_m: o.mean,
            colour: OBJECT_OUTLINE,
            radius_px: (unit / 6.0).max(1.5),
        }));
        if !map.objects.is_empty() {
            legend.push(entry(OBJECT_FILL.with_alpha(255), "object (95 % ellipse)"));
        }
    }
    if layers.has(Layer::Labels) {
        s.labels.extend(map.objects.iter().map(|o| Label {
            position_m: o.mean,
            text: o.label.clone(),
            colour: Rgba::BLACK,
            size_px: Some(unit * 0.85),
            anchor: Anchor::Left,
            // Right of the object's dot, not on it.
            offset_px: [unit * 0.5, 0.0],
            halo: Some(Rgba::new(255, 255, 255, 190)),
        }));
    }
    if layers.has(Layer::Robot) {
        if let Some(p) = map.robot {
            s.markers.push(Marker {
                position_m: [p.x, p.y],
                heading_rad: p.theta,
                size_px: unit * 1.6,
                fill: ROBOT,
                outline: Rgba::BLACK,
            });
            legend.push(entry(ROBOT, "robot"));
        }
    }
    if layers.has(Layer::Legend) {
        s.legend = legend;
    }
    s
}

fn entry(colour: Rgba, text: &str) -> LegendEntry {
    LegendEntry {
        colour,
        text: text.to_string(),
    }
}

fn goal_kinds(map: &MapSnapshot, layers: Layers) -> Vec<GoalKind> {
    let mut kinds = Vec::new();
    let mut add = |k| {
        if !kinds.contains(&k) {
            kinds.push(k);
        }
    };
    if layers.has(Layer::Goals) {
        map.goals.iter().for_each(|(_, k)| add(*k));
    }
    if layers.has(Layer::Candidates) {
        map.candidates.iter().for_each(|(_, k)| add(*k));
    }
    kinds
}

/// The occupancy grid (with frontier cells) and the view-map tint over it.
pub fn rasters(map: &MapSnapshot, layers: Layers) -> Rasters {
    let mut out = Rasters::default();
    let g = map.geometry;
    let n = g.width * g.height;
    if n == 0 || map.occupancy.len() != n || map.viewed.len() != n {
        return out;
    }
    let (grids, legend) = (&mut out.grids, &mut out.legend);
    let origin_m = g.origin_m();
    let layer = |cells, palette| GridLayer {
        origin_m,
        resolution_m: g.resolution_m,
        width: g.width,
        height: g.height,
        cells,
        palette,
        fit_ignore: vec![I_UNKNOWN],
    };
    let occupancy = layers.has(Layer::Occupancy);
    let frontiers = layers.has(Layer::Frontiers);
    if occupancy || frontiers {
        let mut cells: Vec<u8> = map
            .occupancy
            .iter()
            .map(|&v| match v {
                CELL_FREE => I_FREE,
                CELL_OCCUPIED => I_OCCUPIED,
                _ => I_UNKNOWN,
            })
            .collect();
        if frontiers {
            mark_frontiers(&mut cells, g.width, g.height);
        }
        let palette = if occupancy {
            vec![UNKNOWN, FREE, OCCUPIED, FRONTIER]
        } else {
            // Frontiers alone: the other cells stay background.
            vec![
                Rgba::TRANSPARENT,
                Rgba::TRANSPARENT,
                Rgba::TRANSPARENT,
                FRONTIER,
            ]
        };
        grids.push(layer(cells, palette));
        if occupancy {
            legend.push(entry(FREE, "free"));
            legend.push(entry(OCCUPIED, "occupied"));
            legend.push(entry(UNKNOWN, "unknown"));
        }
        if frontiers {
            legend.push(entry(FRONTIER, "frontier"));
        }
    }
    if layers.has(Layer::Viewmap) {
        // Only floor is tinted: the view-map is about floor the camera has seen.
        grids.push(layer(
            map.viewed
                .iter()
                .zip(&map.occupancy)
                .map(|(&v, &o)| u8::from(v != 0 && o == CELL_FREE))
                .collect(),
            vec![Rgba::TRANSPARENT, VIEWED],
        ));
        legend.push(entry(VIEWED.with_alpha(255), "seen by the camera"));
    }
    out
}

/// Free cells with an unknown 4-neighbour (cells beyond the grid are unknown).
fn mark_frontiers(cells: &mut [u8], width: usize, height: usize) {
    let unknown = |c: &[u8], x: isize, y: isize| {
        x < 0
            || y < 0
            || x >= width as isize
            || y >= height as isize
            || c[y as usize * width + x as usize] == I_UNKNOWN
    };
    let frontier: Vec<usize> = (0..cells.len())
        .filter(|&i| {
            let (x, y) = ((i % width) as isize, (i / width) as isize);
            cells[i] == I_FREE
                && [(1, 0), (-1, 0), (0, 1), (0, -1)]
                    .iter()
                    .any(|(dx, dy)| unknown(cells, x + dx, y + dy))
        })
        .collect();
    for i in frontier {
        cells[i] = I_FRONTIER;
    }
}

fn rooms(s: &mut Scene, map: &MapSnapshot, unit: f32) {
    for (i, room) in map.rooms.iter().enumerate() {
        let colour = ROOM_COLOURS[i % ROOM_COLOURS.len()];
        let mut outline = room.outline_m.clone();
        if let Some(first) = outline.first().copied() {
            outline.push(first);
        }
        s.polylines.push(Polyline {
            points_m: outline,
            colour,
            width_px: (unit / 6.0).max(1.5),
        });
        let kind = match room.kind {
            RoomKind::Room => "room",
            RoomKind::Corridor => "corridor",
        };
        s.labels.push(Label {
            position_m: room.centroid_m,
            // The operator's name where there is one (docs/operator.md, "Correcting the map").
            text: match &room.name {
                Some(name) => format!("{name} · {:.0} m²", room.area_m2),
                None => format!("{kind} {} · {:.0} m²", room.id, room.area_m2),
            },
            colour,
            size_px: Some(unit),
            anchor: Anchor::Centre,
            offset_px: [0.0, 0.0],
            halo: Some(Rgba::new(255, 255, 255, 200)),
        });
    }
    s.points.extend(map.doors.iter().map(|d| PointMarker {
        position_m: d.center_m,
        colour: DOOR,
        radius_px: (unit / 3.0).max(2.0),
    }));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::export::semantic_map::CELL_UNKNOWN;
    use crate::snapshot::request::SnapshotRequest;
    use crate::snapshot::{prepare, MapSnapshot};
    use drivers::Pose2;
    use engine::map::geometry::GridGeometry;

    /// 4 x 3 cells: a free 2 x 1 strip with a wall right of it, unknown around.
    fn map() -> MapSnapshot {
        let (w, h) = (4, 3);
        let mut occupancy = vec![CELL_UNKNOWN; w * h];
        occupancy[w + 1] = CELL_FREE;
        occupancy[w + 2] = CELL_FREE;
        occupancy[w + 3] = CELL_OCCUPIED;
        let mut viewed = vec![0; w * h];
        viewed[w + 1] = 1;
        viewed[w + 3] = 1; // seen, but a wall: not tinted
        MapSnapshot {
            geometry: GridGeometry {
                resolution_m: 0.5,
                origin: [-2, 0],
                width: w,
                height: h,
            },
            occupancy,
            viewed,
            goals: vec![(Pose2::new(0.0, 0.7, 0.0), GoalKind::Vision)],
            ..MapSnapshot::default()
        }
    }

    #[test]
    fn cells_become_palette_indices_with_frontiers_and_floor_only_tint() {
        let s = to_scene(&map(), Layers::all(), None, [100, 100]);
        assert_eq!(s.grids.len(), 2);
        let occ = &s.grids[0];
        assert_eq!(occ.origin_m, [-1.0, 0.0]);
        // Both free cells touch unknown ones: both are frontier.
        assert_eq!(
            &occ.cells[4..8],
            &[I_UNKNOWN, I_FRONTIER, I_FRONTIER, I_OCCUPIED]
        );
        assert_eq!(&s.grids[1].cells[4..8], &[0, 1, 0, 0]);
        let legend: Vec<&str> = s.legend.iter().map(|e| e.text.as_str()).collect();
        assert!(legend.contains(&"frontier") && legend.contains(&"vision-led goal"));
        assert!(!legend.contains(&"frontier-led goal"), "{legend:?}");
        assert_eq!(s.markers.len(), 1);
    }

    #[test]
    fn a_layer_not_asked_for_is_not_drawn() {
        let only = Layers::parse("occupancy").unwrap();
        let s = to_scene(&map(), only, None, [100, 100]);
        assert_eq!(s.grids.len(), 1);
        assert!(s.markers.is_empty() && s.legend.is_empty() && !s.scale_bar);
        // Without frontiers, free cells stay free.
        assert_eq!(
            &s.grids[0].cells[4..8],
            &[I_UNKNOWN, I_FREE, I_FREE, I_OCCUPIED]
        );
    }

    #[test]
    fn a_room_the_operator_named_is_labelled_with_its_name() {
        let room = |id: u16, name: Option<&str>| engine::rooms::Room {
            id,
            kind: RoomKind::Room,
            area_m2: 12.0,
            centroid_m: [1.0, 1.0],
            width_m: 3.0,
            outline_m: vec![[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]],
            door_ids: Vec::new(),
            name: name.map(str::to_owned),
        };
        let named = MapSnapshot {
            rooms: vec![room(1, Some("Kitchen")), room(2, None)],
            ..map()
        };
        let s = to_scene(&named, Layers::all(), None, [100, 100]);
        let texts: Vec<&str> = s.labels.iter().map(|l| l.text.as_str()).collect();
        assert!(texts.contains(&"Kitchen · 12 m²"), "{texts:?}");
        assert!(texts.contains(&"room 2 · 12 m²"), "{texts:?}");
    }

    #[test]
    fn an_empty_map_is_an_error_unless_a_view_is_given() {
        let empty = MapSnapshot::default();
        let err = prepare(&empty, &SnapshotRequest::default()).unwrap_err();
        assert!(err.contains("empty"), "{err}");
        let framed = SnapshotRequest {
            view_m: Some(([0.0, 0.0], [4.0, 2.0])),
            ..SnapshotRequest::default()
        };
        let p = prepare(&empty, &framed).unwrap();
        // The height follows the rectangle's shape.
        assert_eq!((p.width_px, p.height_px), (1024, 512));
    }
}
