//! ROS map_server maps: a YAML file naming a greyscale image, its resolution and origin.
//! Occupied and unknown pixels are solid; only free pixels are floor.

use std::path::Path;

use serde::Deserialize;

use super::image::read_grey_image;
use super::pixels::PixelGrid;
use super::WorldError;

/// `negate` is written `0`/`1` by ROS tools and `true`/`false` by some others.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum Negate {
    Bool(bool),
    Int(i64),
}

/// Unknown keys are ignored, as map_server does.
#[derive(Debug, Deserialize)]
struct MapYaml {
    image: String,
    resolution: f64,
    origin: Vec<f64>,
    negate: Option<Negate>,
    occupied_thresh: Option<f64>,
    free_thresh: Option<f64>,
    mode: Option<String>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    Trinary,
    Scale,
    Raw,
}

/// map_server's defaults for the optional keys.
const DEFAULT_OCCUPIED_THRESH: f64 = 0.65;
const DEFAULT_FREE_THRESH: f64 = 0.196;

/// Loads a map_server YAML and its image into a solid-pixel grid.
pub(crate) fn load_map(yaml_path: &Path) -> Result<PixelGrid, WorldError> {
    let label = yaml_path.display().to_string();
    let text = std::fs::read_to_string(yaml_path)
        .map_err(|e| WorldError::map(&label, format!("cannot read: {e}")))?;
    let meta: MapYaml = serde_yaml_ng::from_str(&text)
        .map_err(|e| WorldError::map(&label, format!("bad YAML: {e}")))?;
    let err = |reason: String| WorldError::map(&label, reason);

    if !(meta.resolution.is_finite() && meta.resolution > 0.0) {
        return Err(err(format!(
            "resolution must be positive, got {}",
            meta.resolution
        )));
    }
    if !(2..=3).contains(&meta.origin.len()) || meta.origin.iter().any(|v| !v.is_finite()) {
        return Err(err(format!(
            "origin must be [x, y, yaw] with finite values, got {:?}",
            meta.origin
        )));
    }
    let yaw = meta.origin.get(2).copied().unwrap_or(0.0);
    if yaw.abs() > 1e-9 {
        return Err(err(format!(
            "origin yaw {yaw} is not supported (rotated maps must be re-exported with yaw 0)"
        )));
    }
    let negate = match meta.negate {
        None | Some(Negate::Bool(false)) | Some(Negate::Int(0)) => false,
        Some(Negate::Bool(true)) | Some(Negate::Int(1)) => true,
        Some(Negate::Int(n)) => return Err(err(format!("negate must be 0 or 1, got {n}"))),
    };
    let occupied = meta.occupied_thresh.unwrap_or(DEFAULT_OCCUPIED_THRESH);
    let free = meta.free_thresh.unwrap_or(DEFAULT_FREE_THRESH);
    for (name, v) in [("occupied_thresh", occupied), ("free_thresh", free)] {
        if !(0.0..=1.0).contains(&v) {
            return Err(err(format!("{name} must be in [0, 1], got {v}")));
        }
    }
    if free > occupied {
        return Err(err(format!(
            "free_thresh {free} is above occupied_thresh {occupied}"
        )));
    }
    let mode = match meta.mode.as_deref() {
        None | Some("trinary") => Mode::Trinary,
        Some("scale") => Mode::Scale,
        Some("raw") => Mode::Raw,
        Some(other) => {
            return Err(err(format!(
                "mode {other:?} is not one of trinary, scale, raw"
            )))
        }
    };

    let image_path = yaml_path
        .parent()
        .unwrap_or_else(|| Path::new(""))
        .join(&meta.image);
    let image = read_grey_image(&image_path)
        .map_err(|reason| err(format!("image {}: {reason}", meta.image)))?;

    let is_free = |v: u8| -> bool {
        let p = match mode {
            // Raw values are occupancy percentages; anything above 100 is unknown.
            Mode::Raw if v > 100 => return false,
            Mode::Raw => f64::from(v) / 100.0,
            Mode::Trinary | Mode::Scale if negate => f64::from(v) / 255.0,
            Mode::Trinary | Mode::Scale => f64::from(255 - v) / 255.0,
        };
        p < free && p <= occupied
    };
    let (width, height) = (image.width, image.height);
    let mut solid = vec![true; width * height];
    for (row, pixels) in image.pixels.chunks(width).enumerate() {
        // Image row 0 is the top of the map; grid row 0 is the bottom.
        let y = height - 1 - row;
        for (x, &v) in pixels.iter().enumerate() {
            solid[y * width + x] = !is_free(v);
        }
    }
    Ok(PixelGrid {
        resolution_m: meta.resolution,
        origin_m: [meta.origin[0], meta.origin[1]],
        width,
        height,
        solid,
    })
}
