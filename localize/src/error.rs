//! Error types of the localizer.

use std::path::PathBuf;

/// Everything the sensing front-end and the localizer can fail with. Each names the file and,
/// where there is one, the field.
#[derive(Debug, thiserror::Error)]
pub enum LocalizeError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A file's content is not what was expected.
    #[error("{path}: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong, naming the field and what was expected.
        message: String,
    },
    /// Input that the algorithms cannot use (no poses, mismatched lengths, NaN).
    #[error("{0}")]
    Input(String),
}

impl LocalizeError {
    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io { path: path.into(), source }
    }
    /// Invalid content in `path`.
    pub fn invalid(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        Self::Invalid { path: path.into(), message: message.into() }
    }
}

/// Result alias.
pub type Result<T> = std::result::Result<T, LocalizeError>;
