//! Several targets as the workflow's one curve: each run of a variant at a point is one
//! job per target (its own model and parameters, [`super::plan::Plan::job`]), and the
//! workflow sees their joint curve ([`smectite_calib::joint_curve`]) against the joint
//! target: the misfits, and so the log-likelihoods, of the targets add up. With one
//! target the job's curve is passed through as it is.

use smectite_calib::{SimCurve, Target, joint_curve};
use smectite_discover::{Point, Run, Simulator, Variant, via_batch};

/// Runs of a variant's jobs on one target each: what the in-process runner and the
/// coordinator's job queue provide.
pub trait TargetSimulator: Sync {
    /// One run of `variant` on target `target` (its index); `None` when it failed.
    fn simulate(
        &self,
        variant: Variant<'_>,
        target: usize,
        point: Point<'_>,
        seed: u64,
    ) -> Option<SimCurve>;

    /// Runs `(target, run)` of one variant, results in their order; the default runs
    /// them in turn.
    fn simulate_batch(
        &self,
        variant: Variant<'_>,
        names: &[String],
        runs: &[(usize, Run)],
    ) -> Vec<Option<SimCurve>> {
        runs.iter()
            .map(|(k, r)| {
                let point = Point {
                    names,
                    values: &r.values,
                };
                self.simulate(variant, *k, point, r.seed)
            })
            .collect()
    }
}

/// The workflow's simulator over several targets: every run on every target (one batch,
/// target fastest, the same seed for each: one sample, several loadings), joined.
pub struct Joint<'a> {
    parts: &'a [Target],
    inner: &'a dyn TargetSimulator,
}

impl<'a> Joint<'a> {
    /// The joint simulator of `inner` on the targets `parts` (at least one).
    pub fn new(parts: &'a [Target], inner: &'a dyn TargetSimulator) -> Self {
        Self { parts, inner }
    }
}

impl Simulator for Joint<'_> {
    fn simulate(&self, variant: Variant<'_>, point: Point<'_>, seed: u64) -> Option<SimCurve> {
        via_batch(point, seed, |names, run| {
            self.simulate_batch(variant, names, &[run])
        })
    }

    fn simulate_batch(
        &self,
        variant: Variant<'_>,
        names: &[String],
        runs: &[Run],
    ) -> Vec<Option<SimCurve>> {
        let jobs: Vec<(usize, Run)> = runs
            .iter()
            .flat_map(|r| (0..self.parts.len()).map(move |k| (k, r.clone())))
            .collect();
        let curves = self.inner.simulate_batch(variant, names, &jobs);
        curves
            .chunks(self.parts.len())
            .map(|sims| joint_curve(self.parts, sims))
            .collect()
    }
}
