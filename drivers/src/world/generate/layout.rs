//! The building's outline: its size from the floor area, and its horizontal stripes. From
//! south to north a stripe of rooms, a corridor, two stripes of rooms back to back, a corridor,
//! ... and a last stripe of rooms: every room faces one corridor, as in most office floors.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::rect::Cm;

/// A corridor and a band of rooms take about this much of the building's depth per corridor
/// (two 5.5 m rooms and a 2 m corridor).
const STRIPE_PER_CORRIDOR_CM: f64 = 1300.0;

/// The building's width and depth, and the stripes' extents in y.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Outline {
    pub width: Cm,
    pub height: Cm,
    /// `(y0, y1)` of each corridor, south to north.
    pub corridors: Vec<(Cm, Cm)>,
    /// `(y0, y1)` of each band of rooms, south to north: band `2i` lies south of corridor
    /// `i` (its doors on its north wall), band `2i + 1` north of it.
    pub bands: Vec<(Cm, Cm)>,
}

impl Outline {
    pub fn new(area_m2: f64, rng: &mut ChaCha8Rng) -> Self {
        let aspect = rng.random_range(1.2..=1.8);
        // Whole decimetres, so that every later coordinate is too.
        let width = ((area_m2 * aspect).sqrt() * 10.0).round() as Cm * 10;
        let height = ((area_m2 * 1e4 / width as f64) / 10.0).round() as Cm * 10;
        let n = ((height as f64 / STRIPE_PER_CORRIDOR_CM).round() as usize).max(1);
        let corridor_widths: Vec<Cm> = (0..n)
            .map(|i| {
                // The middle one is the spine, a little wider.
                let (lo, hi) = if i == n / 2 { (20, 24) } else { (16, 20) };
                rng.random_range(lo..=hi) * 10
            })
            .collect();
        let weights: Vec<Cm> = (0..2 * n).map(|_| rng.random_range(85..=115)).collect();
        let total_weight: Cm = weights.iter().sum();
        let floor_for_rooms = height - corridor_widths.iter().sum::<Cm>();
        // Band depths in decimetres, the last taking what rounding left.
        let mut depths: Vec<Cm> = weights
            .iter()
            .map(|w| floor_for_rooms * w / total_weight / 10 * 10)
            .collect();
        let used: Cm = depths.iter().sum();
        if let Some(last) = depths.last_mut() {
            *last += floor_for_rooms - used;
        }
        let (mut corridors, mut bands) = (Vec::new(), Vec::new());
        let mut y = 0;
        for (i, &cw) in corridor_widths.iter().enumerate() {
            bands.push((y, y + depths[2 * i]));
            y += depths[2 * i];
            corridors.push((y, y + cw));
            y += cw;
            bands.push((y, y + depths[2 * i + 1]));
            y += depths[2 * i + 1];
        }
        Self {
            width,
            height,
            corridors,
            bands,
        }
    }
}
