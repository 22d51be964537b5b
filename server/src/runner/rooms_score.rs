//! How well the rooms found match the world's named rooms.
//!
//! Score: the fraction of cells, among those in both a detected room and a true room, whose
//! detected room and true room are each other's best match (the true room holding most of the
//! detected room's cells, and the detected room holding most of the true room's). Merging two
//! true rooms or splitting one both lower it.

use std::collections::HashMap;

use drivers::World;
use serde::Serialize;

use engine::rooms::RoomMap;

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RoomScores {
    pub detected: usize,
    pub doors: usize,
    /// `null` when the world names no rooms.
    pub truth_count: Option<usize>,
    pub match_fraction: Option<f64>,
}

pub fn score(world: &World, rooms: &RoomMap) -> RoomScores {
    let detected = rooms.rooms.len();
    let doors = rooms.doors.len();
    if world.rooms.is_empty() {
        return RoomScores {
            detected,
            doors,
            truth_count: None,
            match_fraction: None,
        };
    }
    let g = rooms.geometry;
    // (detected id, true index) -> cells
    let mut overlap: HashMap<(u16, usize), usize> = HashMap::new();
    for i in 0..g.len() {
        let cell = g.cell_at(i);
        let label = rooms.label_at(cell);
        if label == 0 {
            continue;
        }
        let c = g.center_of(cell);
        let Some(truth) = world.room_index_at([c.x, c.y]) else {
            continue;
        };
        *overlap.entry((label, truth)).or_default() += 1;
    }
    let mut best_truth: HashMap<u16, (usize, usize)> = HashMap::new();
    let mut best_detected: HashMap<usize, (usize, u16)> = HashMap::new();
    let mut total = 0;
    let mut keys: Vec<_> = overlap.iter().map(|(k, v)| (*k, *v)).collect();
    keys.sort_unstable();
    for ((label, truth), n) in keys {
        total += n;
        let e = best_truth.entry(label).or_insert((0, truth));
        if n > e.0 {
            *e = (n, truth);
        }
        let e = best_detected.entry(truth).or_insert((0, label));
        if n > e.0 {
            *e = (n, label);
        }
    }
    let matched: usize = overlap
        .iter()
        .filter(|((label, truth), _)| {
            best_truth.get(label).map(|b| b.1) == Some(*truth)
                && best_detected.get(truth).map(|b| b.1) == Some(*label)
        })
        .map(|(_, n)| *n)
        .sum();
    RoomScores {
        detected,
        doors,
        truth_count: Some(world.rooms.len()),
        match_fraction: Some(if total == 0 {
            0.0
        } else {
            matched as f64 / total as f64
        }),
    }
}
