//! Writing a saved state so that a crash at any moment leaves a whole one: the files go into
//! `DIR.partial/` (each synced), then `DIR` becomes `DIR.old`, `DIR.partial` becomes `DIR`,
//! and `DIR.old` is removed. Cut off between the two renames, only `DIR.old` is whole, and
//! [`readable_dir`] reads that.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::SavedStateError;

fn sibling(dir: &Path, suffix: &str) -> PathBuf {
    let mut name = dir
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_default();
    name.push(suffix);
    dir.with_file_name(name)
}

/// Where the last whole state of `dir` is: `dir`, or `dir.old` when `dir` is missing.
pub fn readable_dir(dir: &Path) -> PathBuf {
    let old = sibling(dir, ".old");
    if !dir.exists() && old.is_dir() {
        old
    } else {
        dir.to_path_buf()
    }
}

/// Writes `files` (name, bytes) as the whole content of `dir`.
pub fn write_dir(dir: &Path, files: &[(&str, Vec<u8>)]) -> Result<(), SavedStateError> {
    let fail = |what: &str, e: std::io::Error| SavedStateError::Write {
        path: dir.to_path_buf(),
        reason: format!("{what}: {e}"),
    };
    if dir.file_name().is_none() {
        return Err(SavedStateError::Write {
            path: dir.to_path_buf(),
            reason: "not a directory name".into(),
        });
    }
    let partial = sibling(dir, ".partial");
    let old = sibling(dir, ".old");
    if partial.exists() {
        std::fs::remove_dir_all(&partial).map_err(|e| fail("removing a cut-off save", e))?;
    }
    std::fs::create_dir_all(&partial).map_err(|e| fail("creating the new state's folder", e))?;
    for (name, bytes) in files {
        let mut f = std::fs::File::create(partial.join(name)).map_err(|e| fail(name, e))?;
        f.write_all(bytes).map_err(|e| fail(name, e))?;
        f.sync_all().map_err(|e| fail(name, e))?;
    }
    if dir.exists() {
        if old.exists() {
            std::fs::remove_dir_all(&old).map_err(|e| fail("removing the older state", e))?;
        }
        std::fs::rename(dir, &old).map_err(|e| fail("moving the previous state aside", e))?;
    }
    std::fs::rename(&partial, dir).map_err(|e| fail("moving the new state in", e))?;
    // The previous state is no longer needed once the new one is in place.
    if old.exists() {
        std::fs::remove_dir_all(&old).map_err(|e| fail("removing the previous state", e))?;
    }
    // The renames themselves reach the disk with the parent directory.
    if let Some(parent) = dir.parent().filter(|p| !p.as_os_str().is_empty()) {
        if let Ok(d) = std::fs::File::open(parent) {
            let _ = d.sync_all();
        }
    }
    Ok(())
}
