//! The one error type of the command line's checks.

/// A problem with what the user asked for: reported on one line, exit status 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);
