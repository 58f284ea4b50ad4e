//! Filter settings. The four GrainLearning knobs plus the choices this filter adds, each
//! switchable so that their effect can be measured (see the crate's README).

use serde::{Deserialize, Serialize};

use crate::CalibError;
use crate::proposal::EMULATOR_PARTICLES;

/// How the likelihood scale σ (a relative variance: the noise std at an observed point is
/// `sqrt(σ)·|y_obs|`) is chosen at each iteration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "rule")]
pub enum SigmaRule {
    /// GrainLearning's rule: the σ whose weights reach `ess_target` (solved exactly on log σ).
    EssTarget,
    /// Infer the noise level: the residual variance of the best fit so far, `min_i S_i / (m − d)`
    /// (S = sum of squared relative residuals, m observed points, d free parameters).
    ResidualVariance,
    /// Integrate σ out under Jeffreys' prior (weights ∝ `S^(−m/2)`); the reported σ and the
    /// proposal's σ are those of [`SigmaRule::ResidualVariance`].
    Marginal,
    /// A known relative variance.
    Fixed {
        /// The relative variance.
        sigma: f64,
    },
}

/// Which samples enter the posterior and with which importance weights.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Weighting {
    /// GrainLearning: only the last batch, weights = likelihood (no proposal correction).
    LastBatch,
    /// Every sample, each divided by the density of the proposal it was drawn from.
    PerBatchImportance,
    /// Every sample, divided by the mixture of all proposals so far weighted by their sample
    /// counts (deterministic-mixture multiple importance sampling).
    DeterministicMixture,
}

/// The coordinates the proposal mixture is fitted in.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MixtureSpace {
    /// The prior's unit cube: log10 for log-scale parameters. The serde default of a stored
    /// proposal without a space (stored before the field existed); the filter's default is
    /// [`MixtureSpace::Logit`].
    #[default]
    Scaled,
    /// Linear physical units for every parameter (GrainLearning), rescaled to `[0, 1]`.
    Physical,
    /// The unit cube mapped onto the whole space by the logit `ln(u / (1 − u))` per
    /// coordinate: a Gaussian there needs no truncation, and a wide one puts as much mass
    /// near the box's faces as inside it (a Gaussian truncated to the cube thins out there).
    Logit,
}

impl MixtureSpace {
    /// Whether a point of this space maps into the box (every point of the logit space does).
    pub fn contains(self, v: &[f64]) -> bool {
        match self {
            Self::Scaled | Self::Physical => v.iter().all(|x| (0.0..=1.0).contains(x)),
            Self::Logit => v.iter().all(|x| x.is_finite()),
        }
    }
}

/// When the filter stops before `max_iterations`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopRule {
    /// Stop when the normalised covariance (geometric-mean variance in the unit cube,
    /// `det(C)^(1/d)`) falls below `tolerance`, once the posterior's ESS is at least
    /// `max(d + 1, ess_target × samples_per_iteration)`.
    NormalisedCovariance,
    /// Never stop early.
    MaxIterationsOnly,
}

/// All the knobs of a calibration. Every field has a serde default, so `{}` is valid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct FilterSettings {
    /// Simulations per iteration (constant, as in GrainLearning).
    pub samples_per_iteration: usize,
    /// Iterations at most, the first (quasi-random) one included.
    pub max_iterations: usize,
    /// Effective-sample fraction `1 / (n Σ w²)`. With [`SigmaRule::EssTarget`] the posterior's
    /// weights reach it over the `n` weighed samples (GrainLearning); a tempered proposal keeps
    /// an effective sample size of at least `ess_target × samples_per_iteration`.
    pub ess_target: f64,
    /// Threshold of the stopping rule.
    pub tolerance: f64,
    /// Campaign seed: the scrambling of the first design and every mixture draw derive from it.
    pub seed: u64,
    /// How σ is chosen for the reported posterior.
    pub sigma_rule: SigmaRule,
    /// Which samples are weighed and how.
    pub weighting: Weighting,
    /// Temper the proposal: fit the mixture to weights at `max(σ, σ_ess)`, `σ_ess` giving an
    /// ESS of `ess_target × samples_per_iteration`, so that it stays broad while few samples
    /// are good.
    pub temper_proposal: bool,
    /// Largest number of mixture components tried.
    pub max_components: usize,
    /// Choose the component count by BIC (else always `max_components`).
    pub select_components_by_bic: bool,
    /// Coordinates of the mixture fit.
    pub mixture_space: MixtureSpace,
    /// Factor applied to every component covariance of the proposal (≥ 1 widens it).
    pub proposal_inflation: f64,
    /// Weight of the Gauss–Newton (Laplace) component added to the proposal mixture (0 = none):
    /// a Gaussian from the Jacobian of the residuals, regressed on the samples run so far.
    pub linearised_weight: f64,
    /// Weight of the emulated-posterior components in the proposal mixture (0 = none): a
    /// mixture fitted to draws from the posterior of a quadratic emulator of the residuals.
    pub emulator_weight: f64,
    /// How the emulated posterior's draws become proposal components (default 512): 0 fits a
    /// mixture of at most `max_components` Gaussians (BIC); `k > 0` puts one Gaussian kernel on
    /// each of `k` draws (a kernel density estimate, Silverman's bandwidth on the covariance of the
    /// fitted component each draw belongs to), which follows a curved ridge or an arm towards
    /// a face that a few Gaussians cut short.
    pub emulator_kernels: usize,
    /// Fraction of the first design that repeats earlier points of it (each run with its own
    /// seed; `⌊fraction × samples_per_iteration⌋` repeats): their differences measure a
    /// stochastic simulator's noise, which the likelihood then adds to the observation noise.
    /// Identical repeats (a deterministic simulator) change nothing.
    pub replicate_fraction: f64,
    /// Fraction of each new batch drawn uniformly on the box (a defensive component).
    pub defensive_fraction: f64,
    /// Stopping rule.
    pub stop_rule: StopRule,
}

