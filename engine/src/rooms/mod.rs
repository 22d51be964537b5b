//! Room segmentation of an occupancy grid (paper, sections 3 and 5.4: "Rooms are detected in
//! the occupancy grid through an algorithm that detects doors and analyses the resulting
//! connected components of open space, recognizing as rooms the areas with a sufficient
//! size").
//!
//! Doors are where the floor is narrower than `door_max_width_m`; the method is a
//! morphological opening of the floor with a disc of that diameter:
//!
//! 1. **Floor** (`plane.rs`, `furniture.rs`): the free cells, plus *furniture*: islands of
//!    occupied or unknown cells inside free space, at most `furniture_max_area_m2` and
//!    `furniture_max_length_m` (a chair, a bin, a gap between beams), so that a chair in a
//!    corridor does not make two doorways of it. The map's edge counts as a wall.
//! 2. **Clearance**: the distance of every floor cell to the nearest non-floor cell (the
//!    engine's capped exact distance transform, `distance.rs`).
//! 3. **Cores and wide space** (`opening.rs`): the cells where a disc of radius
//!    r = `door_max_width_m` / 2 fits fall apart at every door; their 4-connected components
//!    are room cores. The floor the fitting discs cover is handed to the cores by a
//!    wavefront, so that discs reaching through a gap in a thin wall from both sides do not
//!    join the rooms, and without the first decimetres of doorways and passages the discs
//!    poke into (cells far both from the walls and from the centre of the disc covering
//!    them). A core whose wide space is smaller than `min_room_area_m2` is dropped: the bend
//!    of a passage almost as wide as a door holds such a core.
//! 4. **Narrow floor** (`narrow.rs`): each 4-connected component of the rest is a room of its
//!    own if it is as large as a room (a passage narrower than a door, a small room), else a
//!    doorway if it touches two or more cores (its cells shared out between them by a
//!    wavefront from their sides, which meet across it), else part of the one core it touches
//!    (a corner, an alcove, a closet), else floor in no room.
//! 5. **Doors** (`doors.rs`): each line along which two rooms meet, at least
//!    `door_min_width_m` wide; its width is twice the largest clearance along it (bounded by
//!    its length), its centre where that clearance is.
//! 6. **Pinches** (`pinch.rs`): a line wider than `door_max_width_ratio` of the wider of its
//!    two rooms near it is no door but a pinch of rough walls: its two rooms are merged.
//! 7. **Islands** (`islands.rs`): two rooms that are the only rooms beside an obstacle
//!    standing free in the floor (larger than furniture, at most `island_max_area_m2`, not
//!    thin like a partition: a table near a wall), and that meet, are one space around it:
//!    merged.
//! 8. **Rooms**: area, centroid, the outline traced along cell edges and simplified
//!    (`outline.rs`), and a kind (see [`RoomParams::corridor_max_width_m`]).
//!
//! Plain synchronous code over one grid: no I/O, no clock. A 400 x 400 grid takes about
//! 12 ms (release, one core of a 2-core development machine).

pub mod corrections;
mod doors;
mod furniture;
mod islands;
mod junctions;
mod merging;
mod narrow;
mod opening;
mod outline;
mod params;
mod pinch;
mod plane;
mod shape;

#[cfg(test)]
mod tests;

use serde::{Deserialize, Serialize};

use crate::map::distance::DistanceTransform;
use crate::map::geometry::{Cell, GridGeometry};
use crate::map::visibility::CellStates;

pub use corrections::{RoomCorrection, RoomCorrectionError, RoomCorrections};
pub use params::RoomParams;

use plane::Plane;

/// What a room is used as, told apart by its shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RoomKind {
    Room,
    /// Long and narrow: see [`RoomParams::corridor_max_width_m`].
    Corridor,
}

/// A room: a connected set of floor cells.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Room {
    /// Its label in [`RoomMap::labels`] (`1..`).
    pub id: u16,
    pub kind: RoomKind,
    pub area_m2: f64,
    /// Mean of its cells' centres, in metres.
    pub centroid_m: [f64; 2],
    /// Twice the largest clearance of its cells (the diameter of the largest disc of floor in
    /// it), capped a little above `corridor_max_width_m` and `door_max_width_m`.
    pub width_m: f64,
    /// Outer boundary along cell edges, simplified; counter-clockwise, in metres, the first
    /// corner not repeated. Holes (obstacles larger than furniture) are not outlined.
    pub outline_m: Vec<[f64; 2]>,
    /// Ids of its doors, ascending.
    pub door_ids: Vec<usize>,
    /// The operator's name for it (`corrections.rs`), if any.
    #[serde(default)]
    pub name: Option<String>,
}

