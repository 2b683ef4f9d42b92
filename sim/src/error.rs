//! Error types of the simulator.
//!
//! Configuration errors (a layout or survey that cannot be used) are kept apart from run-time
//! failures (a position off the route, an I/O failure), as linfa does: the first are the
//! user's to fix in a file, the second say what went wrong while running.

use std::path::PathBuf;

/// A layout or survey file that cannot be used. Names the file, the table and the field.
#[derive(Debug, thiserror::Error)]
#[error("{file}: [{table}] field `{field}`: {message}")]
pub struct ConfigError {
    /// The file that was read (or `<string>` for in-memory text).
    pub file: String,
    /// The TOML table, with the entry's id where there is one (`pipes."main1"`).
    pub table: String,
    /// The field inside that table.
    pub field: String,
    /// What was wrong and what was expected.
    pub message: String,
}

impl ConfigError {
    /// Builds an error for `file`, `[table]`, `field`.
    pub fn new(file: &str, table: impl Into<String>, field: impl Into<String>, message: impl Into<String>) -> Self {
        Self { file: file.to_string(), table: table.into(), field: field.into(), message: message.into() }
    }
}

/// Everything the simulator can fail with.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The layout or survey is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A TOML file could not be parsed (the message carries line and column).
    #[error("{file}: {message}")]
    Parse {
        /// The file.
        file: String,
        /// The parser's message.
        message: String,
    },
    /// A file could not be read or written.
    #[error("{path}: {error}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The underlying error.
        // Not `source`: the message already carries it, and a source would print it twice
        // in an error chain (`path: message: message`).
        error: std::io::Error,
    },
    /// A WAV file could not be written.
    #[error("{path}: {message}")]
    Wav {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// The exact frequency-domain solver failed.
    #[error(transparent)]
    Solver(#[from] SolverError),
    /// A file could not be read or written by the dataset layer (it names the file).
    #[error(transparent)]
    File(#[from] localize::LocalizeError),
    /// A request that does not fit the network (a position off the route, say).
    #[error("{0}")]
    Request(String),
}

impl SimError {
    /// Wraps an I/O error with the path it concerns.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io { path: path.into(), error: source }
    }
}

/// Result alias of the simulator.
pub type Result<T> = std::result::Result<T, SimError>;

/// A failure of the sparse solve.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolverError {
    /// The numeric factorisation met a singular system: only a lossless, undamped resonance
    /// could cause it, and the complex-frequency damping rules that out.
    #[error("the network system is singular at {frequency_hz:.1} Hz")]
    Singular {
        /// The bin's frequency.
        frequency_hz: f64,
    },
    /// The symbolic analysis failed (out of memory).
    #[error("symbolic analysis of the network system failed: {0}")]
    Symbolic(String),
}
