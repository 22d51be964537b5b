//! Why a world could not be loaded. Every message is one line naming the file and the problem,
//! so a user can fix the file without a debugger.

/// A world or map file that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WorldError {
    /// The world file itself (JSON, or a map_server YAML loaded as a world) is unusable.
    #[error("world file {file}: {reason}")]
    World { file: String, reason: String },
    /// A map_server YAML or its image is unusable.
    #[error("map {file}: {reason}")]
    Map { file: String, reason: String },
}

impl WorldError {
    pub(crate) fn world(file: &str, reason: impl Into<String>) -> Self {
        Self::World {
            file: file.to_owned(),
            reason: one_line(reason.into()),
        }
    }

    pub(crate) fn map(file: &str, reason: impl Into<String>) -> Self {
        Self::Map {
            file: file.to_owned(),
            reason: one_line(reason.into()),
        }
    }

    /// The file the error is about.
    pub fn file(&self) -> &str {
        match self {
            Self::World { file, .. } | Self::Map { file, .. } => file,
        }
    }

    /// The problem, without the file name.
    pub fn reason(&self) -> &str {
        match self {
            Self::World { reason, .. } | Self::Map { reason, .. } => reason,
        }
    }
}

/// A number for an error message: as written for ordinary values, in exponent form when
/// huge (1e300 written out is 300 digits).
pub(crate) fn num(v: f64) -> String {
    if v.abs() >= 1e15 {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Parser and OS messages sometimes span lines; a log line or a CLI error must not. Parsers
/// also quote the value they choke on, which may be a whole file: quotes are clipped.
fn one_line(text: String) -> String {
    let text = crate::input::clip_quoted(&text);
    if text.contains(['\n', '\r']) {
        text.split_whitespace().collect::<Vec<_>>().join(" ")
    } else {
        text
    }
}