/// A line where two rooms meet.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Door {
    /// Its index in [`RoomMap::doors`].
    pub id: usize,
    pub center_m: [f64; 2],
    pub width_m: f64,
    /// The two rooms, lower id first.
    pub rooms: [u16; 2],
}

#[derive(Serialize, Deserialize)]
#[serde(remote = "GridGeometry")]
struct GridGeometryDef {
    resolution_m: f64,
    origin: Cell,
    width: usize,
    height: usize,
}

/// The rooms of a grid.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RoomMap {
    /// The segmented grid's geometry; `labels` is over its cells.
    #[serde(with = "GridGeometryDef")]
    pub geometry: GridGeometry,
    /// Per cell (the geometry's dense index): the room's id, 0 for none (not floor, or floor
    /// in no room).
    pub labels: Vec<u16>,
    /// By id: `rooms[k]` has id `k + 1`.
    pub rooms: Vec<Room>,
    pub doors: Vec<Door>,
}

impl RoomMap {
    fn empty(geometry: GridGeometry) -> Self {
        Self {
            labels: vec![0; geometry.len()],
            geometry,
            rooms: Vec::new(),
            doors: Vec::new(),
        }
    }

    /// The room with this id.
    pub fn room(&self, id: u16) -> Option<&Room> {
        self.rooms.get(usize::from(id).checked_sub(1)?)
    }

    /// The label of a world cell: its room's id, 0 for none or outside the grid.
    pub fn label_at(&self, cell: Cell) -> u16 {
        self.geometry
            .index(cell)
            .and_then(|i| self.labels.get(i).copied())
            .unwrap_or(0)
    }

    /// The room a world cell belongs to.
    pub fn room_at(&self, cell: Cell) -> Option<&Room> {
        self.room(self.label_at(cell))
    }

    /// The room a point (metres) lies in.
    pub fn room_at_point(&self, x_m: f64, y_m: f64) -> Option<&Room> {
        self.room_at(self.geometry.cell_of(nalgebra::Point2::new(x_m, y_m)))
    }
}

/// Segments a grid's free space into rooms and doors. `map` is an [`OccupancyGrid`] (or any
/// [`CellStates`]). Errors only for bad parameters or a grid resolution that is not a
/// positive number; any grid, however odd, gives a map.
///
/// [`OccupancyGrid`]: crate::OccupancyGrid
pub fn segment_rooms<S: CellStates + ?Sized>(
    map: &S,
    params: &RoomParams,
) -> Result<RoomMap, String> {
    segment_rooms_corrected(map, params, &RoomCorrections::default())
}

