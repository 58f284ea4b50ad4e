//! The one error type of the crate.

use smectite_calib::CalibError;
use thiserror::Error;

/// What can go wrong before or during a discovery; each message names the field.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DiscoverError {
    /// An input is unusable: which field, what was expected.
    #[error("{field}: {problem}")]
    Field {
        /// The offending field, e.g. `discover.candidates[1]`.
        field: String,
        /// What is wrong and what was expected.
        problem: String,
    },
    /// A calibration could not be carried out (every run failed, say).
    #[error("calibration of `{model}`: {problem}")]
    Calibration {
        /// The model variant (`base` or the candidate's name).
        model: String,
        /// What went wrong.
        problem: String,
    },
    /// The filter library refused an input.
    #[error(transparent)]
    Calib(#[from] CalibError),
}

impl DiscoverError {
    /// A [`DiscoverError::Field`].
    pub fn field(field: impl Into<String>, problem: impl Into<String>) -> Self {
        Self::Field {
            field: field.into(),
            problem: problem.into(),
        }
    }
}
