//! Errors of the shared core. Input problems are values, never panics.

use thiserror::Error;

/// Everything that can go wrong in the core, each naming what was wrong and what was expected.
#[derive(Debug, Error)]
pub enum CoreError {
    /// A parameter or field has a value outside its domain.
    #[error("invalid `{field}`: expected {expected}")]
    Invalid {
        /// The scene field or parameter name.
        field: String,
        /// What would have been accepted, with what was found.
        expected: String,
    },
    /// A file could not be read or parsed; `line` is 1-based where known.
    #[error("{path}{}: {message}", line.map(|l| format!(":{l}")).unwrap_or_default())]
    Parse {
        /// The file the problem is in.
        path: String,
        /// The line, if the problem is on one line.
        line: Option<usize>,
        /// What was wrong.
        message: String,
    },
    /// An I/O error, with the path involved.
    #[error("{path}: {source}")]
    Io {
        /// The file or directory involved.
        path: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A neighbour list would exceed the capacity it was given.
    #[error(
        "neighbour list overflow: particle {particle} has {count} neighbours within the list radius, capacity is {capacity}"
    )]
    NeighbourOverflow {
        /// The first particle that overflowed.
        particle: usize,
        /// How many neighbours it has.
        count: usize,
        /// The capacity per particle.
        capacity: usize,
    },
    /// The integration became unstable.
    #[error("the run became unstable at step {step} (t = {time}): {reason}")]
    Unstable {
        /// The step at which it was detected.
        step: u64,
        /// The simulated time.
        time: f64,
        /// What was detected, and what to try.
        reason: String,
    },
}

impl CoreError {
    /// Shorthand for [`CoreError::Invalid`].
    pub fn invalid(field: impl Into<String>, expected: impl Into<String>) -> Self {
        Self::Invalid { field: field.into(), expected: expected.into() }
    }

    /// The error with its field put under `prefix` (`h` within `model` is `model.h`), so a
    /// layer that knows where a value came from can say so without rewriting names.
    pub fn within(self, prefix: &str) -> Self {
        match self {
            Self::Invalid { field, expected } => Self::Invalid { field: format!("{prefix}.{field}"), expected },
            other => other,
        }
    }

    /// Shorthand for [`CoreError::Parse`].
    pub fn parse(path: impl Into<String>, line: Option<usize>, message: impl Into<String>) -> Self {
        Self::Parse { path: path.into(), line, message: message.into() }
    }

    /// Shorthand for [`CoreError::Io`].
    pub fn io(path: impl Into<String>, source: std::io::Error) -> Self {
        Self::Io { path: path.into(), source }
    }
}

/// The core's result type.
pub type Result<T, E = CoreError> = std::result::Result<T, E>;
