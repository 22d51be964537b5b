//! The walls: the outer wall and every room's four sides, merged line by line so that a wall
//! two rooms share is one segment, with the doors cut out of them.

use std::collections::BTreeMap;

use super::doors::Doors;
use super::layout::Outline;
use super::rect::{Cm, Rect};
use super::rooms::Room;

/// Wall segments `[[x0, y0], [x1, y1]]` in cm, in a fixed order (horizontal lines south to
/// north, then vertical ones west to east, each west/south first).
pub(super) fn walls(outline: &Outline, rooms: &[Room], doors: &Doors) -> Vec<[[Cm; 2]; 2]> {
    // (horizontal, line coordinate) -> intervals along the line.
    let mut lines: BTreeMap<(bool, Cm), Vec<(Cm, Cm)>> = BTreeMap::new();
    let outer = Rect::new(0, 0, outline.width, outline.height);
    let sides = std::iter::once(outer)
        .chain(rooms.iter().map(|r| r.rect))
        .flat_map(|r| r.sides())
        .chain(doors.narrowings.iter().copied());
    for [a, b] in sides {
        let horizontal = a[1] == b[1];
        let (at, p, q) = if horizontal {
            (a[1], a[0], b[0])
        } else {
            (a[0], a[1], b[1])
        };
        lines
            .entry((!horizontal, at))
            .or_default()
            .push((p.min(q), p.max(q)));
    }
    let mut out = Vec::new();
    for ((vertical, at), intervals) in lines {
        let horizontal = !vertical;
        let holes: Vec<(Cm, Cm)> = doors
            .openings
            .iter()
            .map(|(o, _)| o)
            .filter(|o| o.horizontal == horizontal && o.at == at)
            .map(|o| (o.from, o.to))
            .collect();
        for (p, q) in subtract(&union(intervals), &holes) {
            out.push(if horizontal {
                [[p, at], [q, at]]
            } else {
                [[at, p], [at, q]]
            });
        }
    }
    out
}

/// Overlapping or touching intervals merged, sorted.
fn union(mut intervals: Vec<(Cm, Cm)>) -> Vec<(Cm, Cm)> {
    intervals.sort_unstable();
    let mut out: Vec<(Cm, Cm)> = Vec::new();
    for (a, b) in intervals {
        match out.last_mut() {
            Some(last) if a <= last.1 => last.1 = last.1.max(b),
            _ => out.push((a, b)),
        }
    }
    out
}

/// `intervals` (sorted, disjoint) without `holes`; pieces of zero length dropped.
fn subtract(intervals: &[(Cm, Cm)], holes: &[(Cm, Cm)]) -> Vec<(Cm, Cm)> {
    let mut out = Vec::new();
    for &(a, b) in intervals {
        let mut pieces = vec![(a, b)];
        for &(h0, h1) in holes {
            pieces = pieces
                .into_iter()
                .flat_map(|(p, q)| {
                    if h1 <= p || h0 >= q {
                        vec![(p, q)]
                    } else {
                        [(p, h0), (h1, q)]
                            .into_iter()
                            .filter(|(s, e)| e > s)
                            .collect()
                    }
                })
                .collect();
        }
        out.extend(pieces);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shared_walls_merge_and_doors_cut_them() {
        assert_eq!(union(vec![(5, 9), (0, 5), (12, 14)]), [(0, 9), (12, 14)]);
        assert_eq!(
            subtract(&[(0, 100), (200, 300)], &[(40, 60), (180, 210), (290, 300)]),
            [(0, 40), (60, 100), (210, 290)]
        );
    }
}
