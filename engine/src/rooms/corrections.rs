//! The operator's corrections of the rooms: rename one, merge two, split one along a line.
//!
//! Rooms are segmented again from the map every few seconds, and their ids are only the order
//! of their first cells: an id names a room for one segmentation. So a correction is kept in
//! terms that outlive it, points of the map frame, and applied in the operator's order after
//! every segmentation, before the rooms' outlines, doors and figures are made:
//!
//! - **Rename**: the room holding the point (a seed deep inside the room renamed) is called
//!   the name; a later rename of the same room wins.
//! - **Merge**: the rooms holding the two seeds are one (the lower label kept).
//! - **Split**: every room the segment divides is cut along it: the cells it crosses (a
//!   4-connected line) part the room's cells, each piece of at least [`MIN_PIECE_M2`] becomes
//!   a room (the largest keeps the label), and the line's own cells join the piece beside
//!   them. A segment that ends inside the floor divides nothing: it must cross the room from
//!   wall to wall.
//!
//! A seed that lands in no room (the map changed under it) leaves its correction dormant,
//! kept, until the map puts a room there again.

use std::collections::BTreeSet;

use nalgebra::Point2;
use serde::{Deserialize, Serialize};

use super::merging::RoomMerges;
use super::RoomMap;
use crate::map::geometry::GridGeometry;

/// Corrections kept at most.
pub const MAX_ROOM_CORRECTIONS: usize = 256;
/// Names are at most this many characters.
pub const MAX_NAME_CHARS: usize = 64;
/// Coordinates further from the origin than this are refused (no map is that large).
pub const MAX_COORDINATE_M: f64 = 10_000.0;
/// A split line is at least this long and at most `MAX_SPLIT_M`.
pub const MIN_SPLIT_M: f64 = 0.1;
pub const MAX_SPLIT_M: f64 = 200.0;
/// A piece of a split room smaller than this stays with the largest piece: a line that
/// grazes a corner does not make a room of it.
pub const MIN_PIECE_M2: f64 = 0.25;

/// One correction, in map-frame points (metres).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum RoomCorrection {
    Rename { at_m: [f64; 2], name: String },
    Merge { a_m: [f64; 2], b_m: [f64; 2] },
    Split { from_m: [f64; 2], to_m: [f64; 2] },
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RoomCorrectionError {
    #[error("no room {0}")]
    UnknownRoom(u16),
    #[error("name: {0}")]
    BadName(String),
    #[error("{field}: ({x}, {y}) is not a finite point within {MAX_COORDINATE_M} m of the origin")]
    BadPoint { field: &'static str, x: f64, y: f64 },
    #[error("the split line is {0:.2} m long: it must be {MIN_SPLIT_M} to {MAX_SPLIT_M} m")]
    BadLength(f64),
    #[error("rooms {0} and {1} are one room already")]
    SameRoom(u16, u16),
    #[error("rooms {0} and {1} do not meet: only rooms that share a door or a wall line merge")]
    NotNeighbours(u16, u16),
    #[error("the line does not cut room {0} in two: draw it across the room from wall to wall")]
    NoCut(u16),
    #[error("{MAX_ROOM_CORRECTIONS} room corrections already: no more are kept")]
    TooMany,
}

/// The operator's room corrections, in order.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct RoomCorrections {
    list: Vec<RoomCorrection>,
}

/// A name as the operator may give it: trimmed, 1 to 64 characters, no control characters.
pub fn check_name(name: &str) -> Result<String, RoomCorrectionError> {
    let name = name.trim();
    let chars = name.chars().count();
    if chars == 0 {
        return Err(RoomCorrectionError::BadName("must not be empty".into()));
    }
    if chars > MAX_NAME_CHARS {
        return Err(RoomCorrectionError::BadName(format!(
            "{chars} characters, at most {MAX_NAME_CHARS}"
        )));
    }
    if name.chars().any(char::is_control) {
        return Err(RoomCorrectionError::BadName(
            "must not hold control characters".into(),
        ));
    }
    Ok(name.to_string())
}

