//! ROS map_server maps: a YAML file naming a greyscale image, its resolution and origin.
//! Occupied and unknown pixels are solid; only free pixels are floor.

use std::path::Path;

use serde::Deserialize;

use super::image::read_grey_image;
use super::limits::{
    MAX_COORD_M, MAX_EXTENT_M, MAX_MAP_YAML_BYTES, MAX_RESOLUTION_M, MIN_RESOLUTION_M,
};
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

/// The YAML's fields. The text is checked for nesting first (the YAML parser is quadratic
/// in depth), and must be a mapping: any other document (a text file named as a map, say)
/// is refused by kind, never echoed back.
fn parse_yaml(text: &str) -> Result<MapYaml, String> {
    crate::input::check_yaml_nesting(text).map_err(|e| format!("bad YAML: {e}"))?;
    let value: serde_yaml_ng::Value =
        serde_yaml_ng::from_str(text).map_err(|e| format!("bad YAML: {}", yaml_error(&e)))?;
    if !value.is_mapping() {
        return Err(
            "is not a map_server YAML (expected a mapping with image, resolution and origin)"
                .to_owned(),
        );
    }
    serde_yaml_ng::from_value(value).map_err(|e| format!("bad YAML: {}", yaml_error(&e)))
}

/// A YAML error's message and position, with no quoted value longer than a few words.
pub(crate) fn yaml_error(e: &serde_yaml_ng::Error) -> String {
    crate::input::clip_quoted(&e.to_string())
}

/// Loads a map_server YAML and its image into a solid-pixel grid.
pub(crate) fn load_map(yaml_path: &Path) -> Result<PixelGrid, WorldError> {
    let label = yaml_path.display().to_string();
    let text = crate::input::read_text_bounded(yaml_path, MAX_MAP_YAML_BYTES)
        .map_err(|e| WorldError::map(&label, e))?;
    let meta = parse_yaml(&text).map_err(|e| WorldError::map(&label, e))?;
    let err = |reason: String| WorldError::map(&label, reason);

    if !(MIN_RESOLUTION_M..=MAX_RESOLUTION_M).contains(&meta.resolution) {
        return Err(err(format!(
            "resolution must be in [{MIN_RESOLUTION_M}, {MAX_RESOLUTION_M}] m per pixel, got {}",
            super::error::num(meta.resolution)
        )));
    }
    if !(2..=3).contains(&meta.origin.len())
        || meta
            .origin
            .iter()
            .any(|v| !(v.is_finite() && v.abs() <= MAX_COORD_M))
    {
        return Err(err(format!(
            "origin must be [x, y, yaw] with finite values within {MAX_COORD_M} m, got {:?}",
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
    let (width_m, height_m) = (
        width as f64 * meta.resolution,
        height as f64 * meta.resolution,
    );
    if width_m > MAX_EXTENT_M || height_m > MAX_EXTENT_M {
        return Err(err(format!(
            "image {}: {width}x{height} px at {} m is {width_m:.1} x {height_m:.1} m, more than the limit of {MAX_EXTENT_M} m each way",
            meta.image, meta.resolution
        )));
    }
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

#[cfg(test)]
mod fuzz {
    use std::sync::atomic::{AtomicUsize, Ordering};

    use proptest::prelude::*;

    use crate::test_support::{fuzz, mutate};
    use crate::world::tests::TempDir;
    use crate::World;

    const DOCS: &[&str] = &[
        "image: m.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
        "image: m.pgm\nresolution: 0.1\norigin: [-0.3, -0.3, 0.0]\nmode: trinary\nnegate: false\n",
        "{image: m.pgm, resolution: 0.1, origin: [0.0, 0.0], mode: scale}\n",
    ];

    /// Writes the YAML next to a valid image and loads it as a world on a guarded thread; an
    /// error is one short line naming the YAML.
    fn load(dir: &TempDir, yaml: Vec<u8>) -> Result<(), TestCaseError> {
        static CASE: AtomicUsize = AtomicUsize::new(0);
        let path = dir.write(
            &format!("{}.yaml", CASE.fetch_add(1, Ordering::Relaxed)),
            &yaml,
        );
        let name = path.display().to_string();
        let result = fuzz::within("map YAML", move || World::load(&path, None));
        if let Err(e) = result {
            let message = e.to_string();
            prop_assert!(!message.contains('\n'), "{message}");
            prop_assert!(message.contains(&name), "{message}");
            prop_assert!(message.len() < 1024, "{} bytes: {message}", message.len());
        }
        Ok(())
    }

    fn dir(tag: &str) -> TempDir {
        let dir = TempDir::new(tag);
        dir.write("m.pgm", crate::world::tests::room_pgm(12));
        dir
    }

    #[test]
    fn the_documents_mutated_here_load() {
        let dir = dir("fuzz-map-docs");
        for (i, doc) in DOCS.iter().enumerate() {
            World::load(&dir.write(&format!("{i}.yaml"), doc), None).unwrap();
        }
    }

    proptest! {
        #![proptest_config(fuzz::config())]

        #[test]
        fn fuzz_map_yaml_mutated(doc in mutate::mutated(DOCS)) {
            thread_local!(static DIR: TempDir = dir("fuzz-map-mutated"));
            DIR.with(|d| load(d, doc))?;
        }

        #[test]
        fn fuzz_map_yaml_raw_bytes(bytes in mutate::raw_bytes(2048)) {
            thread_local!(static DIR: TempDir = dir("fuzz-map-raw"));
            DIR.with(|d| load(d, bytes))?;
        }
    }
}
