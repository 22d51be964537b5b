//! World loading tests. The real maps live in the shared folder next to the repository.

mod builtins;
mod errors;
mod limits;
mod maps;
mod truth;

use std::path::{Path, PathBuf};

/// A file under `shared/maps/` (a sibling of the repository checkout).
pub(crate) fn shared_map(name: &str) -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/maps")).join(name)
}

/// A `side` x `side` px map room: a 1-pixel black border around white floor (binary PGM).
pub(crate) fn room_pgm(side: usize) -> Vec<u8> {
    let mut bytes = format!("P5\n{side} {side}\n255\n").into_bytes();
    for y in 0..side {
        for x in 0..side {
            let border = x == 0 || y == 0 || x == side - 1 || y == side - 1;
            bytes.push(if border { 0 } else { 254 });
        }
    }
    bytes
}

/// A scratch directory removed on drop.
pub(crate) struct TempDir(pub PathBuf);

impl TempDir {
    pub fn new(tag: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("drivers-test-{}-{tag}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Self(dir)
    }

    pub fn write(&self, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
        let path = self.0.join(name);
        std::fs::write(&path, bytes).unwrap();
        path
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A square room [0, 4] x [0, 4] with the given extra JSON fields.
pub(crate) fn square_room(extra: &str) -> String {
    format!(r#"{{"name": "square", "walls": [[[0, 0], [4, 0], [4, 4], [0, 4], [0, 0]]], {extra}}}"#)
}

/// Asserts a one-line error mentioning every needle.
#[track_caller]
pub(crate) fn assert_error(result: Result<crate::World, crate::WorldError>, needles: &[&str]) {
    let err = result.expect_err("expected an error");
    let text = err.to_string();
    assert!(!text.contains('\n'), "multi-line error: {text}");
    for n in needles {
        assert!(text.contains(n), "error {text:?} does not mention {n:?}");
    }
}