fn check_point(field: &'static str, p: [f64; 2]) -> Result<(), RoomCorrectionError> {
    if p.iter()
        .all(|v| v.is_finite() && v.abs() <= MAX_COORDINATE_M)
    {
        Ok(())
    } else {
        Err(RoomCorrectionError::BadPoint {
            field,
            x: p[0],
            y: p[1],
        })
    }
}

impl RoomCorrection {
    /// Room `id` of `rooms` (the rooms as last segmented and corrected) is to be called
    /// `name`: the correction, its seed deep in the room.
    pub fn rename(rooms: &RoomMap, id: u16, name: &str) -> Result<Self, RoomCorrectionError> {
        let name = check_name(name)?;
        let at_m = seed_of(rooms, id).ok_or(RoomCorrectionError::UnknownRoom(id))?;
        Ok(Self::Rename { at_m, name })
    }

    /// Rooms `a` and `b` of `rooms` are to be one; they must meet.
    pub fn merge(rooms: &RoomMap, a: u16, b: u16) -> Result<Self, RoomCorrectionError> {
        let a_m = seed_of(rooms, a).ok_or(RoomCorrectionError::UnknownRoom(a))?;
        let b_m = seed_of(rooms, b).ok_or(RoomCorrectionError::UnknownRoom(b))?;
        if a == b {
            return Err(RoomCorrectionError::SameRoom(a, b));
        }
        let pair = [a.min(b), a.max(b)];
        if !rooms.doors.iter().any(|d| d.rooms == pair) {
            return Err(RoomCorrectionError::NotNeighbours(a, b));
        }
        Ok(Self::Merge { a_m, b_m })
    }

    /// Room `id` of `rooms` is to be cut along the segment `from_m`-`to_m`, which must
    /// divide it.
    pub fn split(
        rooms: &RoomMap,
        id: u16,
        from_m: [f64; 2],
        to_m: [f64; 2],
    ) -> Result<Self, RoomCorrectionError> {
        let split = Self::Split { from_m, to_m };
        split.check()?;
        if rooms.room(id).is_none() {
            return Err(RoomCorrectionError::UnknownRoom(id));
        }
        let mut labels: Vec<u32> = rooms.labels.iter().map(|&l| u32::from(l)).collect();
        let divided = split_labels(&rooms.geometry, &mut labels, from_m, to_m);
        if !divided.contains(&u32::from(id)) {
            return Err(RoomCorrectionError::NoCut(id));
        }
        Ok(split)
    }

    /// The checks that need no map: finite points, a split's length, a name's.
    pub fn check(&self) -> Result<(), RoomCorrectionError> {
        match self {
            Self::Rename { at_m, name } => {
                check_point("at", *at_m)?;
                check_name(name).map(|_| ())
            }
            Self::Merge { a_m, b_m } => {
                check_point("a", *a_m)?;
                check_point("b", *b_m)
            }
            Self::Split { from_m, to_m } => {
                check_point("from", *from_m)?;
                check_point("to", *to_m)?;
                let length_m = (to_m[0] - from_m[0]).hypot(to_m[1] - from_m[1]);
                if !(MIN_SPLIT_M..=MAX_SPLIT_M).contains(&length_m) {
                    return Err(RoomCorrectionError::BadLength(length_m));
                }
                Ok(())
            }
        }
    }
}

impl RoomCorrections {
    pub fn list(&self) -> &[RoomCorrection] {
        &self.list
    }

    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    /// Keeps `c` (checked again, cheaply: it may come from elsewhere than the constructors).
    pub fn push(&mut self, c: RoomCorrection) -> Result<(), RoomCorrectionError> {
        c.check()?;
        if self.list.len() >= MAX_ROOM_CORRECTIONS {
            return Err(RoomCorrectionError::TooMany);
        }
        self.list.push(c);
        Ok(())
    }

