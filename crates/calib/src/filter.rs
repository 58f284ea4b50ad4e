//! The iterative Bayesian filter as two pure functions over a serialisable state:
//! [`start`] gives the first design, [`next_iteration`] takes that batch's curves and gives
//! the posterior and the next batch (or the reason to stop).
//!
//! Every sample ever run stays in the state. With [`Weighting::DeterministicMixture`] each one
//! is weighed by `likelihood × prior / Σ_k (n_k / n) q_k`, the sample-count mixture of every
//! proposal used so far (all densities in the unit cube, where the prior is 1), so early
//! broad batches and late focused ones pool into one consistent estimate.

use serde::{Deserialize, Serialize};

use crate::CalibError;
use crate::curve::{SimCurve, Target, relative_residuals};
use crate::mixture::log_sum_exp;
use crate::params::{Parameter, unit_to_physical, validate_all};
use crate::posterior::{PosteriorSummary, summarise};
use crate::proposal::{Densities, Proposal, ProposalInfo, ProposalKind, iteration_rng, propose};
use crate::qmc::scrambled_halton;
use crate::settings::{FilterSettings, SigmaRule, StopRule, Weighting};
use crate::weights::{Weighed, marginal_weights, sigma_for_ess, weights};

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
}

/// A proposed but not yet evaluated point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Pending {
    /// Index of its proposal in [`FilterState::proposals`].
    pub proposal: usize,
    /// Coordinates in the unit cube.
    pub unit: Vec<f64>,
}

/// The whole memory of a calibration; a campaign replays exactly from it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FilterState {
    /// Free parameters.
    pub params: Vec<Parameter>,
    /// Settings.
    pub settings: FilterSettings,
    /// Observed curve.
    pub target: Target,
    /// Index of the iteration whose batch is pending (or that ended the run).
    pub iteration: usize,
    /// Every sample evaluated so far, in order.
    pub samples: Vec<Sample>,
    /// The batch awaiting results, in the order of the proposals handed out.
    pub pending: Vec<Pending>,
    /// Every proposal used so far.
    pub proposals: Vec<Proposal>,
    /// Set once the filter stopped.
    pub stopped: Option<StopReason>,
}

/// Why the filter stopped.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "reason")]
pub enum StopReason {
    /// The normalised covariance fell below the tolerance.
    Converged {
        /// Its value.
        normalised_covariance: f64,
        /// The tolerance.
        tolerance: f64,
    },
    /// `max_iterations` iterations have run.
    MaxIterations,
}

/// What to do after an iteration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Next {
    /// Run these parameter sets (physical units, parameter order).
    Proposals(Vec<Vec<f64>>),
    /// The calibration is over.
    Stop(StopReason),
}

/// The result of [`next_iteration`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IterationOutcome {
    /// The updated state (store it: it is the checkpoint).
    pub state: FilterState,
    /// The posterior after this iteration's results.
    pub posterior: PosteriorSummary,
    /// The next batch or the reason to stop.
    pub next: Next,
    /// How the next batch was proposed (absent when stopping).
    pub proposal: Option<ProposalInfo>,
}

/// Validates the inputs and returns the state with the first (scrambled Halton) design
/// pending, and that design in physical units.
pub fn start(
    params: &[Parameter],
    settings: &FilterSettings,
    target: &Target,
) -> Result<(FilterState, Vec<Vec<f64>>), CalibError> {
    validate_all(params)?;
    settings.validate()?;
    target.validate()?;
    let n = settings.samples_per_iteration;
    let unit = scrambled_halton(n, params.len(), &mut iteration_rng(settings.seed, 0));
    let state = FilterState {
        params: params.to_vec(),
        settings: settings.clone(),
        target: target.clone(),
        iteration: 0,
        samples: vec![],
        pending: unit
            .iter()
            .map(|u| Pending {
                proposal: 0,
                unit: u.clone(),
            })
            .collect(),
        proposals: vec![Proposal {
            count: n,
            kind: ProposalKind::Uniform,
        }],
        stopped: None,
    };
    let physical = unit.iter().map(|u| unit_to_physical(params, u)).collect();
    Ok((state, physical))
}

/// Takes one result per pending proposal (in order; `None` = failed run), updates the
/// posterior and proposes the next batch or stops.
pub fn next_iteration(
    state: &FilterState,
    results: &[Option<SimCurve>],
) -> Result<IterationOutcome, CalibError> {
    if state.stopped.is_some() {
        return Err(CalibError::State(
            "the filter has stopped; extend it before asking for more".into(),
        ));
    }
    if results.len() != state.pending.len() {
        return Err(CalibError::Results(format!(
            "{} results for {} pending proposals; expected one entry (or None) per proposal",
            results.len(),
            state.pending.len()
        )));
    }
    let mut st = state.clone();
    for (p, r) in state.pending.iter().zip(results) {
        let residuals = r.as_ref().and_then(|c| relative_residuals(&st.target, c));
        st.samples.push(Sample {
            iteration: st.iteration,
            proposal: p.proposal,
            unit: p.unit.clone(),
            physical: unit_to_physical(&st.params, &p.unit),
            misfit: residuals.as_ref().map(|r| r.iter().map(|v| v * v).sum()),
            residuals,
        });
    }
    st.pending.clear();
    let posterior = posterior_of(&st)?;
    let stop = if st.iteration + 1 >= st.settings.max_iterations {
        Some(StopReason::MaxIterations)
    } else {
        converged(&st, &posterior)
    };
    if let Some(reason) = stop {
        st.stopped = Some(reason.clone());
        return Ok(IterationOutcome {
            state: st,
            posterior,
            next: Next::Stop(reason),
            proposal: None,
        });
    }
    st.iteration += 1;
    let weighed = weighed_samples(&st);
    let (proposals, info) = propose(&mut st, &weighed, posterior.sigma);
    Ok(IterationOutcome {
        state: st,
        posterior,
        next: Next::Proposals(proposals),
        proposal: Some(info),
    })
}