/// [`segment_rooms`] with the operator's corrections applied (after the segmentation's own
/// merges, before the rooms' figures, outlines and doors are made).
pub fn segment_rooms_corrected<S: CellStates + ?Sized>(
    map: &S,
    params: &RoomParams,
    corrections: &RoomCorrections,
) -> Result<RoomMap, String> {
    params.validate()?;
    let geometry = *map.geometry();
    let res = geometry.resolution_m;
    if !(res.is_finite() && res > 0.0) {
        return Err(format!(
            "grid resolution_m = {res}: must be a positive number"
        ));
    }
    let Some(mut plane) = Plane::new(&geometry, |i| map.state_at(i)) else {
        return Ok(RoomMap::empty(geometry));
    };
    furniture::fill_furniture(&mut plane, params);

    // One cell past the farthest clearance anything asks about: the disc's reach, and half the
    // widest corridor.
    let reach = opening::disc_reach_cells(params, res);
    let corridor_reach = params.corridor_max_width_m / 2.0 / res + 0.5;
    let cap_cells = (reach.max(corridor_reach).ceil() as usize).saturating_add(1);
    let cap_m = (cap_cells as f64 - 0.5) * res;
    let mut dt = DistanceTransform::default();
    let clear_sq = opening::clearance_sq(&plane, cap_cells, &mut dt);
    let mut labels = opening::core_labels(&plane, &clear_sq, params, &mut dt);
    narrow::settle_narrow(&plane, &mut labels, params);
    let mut count = renumber(&mut labels);
    let mut lines = doors::meeting_lines(&plane, &labels, &clear_sq, params.door_min_width_m);
    if pinch::merge_pinches(&plane, &mut labels, &clear_sq, &lines, params) {
        count = renumber(&mut labels);
        lines = doors::meeting_lines(&plane, &labels, &clear_sq, params.door_min_width_m);
    }
    let meets: Vec<[u32; 2]> = lines
        .iter()
        .map(|l| [l.rooms[0].min(l.rooms[1]), l.rooms[0].max(l.rooms[1])])
        .collect();
    if islands::merge_around_islands(&plane, &mut labels, &meets, params.island_max_area_m2) {
        count = renumber(&mut labels);
        lines = doors::meeting_lines(&plane, &labels, &clear_sq, params.door_min_width_m);
    }
    // The kinds, for the junction split and, while the rooms stay as they are, the rooms'.
    let mut corridor = corridor_kinds(&plane, &labels, &clear_sq, count, cap_m, params);
    let mut relabelled = false;
    if junctions::split_junctions(&plane, &mut labels, &corridor, params) {
        count = renumber(&mut labels);
        lines = doors::meeting_lines(&plane, &labels, &clear_sq, params.door_min_width_m);
        relabelled = true;
    }
    if !corrections.is_empty() {
        let mut flat: Vec<u32> = (0..geometry.len())
            .map(|i| labels[padded(&plane, i)])
            .collect();
        if corrections.apply(&geometry, &mut flat) {
            for (i, &l) in flat.iter().enumerate() {
                labels[padded(&plane, i)] = l;
            }
            count = renumber(&mut labels);
            lines = doors::meeting_lines(&plane, &labels, &clear_sq, params.door_min_width_m);
            relabelled = true;
        }
    }
    if relabelled {
        corridor = corridor_kinds(&plane, &labels, &clear_sq, count, cap_m, params);
    }

    // Per room: cells, first cell, sums of centres, squared clearances.
    let mut stats = vec![RoomStats::default(); count];
    for (p, &l) in labels.iter().enumerate() {
        if l == 0 {
            continue;
        }
        let s = &mut stats[l as usize - 1];
        if s.cells == 0 {
            s.first = p;
        }
        s.cells += 1;
        let c = plane.center_m(p);
        s.sum[0] += c[0];
        s.sum[1] += c[1];
        s.largest_clear_sq = s.largest_clear_sq.max(clear_sq[p]);
    }

    let mut rooms: Vec<Room> = stats
        .iter_mut()
        .enumerate()
        .map(|(k, s)| {
            let label = k as u32 + 1;
            let area_m2 = plane.area_m2(s.cells);
            let n = s.cells.max(1) as f64;
            let width_m = 2.0 * opening::clearance_m(s.largest_clear_sq, res, cap_m);
            Room {
                id: label as u16,
                kind: if corridor[label as usize] {
                    RoomKind::Corridor
                } else {
                    RoomKind::Room
                },
                area_m2,
                centroid_m: [s.sum[0] / n, s.sum[1] / n],
                width_m,
                outline_m: outline::outline(
                    &plane,
                    &labels,
                    label,
                    s.first,
                    s.cells,
                    params.outline_tolerance_m,
                ),
                door_ids: Vec::new(),
                name: None,
            }
        })
        .collect();

    let doors: Vec<Door> = lines
        .into_iter()
        .enumerate()
        .map(|(id, d)| Door {
            id,
            center_m: d.center_m,
            width_m: d.width_m,
            rooms: d.rooms.map(|r| r as u16),
        })
        .collect();
    for door in &doors {
        for r in door.rooms {
            if let Some(room) = rooms.get_mut(usize::from(r).wrapping_sub(1)) {
                room.door_ids.push(door.id);
            }
        }
    }

    let mut out = vec![0u16; geometry.len()];
    for (i, o) in out.iter_mut().enumerate() {
        *o = labels[padded(&plane, i)] as u16;
    }
    corrections.name(&geometry, &out, &mut rooms);
    Ok(RoomMap {
        geometry,
        labels: out,
        rooms,
        doors,
    })
}

