//! The library's error type. Bad input (a file, a key, a value) is an
//! [`InputError`] that names what was wrong and what is allowed; the command
//! line maps it to exit status 2. Everything else is a runtime failure.

use std::path::PathBuf;

/// A user-facing input problem: the key (or file, or flag) and what is allowed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InputError {
    /// The scene key, flag or file the problem is about, e.g. `grains.density`.
    pub key: String,
    /// What is wrong and what would be accepted.
    pub message: String,
}

impl InputError {
    /// An input error about `key`.
    pub fn new(key: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            key: key.into(),
            message: message.into(),
        }
    }
}

impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.key, self.message)
    }
}

impl std::error::Error for InputError {}

/// Every failure the library reports.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad input: exit status 2, no output written.
    #[error("{0}")]
    Input(#[from] InputError),
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder concerned.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// Anything else that stops a run (a GPU that cannot be opened, say).
    #[error("{0}")]
    Runtime(String),
    /// A comparison of the engines found them different (exit status 3).
    #[error("{0}")]
    Disagreement(String),
    /// A comparison of the engines could not decide (exit status 4).
    #[error("{0}")]
    Undecided(String),
}

impl Error {
    /// The process exit status the command line uses for this error.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Input(_) => 2,
            Error::Disagreement(_) => 3,
            Error::Undecided(_) => 4,
            _ => 1,
        }
    }

    /// Shorthand for an input error.
    pub fn input(key: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Input(InputError::new(key, message))
    }

    /// Wraps an i/o error with the path it concerns.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
