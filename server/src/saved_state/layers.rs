//! The grid's layers as images (docs/saved-state.md "Layers"): the first row of every image is
//! the map's top row (largest y), as in map_server's PGM, and pixel (col, row) is engine cell
//! (col, height - 1 - row) of the geometry in `state.json`.
//!
//! - `view.pgm`, `trodden.pgm`: 8-bit, 255 where the camera has seen the cell (where the
//!   robot's centre has passed), 0 elsewhere.
//! - `log_odds.pgm`: 16-bit, the cell's log-odds `l` as `round((l - min) / (max - min) * 65535)`
//!   over the grid's `[min, max]` (`state.json`'s `grid.log_odds_min`/`max`).
//! - `hits.ppm`: 16-bit RGB, where in the cell the laser's hits landed: red and green the mean
//!   offset from the cell's centre in x and y as `round((offset / resolution + 0.5) * 65535)`,
//!   blue the hits' weight as `round(weight / 4096 * 65535)`; all 0 where nothing hit.

use engine::map::geometry::GridGeometry;
use engine::GridState;

use super::netpbm::{self, Image};

pub const MAX16: f64 = 65_535.0;
/// The weight a cell's hit point remembers at most (engine `map/grid.rs`).
pub const MAX_HIT_WEIGHT: f64 = 4096.0;

/// Engine cell index of image pixel `p` (row-major, top row first).
fn cell_of_pixel(g: &GridGeometry, p: usize) -> usize {
    let (col, row) = (p % g.width, p / g.width);
    (g.height - 1 - row) * g.width + col
}

fn flipped<T: Copy>(g: &GridGeometry, cells: &[T], f: impl Fn(T) -> u16) -> Vec<u16> {
    (0..g.len())
        .map(|p| f(cells[cell_of_pixel(g, p)]))
        .collect()
}

pub fn bools_pgm(g: &GridGeometry, cells: &[bool], what: &str) -> Vec<u8> {
    let samples = flipped(g, cells, |b| if b { 255 } else { 0 });
    netpbm::encode(g.width, g.height, 1, 255, what, &samples)
}

/// `thresholds`: (occupied above, free below). A cell within a sample of a threshold keeps
/// its side of it: the sample is moved by one where rounding would cross it, so that every
/// cell reads back in the state it was saved in.
pub fn log_odds_pgm(
    g: &GridGeometry,
    log_odds: &[f32],
    min: f32,
    max: f32,
    thresholds: (f32, f32),
) -> Vec<u8> {
    let span = f64::from(max - min).max(f64::MIN_POSITIVE);
    let class = |l: f32| (l > thresholds.0, l < thresholds.1);
    let samples = flipped(g, log_odds, |l| {
        let v = ((f64::from(l) - f64::from(min)) / span * MAX16).round();
        // Clamped into the sample range; the cast is then exact.
        let mut v = v.clamp(0.0, MAX16) as u16;
        for _ in 0..2 {
            let back = decode_log_odds(v, min, max);
            if class(back) == class(l) {
                break;
            }
            v = if back < l {
                v.saturating_add(1)
            } else {
                v.saturating_sub(1)
            };
        }
        v
    });
    let comment = format!("log-odds, 0 = {min}, 65535 = {max}");
    netpbm::encode(g.width, g.height, 1, 65_535, &comment, &samples)
}

pub fn hits_ppm(g: &GridGeometry, hit_sums: &[[f32; 3]]) -> Vec<u8> {
    let res = g.resolution_m;
    let mut samples = Vec::with_capacity(g.len() * 3);
    for p in 0..g.len() {
        let [sx, sy, w] = hit_sums[cell_of_pixel(g, p)];
        if w <= 0.0 {
            samples.extend_from_slice(&[0, 0, 0]);
            continue;
        }
        let w = f64::from(w);
        let q = |v: f64| v.round().clamp(0.0, MAX16) as u16;
        let offset = |s: f32| q((f64::from(s) / w / res + 0.5) * MAX16);
        // A weight that rounds to 0 keeps its smallest sample: the cell was hit.
        let weight = q(w / MAX_HIT_WEIGHT * MAX16).max(1);
        samples.extend_from_slice(&[offset(sx), offset(sy), weight]);
    }
    netpbm::encode(
        g.width,
        g.height,
        3,
        65_535,
        "hit point: mean offset x, y in the cell, weight",
        &samples,
    )
}

/// Why an image does not fit the grid: the caller names the file.
fn check(image: &Image, g: &GridGeometry, channels: usize, maxval: u16) -> Result<(), String> {
    if (image.width, image.height) != (g.width, g.height) {
        return Err(format!(
            "{} x {} pixels, the grid is {} x {} cells",
            image.width, image.height, g.width, g.height
        ));
    }
    if image.channels != channels || image.maxval != maxval {
        return Err(format!(
            "{} channel(s) with maxval {}, expected {channels} with maxval {maxval}",
            image.channels, image.maxval
        ));
    }
    Ok(())
}

fn unflipped<T: Copy + Default>(g: &GridGeometry, per_pixel: impl Fn(usize) -> T) -> Vec<T> {
    let mut cells = vec![T::default(); g.len()];
    for p in 0..g.len() {
        cells[cell_of_pixel(g, p)] = per_pixel(p);
    }
    cells
}

pub fn bools_from(image: &Image, g: &GridGeometry) -> Result<Vec<bool>, String> {
    check(image, g, 1, 255)?;
    if let Some(p) = image.samples.iter().position(|&s| s != 0 && s != 255) {
        return Err(format!("pixel {p} is {}: only 0 and 255", image.samples[p]));
    }
    Ok(unflipped(g, |p| image.samples[p] == 255))
}

pub fn log_odds_from(
    image: &Image,
    g: &GridGeometry,
    min: f32,
    max: f32,
) -> Result<Vec<f32>, String> {
    check(image, g, 1, 65_535)?;
    Ok(unflipped(g, |p| {
        decode_log_odds(image.samples[p], min, max)
    }))
}

fn decode_log_odds(v: u16, min: f32, max: f32) -> f32 {
    let span = f64::from(max) - f64::from(min);
    (f64::from(min) + f64::from(v) / MAX16 * span) as f32
}

pub fn hits_from(image: &Image, g: &GridGeometry) -> Result<Vec<[f32; 3]>, String> {
    check(image, g, 3, 65_535)?;
    let res = g.resolution_m;
    Ok(unflipped(g, |p| {
        let s = &image.samples[3 * p..3 * p + 3];
        if s[2] == 0 {
            return [0.0; 3];
        }
        let w = f64::from(s[2]) / MAX16 * MAX_HIT_WEIGHT;
        let offset = |v: u16| (f64::from(v) / MAX16 - 0.5) * res * w;
        [offset(s[0]) as f32, offset(s[1]) as f32, w as f32]
    }))
}

/// The grid as `GridState` needs it, from its three images.
pub fn grid_from(
    g: GridGeometry,
    log_odds: Vec<f32>,
    hit_sums: Vec<[f32; 3]>,
    trodden: Vec<bool>,
) -> GridState {
    GridState {
        geometry: g,
        log_odds,
        hit_sums,
        trodden,
    }
}
