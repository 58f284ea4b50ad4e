//! The abstract simulator the workflow drives: a model variant, physical parameter values
//! and a seed give one curve (or `None` for a failed run), as a DEM job does.

use smectite_calib::SimCurve;

/// Which model to run: the base model kind, extended by at most one candidate effect.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Variant<'a> {
    /// The base model kind, e.g. `analytic` or `single_porosity`.
    pub kind: &'a str,
    /// The candidate effect switched on, or `None` for the base model.
    pub effect: Option<&'a str>,
}

impl Variant<'_> {
    /// The name reports use: `base` or the effect's name.
    pub fn label(&self) -> &str {
        self.effect.unwrap_or("base")
    }
}

/// Physical parameter values by name (the base's free parameters, then the effect's).
#[derive(Debug, Clone, Copy)]
pub struct Point<'a> {
    /// Names, in the order of `values`.
    pub names: &'a [String],
    /// Values, physical units.
    pub values: &'a [f64],
}

impl Point<'_> {
    /// The value of `name`, if the point has it.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.values[i])
    }
}

/// One run of a batch: physical values in the order of the batch's names, and a seed.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// Values, physical units.
    pub values: Vec<f64>,
    /// The run's seed.
    pub seed: u64,
}

/// A simulator of compression curves. Implementations must be deterministic in
/// `(variant, point, seed)`; different seeds give the simulator's own sample-to-sample noise.
pub trait Simulator: Sync {
    /// One run; `None` when the run failed.
    fn simulate(&self, variant: Variant<'_>, point: Point<'_>, seed: u64) -> Option<SimCurve>;

    /// Independent runs of one variant, results in the order of `runs`. The workflow hands
    /// every batch it can form (importance samples, check replicates, filter iterations)
    /// here, so a simulator may run them at once; the default runs them in turn.
    fn simulate_batch(
        &self,
        variant: Variant<'_>,
        names: &[String],
        runs: &[Run],
    ) -> Vec<Option<SimCurve>> {
        runs.iter()
            .map(|r| {
                let point = Point {
                    names,
                    values: &r.values,
                };
                self.simulate(variant, point, r.seed)
            })
            .collect()
    }
}

/// One run of a simulator whose unit of work is the batch: `point` at `seed` handed to
/// `batch` as a one-run batch, its one result returned. The `simulate` of such simulators.
pub fn via_batch(
    point: Point<'_>,
    seed: u64,
    batch: impl FnOnce(&[String], Run) -> Vec<Option<SimCurve>>,
) -> Option<SimCurve> {
    let run = Run {
        values: point.values.to_vec(),
        seed,
    };
    batch(point.names, run).pop().flatten()
}
