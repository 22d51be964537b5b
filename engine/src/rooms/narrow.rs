//! Narrow floor: what the discs of the opening do not reach (doorways, passages narrower than
//! a door, closets, and slivers in the corners of rooms), settled one 4-connected component at
//! a time.
//!
//! - as large as a room: a room of its own (a narrow passage or a small room);
//! - else, touching the wide space of two or more cores: a doorway, shared out between them
//!   by a wavefront from their sides, so that they meet across the doorway;
//! - else, touching one core: part of that core's room (a corner sliver, an alcove, a closet
//!   behind a door);
//! - else: floor in no room.
//!
//! Two narrow components are never 4-adjacent (they would be one), so each is settled
//! against the cores alone, in any order.

use std::collections::VecDeque;

use super::params::RoomParams;
use super::plane::Plane;

/// Labels the narrow floor (free cells labelled 0) in place; rooms of their own get labels
/// after the largest one in use.
pub(super) fn settle_narrow(plane: &Plane, labels: &mut [u32], params: &RoomParams) {
    let mut next = labels.iter().copied().max().unwrap_or(0);
    let mut seen = vec![false; plane.len()];
    let mut stack = Vec::new();
    let mut component = Vec::new();
    let mut touching: Vec<(u32, usize)> = Vec::new();
    let mut seeds = Vec::new();
    let mut queue = VecDeque::new();
    for start in 0..plane.len() {
        if !plane.free[start] || labels[start] != 0 || seen[start] {
            continue;
        }
        seen[start] = true;
        stack.push(start);
        component.clear();
        touching.clear();
        while let Some(p) = stack.pop() {
            component.push(p);
            for n in plane.neighbours4(p) {
                if !plane.free[n] {
                    continue;
                }
                let l = labels[n];
                if l != 0 {
                    match touching.iter_mut().find(|(t, _)| *t == l) {
                        Some((_, count)) => *count += 1,
                        None => touching.push((l, 1)),
                    }
                } else if !seen[n] {
                    seen[n] = true;
                    stack.push(n);
                }
            }
        }

        if plane.area_m2(component.len()) >= params.min_room_area_m2 {
            next = next.saturating_add(1);
            for &p in &component {
                labels[p] = next;
            }
        } else if touching.len() == 1 {
            let l = touching[0].0;
            for &p in &component {
                labels[p] = l;
            }
        } else if touching.len() >= 2 {
            // Seeds first, from the cores' labels alone: once the wavefront starts, labelled
            // neighbours may be this component's own cells.
            seeds.clear();
            for &p in &component {
                let side = plane
                    .neighbours4(p)
                    .into_iter()
                    .map(|n| labels[n])
                    .find(|&l| l != 0);
                if let Some(l) = side {
                    seeds.push((p, l));
                }
            }
            for &(p, l) in &seeds {
                labels[p] = l;
                queue.push_back(p);
            }
            while let Some(p) = queue.pop_front() {
                let l = labels[p];
                for n in plane.neighbours4(p) {
                    // Unlabelled floor next to this component's cells is this component.
                    if plane.free[n] && labels[n] == 0 {
                        labels[n] = l;
                        queue.push_back(n);
                    }
                }
            }
        }
    }
}
