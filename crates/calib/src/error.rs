//! The one error type of the crate.

use thiserror::Error;

/// Everything that can go wrong in the filter; each message names the offending field and
/// what was expected of it.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CalibError {
    /// A parameter definition is unusable.
    #[error("parameter `{name}`: {problem}")]
    Parameter {
        /// The parameter's name (or its index when the name itself is the problem).
        name: String,
        /// What is wrong and what was expected.
        problem: String,
    },
    /// A filter setting is out of its domain.
    #[error("settings.{field}: {problem}")]
    Settings {
        /// The setting's field name.
        field: &'static str,
        /// What is wrong and what was expected.
        problem: String,
    },
    /// A curve (the target or a simulated one) is malformed.
    #[error("{field}: {problem}")]
    Curve {
        /// Which curve and field, e.g. `target.x`.
        field: String,
        /// What is wrong and what was expected.
        problem: String,
    },
    /// The results handed to `next_iteration` do not match the pending proposals.
    #[error("results: {0}")]
    Results(String),
    /// The filter state cannot continue (it already stopped, or it is inconsistent).
    #[error("state: {0}")]
    State(String),
    /// A model (such as the synthetic one) was given unusable inputs.
    #[error("model input `{field}`: {problem}")]
    Model {
        /// The input's name.
        field: String,
        /// What is wrong and what was expected.
        problem: String,
    },
}