/// The framed plane's index of the map's dense cell index `i`.
fn padded(plane: &Plane, i: usize) -> usize {
    (i / plane.geometry.width + 1) * plane.width + i % plane.geometry.width + 1
}

#[derive(Debug, Clone, Default)]
struct RoomStats {
    cells: usize,
    first: usize,
    sum: [f64; 2],
    largest_clear_sq: u32,
}

/// A room narrow enough for a corridor is one only if it is long, or fills at most this share
/// of its rectangle (an L, a T, a U, a ring around a block): an office's floor around its
/// table is as narrow, but compact.
const CORRIDOR_MAX_FILL: f64 = 0.5;

/// The share of a straight strip's cells whose clearance exceeds 0.45 of its width.
const TOP_SHARE: f64 = 0.1;

/// Whether a room with these squared clearances (reordered) is a corridor: its width, taken
/// as that of a straight strip whose top tenth of cells is as clear (clearance spreads evenly
/// from 0 to w / 2 across a strip, so a tenth of its cells are clearer than 0.45 w), is at
/// most `corridor_max_width_m`, and its area at least `corridor_min_elongation` squares of
/// that width. The largest clearance would do for a straight corridor, but a bend or the
/// mouth of a door widens it locally, and a dog-leg passage would come out a third wider.
/// Per label (index 0 unused): whether the room is a corridor, narrow as a corridor
/// (`is_corridor`) and long or sparse as a whole (`shape.rs`).
fn corridor_kinds(
    plane: &Plane,
    labels: &[u32],
    clear_sq: &[u32],
    count: usize,
    cap_m: f64,
    params: &RoomParams,
) -> Vec<bool> {
    let res = plane.resolution_m();
    let mut clear: Vec<Vec<u32>> = vec![Vec::new(); count + 1];
    let mut moments = vec![shape::Moments::default(); count + 1];
    for (p, &l) in labels.iter().enumerate() {
        if l != 0 {
            clear[l as usize].push(clear_sq[p]);
            moments[l as usize].add(plane.center_m(p));
        }
    }
    let mut extents: Vec<shape::Extents> = moments
        .iter()
        .map(|m| shape::Extents::new(m.major_axis()))
        .collect();
    for (p, &l) in labels.iter().enumerate() {
        if l != 0 {
            extents[l as usize].add(plane.center_m(p));
        }
    }
    clear
        .iter_mut()
        .zip(&extents)
        .map(|(c, e)| {
            let area_m2 = plane.area_m2(c.len());
            !c.is_empty()
                && is_corridor(c, area_m2, res, cap_m, params)
                && e.is_long_or_sparse(
                    area_m2,
                    res,
                    params.corridor_min_elongation,
                    CORRIDOR_MAX_FILL,
                )
        })
        .collect()
}

fn is_corridor(
    clear_sq: &mut [u32],
    area_m2: f64,
    res: f64,
    cap_m: f64,
    params: &RoomParams,
) -> bool {
    if clear_sq.is_empty() {
        return false;
    }
    let k = ((clear_sq.len() as f64 * (1.0 - TOP_SHARE)) as usize).min(clear_sq.len() - 1);
    let (_, &mut top, _) = clear_sq.select_nth_unstable(k);
    let width_m = opening::clearance_m(top, res, cap_m) / (0.5 * (1.0 - TOP_SHARE));
    width_m > 0.0
        && width_m <= params.corridor_max_width_m
        && area_m2 / (width_m * width_m) >= params.corridor_min_elongation
}

/// Renumbers the labels `1..=count` in the order of their first cell (lowest row, then
/// column), so ids do not depend on how the steps numbered them. Labels past `u16::MAX`
/// become 0: a grid with that many rooms would need a far smaller room than any real one.
fn renumber(labels: &mut [u32]) -> usize {
    let max = labels.iter().copied().max().unwrap_or(0) as usize;
    let mut map = vec![0u32; max + 1];
    let mut count = 0u32;
    for l in labels.iter_mut() {
        if *l == 0 {
            continue;
        }
        let slot = &mut map[*l as usize];
        if *slot == 0 {
            if count < u32::from(u16::MAX) {
                count += 1;
                *slot = count;
            } else {
                *slot = u32::MAX;
            }
        }
        *l = if *slot == u32::MAX { 0 } else { *slot };
    }
    count as usize
}