    /// Splits and merges, in order, on `labels` (a room label per cell of `geometry`, 0 for
    /// none); whether any label changed.
    pub(super) fn apply(&self, geometry: &GridGeometry, labels: &mut [u32]) -> bool {
        let mut changed = false;
        let mut merges = RoomMerges::new(labels);
        for c in &self.list {
            match c {
                RoomCorrection::Merge { a_m, b_m } => {
                    let (a, b) = (
                        label_near(geometry, labels, *a_m),
                        label_near(geometry, labels, *b_m),
                    );
                    if a != 0 && b != 0 {
                        merges.merge(a, b);
                    }
                }
                RoomCorrection::Split { from_m, to_m } => {
                    // The merges so far first: the split cuts the rooms as they are now.
                    changed |= std::mem::replace(&mut merges, RoomMerges::new(&[])).apply(labels);
                    changed |= !split_labels(geometry, labels, *from_m, *to_m).is_empty();
                    merges = RoomMerges::new(labels);
                }
                RoomCorrection::Rename { .. } => {}
            }
        }
        changed | merges.apply(labels)
    }

    /// The names, on the final rooms (`labels` over `geometry`, `rooms[k]` with label k + 1).
    pub(super) fn name(&self, geometry: &GridGeometry, labels: &[u16], rooms: &mut [super::Room]) {
        for c in &self.list {
            if let RoomCorrection::Rename { at_m, name } = c {
                let l = label_near(geometry, labels, *at_m);
                if let Some(room) = (l as usize).checked_sub(1).and_then(|k| rooms.get_mut(k)) {
                    room.name = Some(name.clone());
                }
            }
        }
    }
}

/// A point deep in room `id`: of its cells whose neighbours two cells away (the four
/// directions) are in it too, the one nearest its centroid; else its cell nearest the
/// centroid. What names the room across segmentations.
pub fn seed_of(rooms: &RoomMap, id: u16) -> Option<[f64; 2]> {
    let room = rooms.room(id)?;
    let g = &rooms.geometry;
    let c = Point2::new(room.centroid_m[0], room.centroid_m[1]);
    let mut best: Option<(bool, f64, usize)> = None;
    for (i, &l) in rooms.labels.iter().enumerate() {
        if l != id {
            continue;
        }
        let cell = g.cell_at(i);
        let deep = [[2, 0], [-2, 0], [0, 2], [0, -2]]
            .iter()
            .all(|[dx, dy]| rooms.label_at([cell[0] + dx, cell[1] + dy]) == id);
        let d = (g.center_of(cell) - c).norm();
        let better = match best {
            None => true,
            Some((bd, bdist, _)) => (deep && !bd) || (deep == bd && d < bdist),
        };
        if better {
            best = Some((deep, d, i));
        }
    }
    best.map(|(_, _, i)| {
        let p = g.center_of(g.cell_at(i));
        [p.x, p.y]
    })
}

/// The label at a point, or the nearest non-zero one within two cells (a seed on a cell the
/// new segmentation gave a doorway).
fn label_near<L: Copy + Into<u32>>(geometry: &GridGeometry, labels: &[L], at_m: [f64; 2]) -> u32 {
    let cell = geometry.cell_of(Point2::new(at_m[0], at_m[1]));
    let at = |dx: i64, dy: i64| {
        geometry
            .index([cell[0] + dx, cell[1] + dy])
            .and_then(|i| labels.get(i))
            .map_or(0, |&l| l.into())
    };
    let mut best = (at(0, 0), 0);
    if best.0 != 0 {
        return best.0;
    }
    for dy in -2i64..=2 {
        for dx in -2i64..=2 {
            let l = at(dx, dy);
            let d2 = dx * dx + dy * dy;
            if l != 0 && (best.0 == 0 || d2 < best.1) {
                best = (l, d2);
            }
        }
    }
    best.0
}

