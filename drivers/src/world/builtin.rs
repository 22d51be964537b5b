//! Worlds shipped with the binary (drivers/worlds/*.json), loadable like any other file.

use std::path::Path;

use super::{World, WorldError};
use crate::types::Pose2;

pub(crate) const NAMES: &[&str] = &["pacom", "office", "house"];

const SOURCES: [(&str, &str); 3] = [
    ("pacom", include_str!("../../worlds/pacom.json")),
    ("office", include_str!("../../worlds/office.json")),
    ("house", include_str!("../../worlds/house.json")),
];

/// Directory the built-ins live in, for resolving relative paths in them.
pub(crate) const BASE_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/worlds");

pub(crate) fn load(name: &str, start_override: Option<Pose2>) -> Option<Result<World, WorldError>> {
    let (_, text) = SOURCES.iter().find(|(n, _)| *n == name)?;
    let label = format!("{name}.json (built-in)");
    Some(World::from_json_str(
        text,
        Path::new(BASE_DIR),
        &label,
        start_override,
    ))
}
