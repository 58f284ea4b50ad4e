//! Errors of the engine: bad input named by field, geometry it cannot handle, files.

use thiserror::Error;

/// Why the engine refused its input or could not continue.
#[derive(Debug, Error)]
pub enum DemError {
    /// A value is out of range; names the field and what was expected.
    #[error("`{field}` must be {expected}, got {got}")]
    Invalid {
        /// The field, e.g. `particles.radius[3]` or `settings.dt`.
        field: String,
        /// What was expected, e.g. "a finite number > 0".
        expected: &'static str,
        /// The value given, formatted.
        got: String,
    },
    /// The periodic box is too small for the minimum-image convention.
    #[error(
        "periodic box side {axis} = {length} m is too short: it must exceed twice the \
         search range 2·r_max + skin = {range} m (a particle would touch two images of another)"
    )]
    BoxTooSmall {
        /// Axis index 0, 1, 2 for x, y, z.
        axis: usize,
        /// The side length [m].
        length: f64,
        /// The largest search range 2 r_max + skin [m].
        range: f64,
    },
    /// A position became NaN or infinite: the time step is too large for the
    /// contact stiffness, or a force law produced a non-finite force.
    #[error("particle {particle} has a non-finite position at step {step}: the run diverged")]
    Diverged {
        /// The particle index.
        particle: usize,
        /// The step number.
        step: u64,
    },
    /// A text file does not follow its format.
    #[error("{path}:{line}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// The 1-based line number.
        line: usize,
        /// What was wrong.
        message: String,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A state file is not valid JSON of the expected shape.
    #[error("{path}: not a simulation state: {source}")]
    State {
        /// The file.
        path: String,
        /// The underlying error.
        source: serde_json::Error,
    },
}

/// Checks `ok(value)`, else an [`DemError::Invalid`] naming `field`.
pub(crate) fn require<T: std::fmt::Debug>(
    field: impl FnOnce() -> String,
    value: T,
    expected: &'static str,
    ok: impl FnOnce(&T) -> bool,
) -> Result<T, DemError> {
    if ok(&value) {
        Ok(value)
    } else {
        Err(DemError::Invalid {
            field: field(),
            expected,
            got: format!("{value:?}"),
        })
    }
}
