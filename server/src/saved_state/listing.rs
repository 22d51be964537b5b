//! The server's state directory (`serve --state-dir DIR`): one saved mission per folder,
//! named by its start and mission as the mission logs are
//! (`2026-12-25T08-40-00Z-mission-1-pacom`), listed newest first by `GET /api/saved`. A
//! name from a client is only looked up among the directory's own folders.

use std::path::{Path, PathBuf};

use serde::Serialize;

/// Folders listed at most.
pub const MAX_LISTED: usize = 20;
pub const MAX_NAME_BYTES: usize = 128;

/// One saved mission in the listing.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SavedEntry {
    pub name: String,
    pub world: String,
    /// Mission time when saved.
    pub saved_at_s: f64,
    /// Why it was last saved (`periodic`, `paused`, `stopped`, `shutdown`, `end`).
    pub reason: String,
    pub finished: bool,
    /// The saved map's camera coverage of its known free area.
    pub camera_coverage_of_known: f64,
    pub objects: usize,
}

/// A folder name a client may ask for: letters, digits, `-`, `_`, `.`; nothing hidden.
pub fn valid_name(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= MAX_NAME_BYTES
        && !name.starts_with('.')
        && !name.ends_with(".partial")
        && !name.ends_with(".old")
        && name
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'-' | b'_' | b'.'))
}

/// The folder for a mission started now.
pub fn folder_name(started: std::time::SystemTime, mission_id: u64, world: &str) -> String {
    let name = crate::recording::files::file_name(started, mission_id, world);
    name.trim_end_matches(".mcap").to_string()
}

/// The saved missions in `dir`, newest first (names sort by time); folders that do not read
/// as a saved state are left out and logged.
pub fn list(dir: &Path) -> Vec<SavedEntry> {
    let Ok(read) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut names: Vec<String> = read
        .filter_map(Result::ok)
        .filter_map(|e| e.file_name().into_string().ok())
        .map(|n| n.trim_end_matches(".old").to_string())
        .filter(|n| valid_name(n))
        .collect();
    names.sort_unstable_by(|a, b| b.cmp(a));
    names.dedup();
    names
        .into_iter()
        .take(MAX_LISTED)
        .filter_map(|name| {
            // `state.json` only: a listing (polled by every page) never reads the images.
            let file = super::read_description(&dir.join(&name))
                .map_err(|e| tracing::warn!("saved state {name} is not listed: {e}"))
                .ok()?;
            Some(SavedEntry {
                name,
                world: file.mission.world,
                saved_at_s: file.progress.now_s,
                reason: file.reason,
                finished: file.progress.outcome.is_some(),
                camera_coverage_of_known: file.summary.camera_coverage_of_known,
                objects: file.summary.objects,
            })
        })
        .collect()
}

/// The folder of the saved mission `name` in `dir`, if it is one of its own.
pub fn find(dir: &Path, name: &str) -> Option<PathBuf> {
    if !valid_name(name) {
        return None;
    }
    let path = dir.join(name);
    let readable = super::atomic::readable_dir(&path);
    readable.join(super::STATE_JSON).is_file().then_some(path)
}
