//! Why a saved state could not be read or written: the file, the field and what is wrong.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum SavedStateError {
    /// A file of the state is missing, unreadable or too large.
    #[error("{}: {reason}", path.display())]
    File { path: PathBuf, reason: String },
    /// A file was read but a field in it is wrong.
    #[error("{}: {field}: {reason}", path.display())]
    Field {
        path: PathBuf,
        field: String,
        reason: String,
    },
    /// Writing the state failed; the previous state, if any, is still there.
    #[error("writing the saved state {}: {reason}", path.display())]
    Write { path: PathBuf, reason: String },
}

impl SavedStateError {
    pub fn field(
        path: &std::path::Path,
        field: impl Into<String>,
        reason: impl Into<String>,
    ) -> Self {
        Self::Field {
            path: path.to_path_buf(),
            field: field.into(),
            reason: reason.into(),
        }
    }

    pub fn file(path: &std::path::Path, reason: impl Into<String>) -> Self {
        Self::File {
            path: path.to_path_buf(),
            reason: reason.into(),
        }
    }
}