/// Reopens a stopped filter for `extra_iterations` more, proposing from the stored posterior.
pub fn extend(
    state: &FilterState,
    extra_iterations: usize,
) -> Result<(FilterState, Vec<Vec<f64>>), CalibError> {
    if state.stopped.is_none() {
        return Err(CalibError::State(
            "the filter is still running; only a stopped one can be extended".into(),
        ));
    }
    if extra_iterations == 0 {
        return Err(CalibError::Settings {
            field: "max_iterations",
            problem: "extend by 0; expected at least 1".into(),
        });
    }
    let mut st = state.clone();
    st.stopped = None;
    st.settings.max_iterations = st.iteration + 1 + extra_iterations;
    let sigma = posterior_of(&st)?.sigma;
    st.iteration += 1;
    let weighed = weighed_samples(&st);
    let (proposals, _) = propose(&mut st, &weighed, sigma);
    Ok((st, proposals))
}

/// The posterior over the samples in the state.
pub fn posterior_of(st: &FilterState) -> Result<PosteriorSummary, CalibError> {
    let weighed = weighed_samples(st);
    let (best, best_misfit) = st
        .samples
        .iter()
        .enumerate()
        .filter_map(|(i, s)| s.misfit.map(|m| (i, m)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .ok_or_else(|| {
            CalibError::Results("every sample so far failed; there is nothing to weigh".into())
        })?;
    let sigma = posterior_sigma(st, &weighed, best_misfit);
    let w = match st.settings.sigma_rule {
        SigmaRule::Marginal => marginal_weights(&weighed, st.target.x.len()),
        _ => weights(&weighed, sigma),
    };
    let unit: Vec<Vec<f64>> = st.samples.iter().map(|s| s.unit.clone()).collect();
    Ok(summarise(
        &st.params,
        &unit,
        &w,
        sigma,
        best,
        best_misfit,
        st.target.x.len(),
    ))
}

/// The σ of the reported posterior, by the settings' rule.
fn posterior_sigma(st: &FilterState, weighed: &[Weighed], best_misfit: f64) -> f64 {
    match st.settings.sigma_rule {
        SigmaRule::Fixed { sigma } => sigma,
        SigmaRule::EssTarget => {
            let n_ok = weighed.iter().filter(|w| w.misfit.is_some()).count() as f64;
            sigma_for_ess(weighed, st.settings.ess_target * n_ok).unwrap_or(1.0)
        }
        SigmaRule::ResidualVariance | SigmaRule::Marginal => {
            let dof = st.target.x.len().saturating_sub(st.params.len()).max(1);
            (best_misfit / dof as f64).max(f64::MIN_POSITIVE)
        }
    }
}

/// Each sample's misfit and importance correction under the weighting scheme.
fn weighed_samples(st: &FilterState) -> Vec<Weighed> {
    let densities = Densities::new(&st.params, &st.proposals);
    let log_q = |k: usize, x: &[f64]| densities.log_density(k, x);
    let total: usize = st.proposals.iter().map(|p| p.count).sum();
    let last = st.samples.last().map_or(0, |s| s.iteration);
    st.samples
        .iter()
        .map(|s| {
            let (misfit, log_correction) = match st.settings.weighting {
                Weighting::LastBatch => (s.misfit.filter(|_| s.iteration == last), 0.0),
                Weighting::PerBatchImportance => (s.misfit, -log_q(s.proposal, &s.unit)),
                Weighting::DeterministicMixture => {
                    let terms: Vec<f64> = st
                        .proposals
                        .iter()
                        .enumerate()
                        .map(|(k, p)| (p.count as f64 / total as f64).ln() + log_q(k, &s.unit))
                        .collect();
                    (s.misfit, -log_sum_exp(&terms))
                }
            };
            Weighed {
                misfit,
                log_correction,
            }
        })
        .collect()
}

/// The convergence check of the stop rule, trusted only once the weights carry at least
/// `max(d + 1, ess_target × samples_per_iteration)` effective samples: a collapsed weight set
/// has a tiny covariance and would otherwise look converged.
fn converged(st: &FilterState, post: &PosteriorSummary) -> Option<StopReason> {
    let s = &st.settings;
    let tol = s.tolerance;
    let min_ess = ((st.params.len() + 1) as f64).max(s.ess_target * s.samples_per_iteration as f64);
    (s.stop_rule == StopRule::NormalisedCovariance
        && post.ess >= min_ess
        && post.normalised_covariance < tol)
        .then_some(StopReason::Converged {
            normalised_covariance: post.normalised_covariance,
            tolerance: tol,
        })
}