impl Default for FilterSettings {
    fn default() -> Self {
        Self {
            samples_per_iteration: 28,
            max_iterations: 5,
            ess_target: 0.3,
            tolerance: 1e-3,
            seed: 0,
            sigma_rule: SigmaRule::ResidualVariance,
            weighting: Weighting::DeterministicMixture,
            temper_proposal: true,
            max_components: 3,
            select_components_by_bic: true,
            mixture_space: MixtureSpace::Logit,
            proposal_inflation: 1.5,
            linearised_weight: 0.5,
            emulator_weight: 0.5,
            emulator_kernels: 512,
            replicate_fraction: 0.1,
            defensive_fraction: 0.0,
            stop_rule: StopRule::NormalisedCovariance,
        }
    }
}

impl FilterSettings {
    /// GrainLearning 2.0.5's behaviour (with its σ search fixed): last batch only,
    /// likelihood-only weights, σ from the ESS target, one Gaussian, no Gauss–Newton
    /// component (fitted in the scaled space, as the benchmark reparameterised rk_c to log10).
    pub fn grainlearning_like() -> Self {
        Self {
            sigma_rule: SigmaRule::EssTarget,
            weighting: Weighting::LastBatch,
            temper_proposal: false,
            max_components: 1,
            select_components_by_bic: false,
            mixture_space: MixtureSpace::Scaled,
            proposal_inflation: 1.0,
            linearised_weight: 0.0,
            emulator_weight: 0.0,
            replicate_fraction: 0.0,
            ..Self::default()
        }
    }

    /// Repeated points in the first design.
    pub fn replicates(&self) -> usize {
        (self.replicate_fraction * self.samples_per_iteration as f64).floor() as usize
    }

    /// Checks every field's domain.
    pub fn validate(&self) -> Result<(), CalibError> {
        let fail = |field, problem: String| Err(CalibError::Settings { field, problem });
        if self.samples_per_iteration < 2 {
            return fail(
                "samples_per_iteration",
                format!("{} < 2", self.samples_per_iteration),
            );
        }
        if self.max_iterations == 0 {
            return fail("max_iterations", "0; expected at least 1".into());
        }
        if !(self.ess_target > 0.0 && self.ess_target <= 1.0) {
            return fail(
                "ess_target",
                format!("{}; expected a fraction in (0, 1]", self.ess_target),
            );
        }
        if !(self.tolerance >= 0.0 && self.tolerance.is_finite()) {
            return fail(
                "tolerance",
                format!("{}; expected a finite value ≥ 0", self.tolerance),
            );
        }
        if let SigmaRule::Fixed { sigma } = self.sigma_rule
            && !(sigma > 0.0 && sigma.is_finite())
        {
            return fail(
                "sigma_rule.sigma",
                format!("{sigma}; expected a positive finite value"),
            );
        }
        if self.max_components == 0 {
            return fail("max_components", "0; expected at least 1".into());
        }
        if !(self.proposal_inflation > 0.0 && self.proposal_inflation.is_finite()) {
            return fail(
                "proposal_inflation",
                format!("{}; expected > 0", self.proposal_inflation),
            );
        }
        if !(0.0..1.0).contains(&self.linearised_weight) {
            return fail(
                "linearised_weight",
                format!("{}; expected [0, 1)", self.linearised_weight),
            );
        }
        if !(0.0..=0.5).contains(&self.replicate_fraction) {
            return fail(
                "replicate_fraction",
                format!("{}; expected [0, 0.5]", self.replicate_fraction),
            );
        }
        if !(0.0..=1.0).contains(&self.emulator_weight) {
            return fail(
                "emulator_weight",
                format!("{}; expected [0, 1]", self.emulator_weight),
            );
        }
        if self.emulator_kernels > EMULATOR_PARTICLES {
            return fail(
                "emulator_kernels",
                format!(
                    "{}; expected at most {EMULATOR_PARTICLES} (the emulated posterior's draws)",
                    self.emulator_kernels
                ),
            );
        }
        if !(0.0..1.0).contains(&self.defensive_fraction) {
            return fail(
                "defensive_fraction",
                format!("{}; expected [0, 1)", self.defensive_fraction),
            );
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_empty_json_gives_them() {
        FilterSettings::default().validate().unwrap();
        FilterSettings::grainlearning_like().validate().unwrap();
        let s: FilterSettings = serde_json::from_str("{}").unwrap();
        assert_eq!(s, FilterSettings::default());
        let s: FilterSettings =
            serde_json::from_str(r#"{"sigma_rule": {"rule": "fixed", "sigma": 1e-4}}"#).unwrap();
        assert_eq!(s.sigma_rule, SigmaRule::Fixed { sigma: 1e-4 });
    }

    #[test]
    fn invalid_fields_are_named() {
        let cases = [
            (
                FilterSettings {
                    ess_target: 1.5,
                    ..Default::default()
                },
                "settings.ess_target",
            ),
            (
                FilterSettings {
                    samples_per_iteration: 1,
                    ..Default::default()
                },
                "samples_per_iteration",
            ),
            (
                FilterSettings {
                    emulator_kernels: EMULATOR_PARTICLES + 1,
                    ..Default::default()
                },
                "emulator_kernels",
            ),
        ];
        for (s, field) in cases {
            let e = s.validate().unwrap_err().to_string();
            assert!(e.contains(field), "{field}: {e}");
        }
    }
}
