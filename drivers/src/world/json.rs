//! JSON world files and map_server YAMLs loaded as worlds.

use std::path::Path;

use serde::Deserialize;

use super::contour::{wall_segments, SIMPLIFY_TOLERANCE_PX};
use super::mapserver::load_map;
use super::pixels::PixelGrid;
use super::{start, validate, World, WorldError, WorldObject, WorldRoom, DEFAULT_WALL_THICKNESS_M};
use crate::types::Pose2;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct WorldFile {
    /// Defaults to the file name.
    name: Option<String>,
    walls: Option<Vec<Vec<[f64; 2]>>>,
    /// With `walls` only; defaults to [`DEFAULT_WALL_THICKNESS_M`].
    wall_thickness_m: Option<f64>,
    map: Option<String>,
    #[serde(default)]
    objects: Vec<WorldObject>,
    #[serde(default)]
    rooms: Vec<WorldRoom>,
    #[serde(default)]
    zones: Vec<super::WorldZone>,
    start: Option<StartPose>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StartPose {
    x: f64,
    y: f64,
    #[serde(default)]
    theta: f64,
}

fn stem(label: &str) -> String {
    let name = label.split(" (").next().unwrap_or(label);
    Path::new(name)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| name.to_owned())
}

pub(crate) fn from_json_str(
    text: &str,
    base_dir: &Path,
    label: &str,
    start_override: Option<Pose2>,
) -> Result<World, WorldError> {
    // The path (`objects[3].radius`) names the object or field a type error is in.
    let mut de = serde_json::Deserializer::from_str(text);
    let file: WorldFile = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        let located = !matches!(path.as_str(), "" | "." | "?");
        let reason = if located && inner.classify() == serde_json::error::Category::Data {
            format!("{path}: {inner}")
        } else {
            format!("bad JSON: {inner}")
        };
        WorldError::world(label, reason)
    })?;
    de.end()
        .map_err(|e| WorldError::world(label, format!("bad JSON: {e}")))?;
    let err = |reason: String| WorldError::world(label, reason);
    validate::check_fields(
        file.walls.as_deref(),
        &file.objects,
        &file.rooms,
        file.start.as_ref().map(|s| [s.x, s.y, s.theta]),
    )
    .map_err(err)?;
    if let Some(name) = &file.name {
        validate::check_name("name", name).map_err(err)?;
    }
    let file_start = file.start.map(|s| Pose2::new(s.x, s.y, s.theta));
    let start = start_override.or(file_start);
    let name = file.name.unwrap_or_else(|| stem(label));
    if let Some(t) = file.wall_thickness_m {
        validate::check_wall_thickness(t).map_err(err)?;
        if file.map.is_some() {
            return Err(err(
                "wall_thickness_m: applies to `walls` only; a map's walls are its solid pixels"
                    .into(),
            ));
        }
    }
    let world = match (file.walls, file.map) {
        (Some(_), Some(_)) => return Err(err("has both `walls` and `map`; give one".into())),
        (None, None) => return Err(err("has neither `walls` nor `map`; give one".into())),
        (Some(polylines), None) => {
            let start = start.ok_or_else(|| err("start: missing".into()))?;
            World {
                name,
                walls: polylines
                    .iter()
                    .flat_map(|line| line.windows(2).map(|w| [w[0], w[1]]))
                    .collect(),
                wall_thickness_m: file.wall_thickness_m.unwrap_or(DEFAULT_WALL_THICKNESS_M),
                objects: file.objects,
                rooms: file.rooms,
                zones: Vec::new(),
                start,
                pixels: None,
            }
        }
        (None, Some(map)) => {
            let pixels = load_map(&base_dir.join(&map))?;
            map_world(name, pixels, file.objects, file.rooms, start, label)?
        }
    };
    if file.zones.len() > super::limits::MAX_ZONES {
        return Err(err(format!(
            "zones: {} zones, at most {}",
            file.zones.len(),
            super::limits::MAX_ZONES
        )));
    }
    let world = World {
        zones: file.zones,
        ..world
    };
    validate::check_world(&world).map_err(err)?;
    Ok(world)
}

