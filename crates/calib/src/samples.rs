//! The samples a filter state holds: evaluated runs and pending proposals.

use serde::{Deserialize, Serialize};

/// One evaluated (or failed) simulation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Iteration that proposed it.
    pub iteration: usize,
    /// Index of its proposal in [`FilterState::proposals`].
    pub proposal: usize,
    /// Coordinates in the unit cube.
    pub unit: Vec<f64>,
    /// Physical parameter values (the ones the simulator ran).
    pub physical: Vec<f64>,
    /// Sum of squared relative residuals; `None` for a failed run.
    pub misfit: Option<f64>,
    /// Relative residuals at the observed points; `None` for a failed run.
    #[serde(default)]
    pub residuals: Option<Vec<f64>>,
    /// Whether the curve reached at least one observed point (endpoints count). A run that
    /// covers none is weighed as no better than the worst run that covers some.
    #[serde(default = "covers_by_default")]
    pub covers_target: bool,
}

/// States stored before coverage was recorded scored every run on its own.
fn covers_by_default() -> bool {
    true
}

/// A proposed but not yet evaluated point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Pending {
    /// Index of its proposal in [`FilterState::proposals`].
    pub proposal: usize,
    /// Coordinates in the unit cube.
    pub unit: Vec<f64>,
}

