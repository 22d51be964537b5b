//! Corridor junctions: a passage that joins a corridor from the side, as wide as a corridor
//! itself, holds the disc of door width all along, so the corridor, the passage and the
//! corridor at its other end are one core and come out as one room, with no line between
//! them to call a door (the large suite's connectors of 1.8-1.9 m between corridors of
//! 1.7-2.4 m: up to seven named corridors in one room on the 3,000 m² floor).
//!
//! Each room's cells are classed by the longer of their two runs through the room, along x
//! and along y (the room's cells in a row, in a column): in a corridor along x the row runs
//! are long, in a passage along y the column runs, and the square where they meet goes to
//! the longer of the two. The 4-connected pieces of one class are *strips* when they are
//! long and narrow (`corridor_min_elongation` times as long as wide, at most
//! `corridor_max_width_m` wide, at least `min_room_area_m2`); other pieces join the strip
//! they share the longest border with. Two strips that meet stay apart only at a T: one of
//! them runs on past both ends of the border between them, as a corridor does past a
//! passage's mouth; at an L (a corridor's bend) neither does, and they stay one room.
//!
//! Runs along the grid's axes only: corridors at an angle to the grid are left as they are.

use std::collections::BTreeMap;

use super::merging::RoomMerges;
use super::params::RoomParams;
use super::plane::Plane;

/// A strip runs on past a border's end by at least this to make a T there.
const PAST_END_M: f64 = 0.5;

#[derive(Debug, Clone, Copy)]
struct Piece {
    room: u32,
    /// Classed by its row runs (along x) or its column runs.
    along_x: bool,
    cells: usize,
    lo: [usize; 2],
    hi: [usize; 2],
}

impl Piece {
    fn side_cells(&self, axis: usize) -> usize {
        self.hi[axis] - self.lo[axis] + 1
    }
}