/// A map_server YAML on its own: no objects, start found near the map centre if not given.
pub(crate) fn from_map_yaml(
    path: &Path,
    start_override: Option<Pose2>,
) -> Result<World, WorldError> {
    let label = path.display().to_string();
    let pixels = load_map(path)?;
    let world = map_world(
        stem(&label),
        pixels,
        Vec::new(),
        Vec::new(),
        start_override,
        &label,
    )?;
    validate::check_world(&world).map_err(|e| WorldError::world(&label, e))?;
    Ok(world)
}

fn map_world(
    name: String,
    mut pixels: PixelGrid,
    objects: Vec<WorldObject>,
    rooms: Vec<WorldRoom>,
    start: Option<Pose2>,
    label: &str,
) -> Result<World, WorldError> {
    let start = match start {
        Some(s) => s,
        None => start::find_start(&pixels)
            .map(|[x, y]| Pose2::new(x, y, 0.0))
            .ok_or_else(|| WorldError::world(label, start::NO_START_REASON))?,
    };
    validate::check_start_finite(&start).map_err(|e| WorldError::world(label, e))?;
    let seed = pixels.pixel_of([start.x, start.y]);
    if pixels.is_solid(seed[0], seed[1]) {
        return Err(WorldError::world(
            label,
            format!(
                "start ({:.2}, {:.2}) is inside a wall or unmapped area",
                start.x, start.y
            ),
        ));
    }
    // Floor not connected to the start is unreachable: solid for the simulator and the truth.
    pixels.restrict_to_component(seed);
    let walls = wall_segments(&pixels, SIMPLIFY_TOLERANCE_PX);
    Ok(World {
        name,
        walls,
        wall_thickness_m: 0.0,
        objects,
        rooms,
        zones: Vec::new(),
        start,
        pixels: Some(pixels),
    })
}

#[cfg(test)]
mod fuzz {
    use std::path::Path;

    use proptest::prelude::*;

    use crate::test_support::{fuzz, mutate};
    use crate::World;

    const DOCS: &[&str] = &[
        include_str!("../../worlds/pacom.json"),
        include_str!("../../worlds/office.json"),
        include_str!("../../worlds/house.json"),
        r#"{"name": "square", "walls": [[[0, 0], [4, 0], [4, 4], [0, 4], [0, 0]]], "objects": [{"label": "box", "x": 1, "y": 1, "radius": 0.2}], "rooms": [{"name": "all", "polygon": [[0, 0], [4, 0], [4, 4]]}], "start": {"x": 2, "y": 2, "theta": 0}}"#,
    ];

    /// Parses on a guarded thread and checks the error's shape: one line, naming the file,
    /// short (no document comes back in it).
    fn parse(text: String) -> Result<(), TestCaseError> {
        let result = fuzz::within("world JSON", move || {
            World::from_json_str(&text, Path::new("/nonexistent"), "fuzz.json", None)
        });
        if let Err(e) = result {
            let message = e.to_string();
            prop_assert!(!message.contains('\n'), "{message}");
            prop_assert!(
                message.contains("fuzz.json") || message.starts_with("map "),
                "{message}"
            );
            prop_assert!(message.len() < 1024, "{} bytes: {message}", message.len());
        }
        Ok(())
    }

    #[test]
    fn the_documents_mutated_here_load() {
        for doc in DOCS {
            World::from_json_str(doc, Path::new("."), "fuzz.json", None).unwrap();
        }
    }

    proptest! {
        #![proptest_config(fuzz::config())]

        #[test]
        fn fuzz_world_json_mutated(doc in mutate::mutated(DOCS)) {
            parse(String::from_utf8_lossy(&doc).into_owned())?;
        }

        #[test]
        fn fuzz_world_json_raw_bytes(bytes in mutate::raw_bytes(2048)) {
            parse(String::from_utf8_lossy(&bytes).into_owned())?;
        }
    }
}
