//! Error types of the localizer.

use std::path::PathBuf;

/// Everything the sensing front-end and the localizer can fail with. Each names the file and,
/// where there is one, the field.
#[derive(Debug, thiserror::Error)]
pub enum LocalizeError {
    /// A file could not be read or written.
    #[error("{path}: {error}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        // Not `source`: the message already carries it, and a source would print it twice
        // in an error chain (`path: message: message`).
        error: std::io::Error,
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
        Self::Io { path: path.into(), error: source }
    }
    /// Invalid content in `path`.
    pub fn invalid(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        Self::Invalid { path: path.into(), message: message.into() }
    }
}

/// Result alias.
pub type Result<T> = std::result::Result<T, LocalizeError>;

#[cfg(test)]
mod tests {
    use super::*;
    use std::error::Error;

    /// An I/O error names its file and says its cause once, even in a printed error chain.
    #[test]
    fn an_io_error_says_its_cause_once() {
        let e = LocalizeError::io("/no/such/chirp.wav", std::io::Error::from(std::io::ErrorKind::NotFound));
        let text = e.to_string();
        assert!(text.starts_with("/no/such/chirp.wav: "), "{text}");
        assert!(e.source().is_none());
    }
}