/// The local cells (column, row) a segment crosses, as a 4-connected line clipped to the grid.
fn line_cells(geometry: &GridGeometry, from_m: [f64; 2], to_m: [f64; 2]) -> Vec<usize> {
    let res = geometry.resolution_m;
    let length_m = (to_m[0] - from_m[0]).hypot(to_m[1] - from_m[1]);
    // Samples an eighth of a cell apart: every cell the line passes through deeper than that.
    let steps = ((length_m / res * 8.0).ceil() as usize).clamp(1, 1 << 20);
    let mut out = Vec::new();
    let mut last: Option<[i64; 2]> = None;
    let add = |cell: [i64; 2], out: &mut Vec<usize>| {
        if let Some(i) = geometry.index(cell) {
            if out.last() != Some(&i) {
                out.push(i);
            }
        }
    };
    for k in 0..=steps {
        let t = k as f64 / steps as f64;
        let p = Point2::new(
            from_m[0] + t * (to_m[0] - from_m[0]),
            from_m[1] + t * (to_m[1] - from_m[1]),
        );
        let cell = geometry.cell_of(p);
        if let Some(prev) = last {
            if prev == cell {
                continue;
            }
            // A diagonal step: both cells of the corner, so no 4-connected path slips through.
            if prev[0] != cell[0] && prev[1] != cell[1] {
                add([cell[0], prev[1]], &mut out);
                add([prev[0], cell[1]], &mut out);
            }
        }
        add(cell, &mut out);
        last = Some(cell);
    }
    out
}

/// Cuts every room the segment divides; the labels it divided.
fn split_labels(
    geometry: &GridGeometry,
    labels: &mut [u32],
    from_m: [f64; 2],
    to_m: [f64; 2],
) -> BTreeSet<u32> {
    let (w, h) = (geometry.width, geometry.height);
    let mut divided = BTreeSet::new();
    if labels.len() != w * h {
        return divided;
    }
    let line = line_cells(geometry, from_m, to_m);
    let mut on_line = vec![false; labels.len()];
    for &i in &line {
        on_line[i] = true;
    }
    let cut: BTreeSet<u32> = line
        .iter()
        .map(|&i| labels[i])
        .filter(|&l| l != 0)
        .collect();
    let min_piece =
        (MIN_PIECE_M2 / (geometry.resolution_m * geometry.resolution_m)).ceil() as usize;
    let mut next = labels.iter().copied().max().unwrap_or(0);
    let neighbours = |i: usize| {
        let (x, y) = (i % w, i / w);
        [
            (x > 0).then(|| i - 1),
            (x + 1 < w).then(|| i + 1),
            (y > 0).then(|| i - w),
            (y + 1 < h).then(|| i + w),
        ]
    };
    for l in cut {
        // The pieces of room l off the line, 4-connected.
        // u32: a building-sized map's pieces in half the memory of usize.
        let mut piece = vec![u32::MAX; labels.len()];
        let mut pieces: Vec<Vec<usize>> = Vec::new();
        for start in 0..labels.len() {
            if labels[start] != l || on_line[start] || piece[start] != u32::MAX {
                continue;
            }
            let k = pieces.len() as u32;
            let mut cells = vec![start];
            piece[start] = k;
            let mut head = 0;
            while head < cells.len() {
                let i = cells[head];
                head += 1;
                for j in neighbours(i).into_iter().flatten() {
                    if labels[j] == l && !on_line[j] && piece[j] == u32::MAX {
                        piece[j] = k;
                        cells.push(j);
                    }
                }
            }
            pieces.push(cells);
        }
        let large: Vec<usize> = (0..pieces.len())
            .filter(|&k| pieces[k].len() >= min_piece)
            .collect();
        if large.len() < 2 {
            continue;
        }
        divided.insert(l);
        let keep = large
            .iter()
            .copied()
            .max_by_key(|&k| (pieces[k].len(), usize::MAX - k));
        for &k in &large {
            if Some(k) == keep {
                continue;
            }
            next = next.saturating_add(1);
            for &i in &pieces[k] {
                labels[i] = next;
            }
        }
        // The line's cells of room l join a piece beside them, wave by wave.
        let mut pending: Vec<usize> = line.iter().copied().filter(|&i| labels[i] == l).collect();
        while !pending.is_empty() {
            let joins: Vec<(usize, u32)> = pending
                .iter()
                .filter_map(|&i| {
                    let j = neighbours(i)
                        .into_iter()
                        .flatten()
                        .find(|&j| piece[j] != u32::MAX)?;
                    Some((i, labels[j]))
                })
                .collect();
            if joins.is_empty() {
                break;
            }
            for &(i, label) in &joins {
                labels[i] = label;
                piece[i] = 0;
            }
            pending.retain(|&i| piece[i] == u32::MAX);
        }
    }
    divided
}

#[cfg(test)]
mod tests;
