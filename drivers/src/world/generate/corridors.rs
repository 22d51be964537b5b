//! The corridor network on the outline: each corridor's extent along x (to the outer wall, a
//! dead end, or stopping at an end room), connectors between neighbouring corridors through
//! the two bands of rooms between them (two between a pair make a loop), and dead-end stubs
//! from the outermost corridors to the outer wall.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::layout::Outline;
use super::rect::{Cm, Rect};

/// A room between a cut and the end of its band is at least this wide.
const MIN_SEGMENT_CM: Cm = 300;

/// A corridor along x, with rooms on both sides.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Hall {
    pub rect: Rect,
    /// Rooms at its west and east ends (`None`: it runs to the outer wall, a dead end).
    pub end_rooms: [Option<Rect>; 2],
}

/// A corridor along y: between two halls, or a stub from a hall to the outer wall.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Connector {
    pub rect: Rect,
    /// The bands it cuts through.
    pub bands: Vec<usize>,
    /// A stub: it ends at the outer wall.
    pub dead_end: bool,
}

#[derive(Debug, Clone, PartialEq)]
pub(super) struct Network {
    pub halls: Vec<Hall>,
    pub connectors: Vec<Connector>,
}

impl Network {
    pub fn new(outline: &Outline, rng: &mut ChaCha8Rng) -> Self {
        let n = outline.corridors.len();
        let halls: Vec<Hall> = outline
            .corridors
            .iter()
            .enumerate()
            .map(|(i, &(y0, y1))| {
                // The spine runs from wall to wall; others may stop at a room at either end.
                let mut end = |spine: bool| {
                    (!spine && rng.random_bool(0.5)).then(|| rng.random_range(40..=70) * 10)
                };
                let (west, east) = (end(i == n / 2), end(i == n / 2));
                let (south, north) = (outline.bands[2 * i].0, outline.bands[2 * i + 1].1);
                let x0 = west.unwrap_or(0);
                let x1 = outline.width - east.unwrap_or(0);
                Hall {
                    rect: Rect::new(x0, y0, x1, y1),
                    end_rooms: [
                        west.map(|w| Rect::new(0, south, w, north)),
                        east.map(|w| Rect::new(outline.width - w, south, outline.width, north)),
                    ],
                }
            })
            .collect();
        let mut connectors = Vec::new();
        for i in 0..n.saturating_sub(1) {
            let (a, b) = (&halls[i].rect, &halls[i + 1].rect);
            // The first pair always gets two: the building has at least one loop.
            let count = if i == 0 || rng.random_bool(0.5) { 2 } else { 1 };
            let range = (a.x0.max(b.x0), a.x1.min(b.x1));
            for (x0, x1) in cuts(range, count, rng) {
                connectors.push(Connector {
                    rect: Rect::new(x0, a.y1, x1, b.y0),
                    bands: vec![2 * i + 1, 2 * i + 2],
                    dead_end: false,
                });
            }
        }
        // Stubs into the outermost bands; a one-corridor building always gets one, so that it
        // has a branch and a dead end.
        let south_stub = rng.random_bool(0.5);
        let north_stub = rng.random_bool(0.5) || (n == 1 && !south_stub);
        if south_stub {
            let hall = &halls[0].rect;
            if let Some((x0, x1)) = cuts((hall.x0, hall.x1), 1, rng).pop() {
                connectors.push(Connector {
                    rect: Rect::new(x0, 0, x1, hall.y0),
                    bands: vec![0],
                    dead_end: true,
                });
            }
        }
        if north_stub {
            let hall = &halls[n - 1].rect;
            if let Some((x0, x1)) = cuts((hall.x0, hall.x1), 1, rng).pop() {
                connectors.push(Connector {
                    rect: Rect::new(x0, hall.y1, x1, outline.height),
                    bands: vec![2 * n - 1],
                    dead_end: true,
                });
            }
        }
        Self { halls, connectors }
    }

    /// The x-ranges connectors take out of band `band`, west to east.
    pub fn cuts_of(&self, band: usize) -> Vec<(Cm, Cm)> {
        let mut cuts: Vec<(Cm, Cm)> = self
            .connectors
            .iter()
            .filter(|c| c.bands.contains(&band))
            .map(|c| (c.rect.x0, c.rect.x1))
            .collect();
        cuts.sort_unstable();
        cuts
    }
}

/// `count` corridor-wide x-ranges in `range`, one per equal slot, each leaving at least
/// [`MIN_SEGMENT_CM`] of rooms on both sides; fewer when the range is too short.
fn cuts(range: (Cm, Cm), count: usize, rng: &mut ChaCha8Rng) -> Vec<(Cm, Cm)> {
    let slot = (range.1 - range.0) / count.max(1) as Cm;
    let mut out = Vec::new();
    for k in 0..count as Cm {
        let width = rng.random_range(16..=20) * 10;
        let lo = range.0 + k * slot + MIN_SEGMENT_CM;
        let hi = range.0 + (k + 1) * slot - MIN_SEGMENT_CM - width;
        // Whole decimetres, inside [lo, hi].
        let (lo_dm, hi_dm) = ((lo + 9).div_euclid(10), hi.div_euclid(10));
        if hi_dm >= lo_dm {
            let x0 = rng.random_range(lo_dm..=hi_dm) * 10;
            out.push((x0, x0 + width));
        }
    }
    out
}