/// Splits, in `labels`, each room that `corridor` (by label) calls corridor-like and whose
/// strips meet at a T into its strips, with fresh labels; returns whether any was. (A room
/// around a table has long narrow strips too, meeting at the table's ends.)
pub(super) fn split_junctions(
    plane: &Plane,
    labels: &mut [u32],
    corridor: &[bool],
    params: &RoomParams,
) -> bool {
    let (w, h) = (plane.width, plane.height);
    let res = plane.resolution_m();
    // Run lengths through each cell, along x (rows: cell (k, y) at y * w + k) and along y.
    let run_x = runs(labels, h, w, |y, k| y * w + k);
    let run_y = runs(labels, w, h, |x, k| k * w + x);
    let along_x = |p: usize| run_x[p] >= run_y[p];

    // The pieces: 4-connected cells of one room and one class.
    let mut piece_of = vec![usize::MAX; labels.len()];
    let mut pieces: Vec<Piece> = Vec::new();
    let mut stack = Vec::new();
    for start in 0..labels.len() {
        if labels[start] == 0 || piece_of[start] != usize::MAX {
            continue;
        }
        let id = pieces.len();
        let (room, class) = (labels[start], along_x(start));
        let mut piece = Piece {
            room,
            along_x: class,
            cells: 0,
            lo: [start % w, start / w],
            hi: [start % w, start / w],
        };
        piece_of[start] = id;
        stack.push(start);
        while let Some(p) = stack.pop() {
            piece.cells += 1;
            let (x, y) = (p % w, p / w);
            piece.lo = [piece.lo[0].min(x), piece.lo[1].min(y)];
            piece.hi = [piece.hi[0].max(x), piece.hi[1].max(y)];
            // Labelled cells are floor, never on the frame: the neighbours exist.
            for q in plane.neighbours4(p) {
                if labels[q] == room && piece_of[q] == usize::MAX && along_x(q) == class {
                    piece_of[q] = id;
                    stack.push(q);
                }
            }
        }
        pieces.push(piece);
    }
    let max_width_cells = params.corridor_max_width_m / res;
    let min_cells = params.min_room_area_m2 / (res * res);
    let is_strip = |piece: &Piece| {
        let (long, across) = if piece.along_x { (0, 1) } else { (1, 0) };
        let (long, across) = (
            piece.side_cells(long) as f64,
            piece.side_cells(across) as f64,
        );
        piece.cells as f64 >= min_cells
            && across <= max_width_cells
            && long >= params.corridor_min_elongation * across
    };
    let strips: Vec<bool> = pieces.iter().map(is_strip).collect();
    if strips.iter().filter(|&&s| s).count() < 2 {
        return false;
    }

    // Borders between pieces: (lower piece, higher piece) -> border cells' bounding box.
    let mut borders: BTreeMap<[usize; 2], ([usize; 2], [usize; 2])> = BTreeMap::new();
    for p in 0..labels.len() {
        let a = piece_of[p];
        if a == usize::MAX {
            continue;
        }
        for q in [p + 1, p + w] {
            let b = piece_of[q];
            if b == usize::MAX || b == a || pieces[b].room != pieces[a].room {
                continue;
            }
            let (x, y) = (p % w, p / w);
            let entry = borders
                .entry([a.min(b), a.max(b)])
                .or_insert(([x, y], [x, y]));
            entry.0 = [entry.0[0].min(x), entry.0[1].min(y)];
            entry.1 = [entry.1[0].max(x), entry.1[1].max(y)];
        }
    }

    // Groups of pieces, by a union-find over piece indices (as labels from 1).
    let piece_labels: Vec<u32> = (1..=pieces.len() as u32).collect();
    let mut groups = RoomMerges::new(&piece_labels);
    // Each piece that is no strip joins the neighbour it shares the longest border with.
    let mut best: Vec<Option<(usize, usize)>> = vec![None; pieces.len()];
    for (&[a, b], (lo, hi)) in &borders {
        let length = (hi[0] - lo[0]).max(hi[1] - lo[1]) + 1;
        for (me, other) in [(a, b), (b, a)] {
            if best[me].is_none_or(|kept| (length, other) > kept) {
                best[me] = Some((length, other));
            }
        }
    }
    for (i, b) in best.iter().enumerate() {
        if let (false, Some((_, other))) = (strips[i], b) {
            groups.merge(i as u32 + 1, *other as u32 + 1);
        }
    }
    // A room that is not corridor-like stays whole.
    for [a, b] in borders.keys() {
        if corridor.get(pieces[*a].room as usize) != Some(&true) {
            groups.merge(*a as u32 + 1, *b as u32 + 1);
        }
    }
    // Pieces no strip reached are one with what they touch.
    let mut has_strip = vec![false; pieces.len() + 1];
    for (i, &strip) in strips.iter().enumerate() {
        if strip {
            has_strip[groups.find(i as u32 + 1) as usize] = true;
        }
    }
    for [a, b] in borders.keys() {
        let (ga, gb) = (groups.find(*a as u32 + 1), groups.find(*b as u32 + 1));
        if !has_strip[ga as usize] || !has_strip[gb as usize] {
            groups.merge(ga, gb);
        }
    }
    // Two strips that meet stay apart only at a T.
    let past_end = (PAST_END_M / res).ceil() as usize;
    for (&[a, b], (lo, hi)) in &borders {
        if !(strips[a] && strips[b]) {
            continue;
        }
        let runs_past = |piece: &Piece| {
            // Along the border's own direction: x if the border is wider along x.
            let axis = if hi[0] - lo[0] >= hi[1] - lo[1] { 0 } else { 1 };
            piece.lo[axis] + past_end <= lo[axis] && piece.hi[axis] >= hi[axis] + past_end
        };
        if !(runs_past(&pieces[a]) || runs_past(&pieces[b])) {
            groups.merge(a as u32 + 1, b as u32 + 1);
        }
    }
    let mut group_of = piece_labels.clone();
    groups.apply(&mut group_of);

    // A room splits when its pieces fall into more than one group: fresh labels for all but
    // the group of its first piece.
    let mut first_group = vec![0u32; labels.iter().copied().max().unwrap_or(0) as usize + 1];
    let mut fresh = vec![0u32; pieces.len() + 1];
    let mut next = first_group.len() as u32;
    let mut split = false;
    for (i, piece) in pieces.iter().enumerate() {
        let g = group_of[i];
        let first = &mut first_group[piece.room as usize];
        if *first == 0 {
            *first = g;
        }
        if g != *first && fresh[g as usize] == 0 {
            fresh[g as usize] = next;
            next += 1;
            split = true;
        }
    }
    if split {
        for p in 0..labels.len() {
            let i = piece_of[p];
            if i != usize::MAX {
                let f = fresh[group_of[i] as usize];
                if f != 0 {
                    labels[p] = f;
                }
            }
        }
    }
    split
}

/// Per cell, the length of the run of equal non-zero labels through it along `lines` lines of
/// `length` cells each, `index(line, k)` the cell at `k` on `line` (0 where unlabelled).
fn runs(
    labels: &[u32],
    lines: usize,
    length: usize,
    index: impl Fn(usize, usize) -> usize,
) -> Vec<u32> {
    let mut out = vec![0u32; labels.len()];
    for line in 0..lines {
        let mut k = 0;
        while k < length {
            let l = labels[index(line, k)];
            let start = k;
            while k < length && labels[index(line, k)] == l {
                k += 1;
            }
            if l != 0 {
                for m in start..k {
                    out[index(line, m)] = (k - start) as u32;
                }
            }
        }
    }
    out
}
