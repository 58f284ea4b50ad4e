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
use crate::curve::{SimCurve, Target, scored_residuals};
use crate::evidence::{Runs, best_log_evidence, evidence_rng, log_likelihood};
use crate::noise::{SimulatorNoise, mean_curve_misfits, simulator_variance};
use crate::params::{Parameter, unit_to_physical, validate_all};
use crate::posterior::{PosteriorSummary, SummaryInputs, summarise};
use crate::proposal::{Densities, Proposal, ProposalInfo, ProposalKind, iteration_rng, propose};
use crate::qmc::scrambled_halton;
pub use crate::samples::{Pending, Sample};
use crate::settings::{FilterSettings, SigmaRule, StopRule, Weighting};
use crate::weights::{Weighed, log_evidence, marginal_weights, sigma_for_ess, weights};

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
    // The last points repeat the first ones: their runs measure the simulator's noise.
    let k = settings.replicates();
    let mut unit = scrambled_halton(n - k, params.len(), &mut iteration_rng(settings.seed, 0));
    unit.extend_from_within(..k);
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
        let scored = r.as_ref().and_then(|c| scored_residuals(&st.target, c));
        let covers_target = scored.as_ref().is_none_or(|(_, n)| *n > 0);
        let residuals = scored.map(|(r, _)| r);
        st.samples.push(Sample {
            iteration: st.iteration,
            proposal: p.proposal,
            unit: p.unit.clone(),
            physical: unit_to_physical(&st.params, &p.unit),
            misfit: residuals.as_ref().map(|r| r.iter().map(|v| v * v).sum()),
            residuals,
            covers_target,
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
    let (proposals, info) = propose_into(&mut st, posterior.sigma);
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
    let (proposals, _) = propose_into(&mut st, sigma);
    Ok((st, proposals))
}

/// Draws the next batch into `st.pending` (its proposals appended to `st.proposals`) and
/// returns it in physical units. A stochastic simulator's noise widens the proposal's
/// likelihood (`σ + τ²`).
fn propose_into(st: &mut FilterState, sigma: f64) -> (Vec<Vec<f64>>, ProposalInfo) {
    let (weighed, noise) = noise_aware(st, weighed_samples(st), sigma, 1.0);
    let tau2 = noise.map_or(0.0, |n| n.tau2);
    let (pending, info) = propose(
        &st.params,
        &st.settings,
        st.iteration,
        &st.samples,
        &mut st.proposals,
        &weighed,
        sigma + tau2,
    );
    st.pending = pending;
    let physical = st
        .pending
        .iter()
        .map(|p| unit_to_physical(&st.params, &p.unit))
        .collect();
    (physical, info)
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
    let raw = weighed;
    let (weighed, noise) = noise_aware(st, raw.clone(), sigma, 1.0);
    let m = st.target.x.len();
    let w = match st.settings.sigma_rule {
        SigmaRule::Marginal => marginal_weights(&weighed, m),
        _ => weights(&weighed, sigma),
    };
    let unit: Vec<Vec<f64>> = st.samples.iter().map(|s| s.unit.clone()).collect();
    let inputs = SummaryInputs {
        sigma,
        most_probable_index: best,
        most_probable_misfit: best_misfit,
        n_observed: m,
        min_ess: min_ess(st),
        log_evidence: evidence_with_noise(st, &raw, &weighed, sigma, noise),
    };
    Ok(summarise(&st.params, &unit, &w, &inputs))
}

/// The weighed samples under the noise model, and the simulator's measured noise (`None`
/// for a deterministic simulator or without repeated runs): when repeated runs disagree,
/// each run is scored by the emulated mean curve with the simulator's noise added to the
/// observation noise ([`crate::noise`]), τ² scaled by `tau2_factor`. σ integrated out
/// (`marginal`) keeps the runs' own curves: its likelihood has no separate noise term.
fn noise_aware(
    st: &FilterState,
    weighed: Vec<Weighed>,
    sigma: f64,
    tau2_factor: f64,
) -> (Vec<Weighed>, Option<SimulatorNoise>) {
    let noise = simulator_variance(&st.samples, &st.target).filter(|n| n.tau2 > 0.0);
    let Some(n) = noise.filter(|_| st.settings.sigma_rule != SigmaRule::Marginal) else {
        return (weighed, None);
    };
    let tau2 = n.tau2 * tau2_factor;
    match mean_curve_misfits(&st.samples, &weighed, &st.target, sigma, tau2) {
        Some(w) => (w, Some(n)),
        None => (weighed, None),
    }
}

/// `ln Z` and its standard error ([`crate::evidence`]); with a measured simulator noise, the
/// plain estimate over the runs scored by their emulated mean curve, its error also holding
/// the spread of `ln Z` over τ² ± its standard error (half the difference, in quadrature).
fn evidence_with_noise(
    st: &FilterState,
    raw: &[Weighed],
    weighed: &[Weighed],
    sigma: f64,
    noise: Option<SimulatorNoise>,
) -> Option<(f64, f64)> {
    let log_lik = log_likelihood(&st.settings, &st.target)?;
    let Some(n) = noise else {
        let runs = Runs {
            params: &st.params,
            proposals: &st.proposals,
            samples: &st.samples,
            weighed,
        };
        let mut rng = evidence_rng(st.settings.seed, st.iteration);
        return best_log_evidence(&runs, &*log_lik, sigma, &mut rng);
    };
    let (lz, se) = log_evidence(weighed, &*log_lik)?;
    let at = |f: f64| log_evidence(&noise_aware(st, raw.to_vec(), sigma, f).0, &*log_lik);
    let spread = match (at(1.0 + n.rel_se), at((1.0 - n.rel_se).max(0.0))) {
        (Some(a), Some(b)) => 0.5 * (a.0 - b.0).abs(),
        _ => 0.0,
    };
    Some((lz, se.hypot(spread)))
}

/// The effective sample size a posterior needs to be trusted (and the stop rule to act):
/// `max(d + 1, ess_target × samples_per_iteration)`.
fn min_ess(st: &FilterState) -> f64 {
    let s = &st.settings;
    ((st.params.len() + 1) as f64).max(s.ess_target * s.samples_per_iteration as f64)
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
            let s = (best_misfit / dof as f64).max(f64::MIN_POSITIVE);
            // The best run's residuals hold the simulator's noise as well as the
            // observations'; the likelihood adds the measured τ² back (kept ≥ 1 % of s).
            match simulator_variance(&st.samples, &st.target) {
                Some(n) if st.settings.sigma_rule == SigmaRule::ResidualVariance => {
                    (s - n.in_residual_units(&st.target)).max(0.01 * s)
                }
                _ => s,
            }
        }
    }
}

/// Each sample's misfit and importance correction under the weighting scheme.
fn weighed_samples(st: &FilterState) -> Vec<Weighed> {
    let densities = Densities::new(&st.params, &st.proposals);
    let log_q = |k: usize, x: &[f64]| densities.log_density(k, x);
    let last = st.samples.last().map_or(0, |s| s.iteration);
    // A run that reached no observed point is scored no better than the worst run that did.
    let worst_covering = st
        .samples
        .iter()
        .filter(|s| s.covers_target)
        .filter_map(|s| s.misfit)
        .fold(f64::NEG_INFINITY, f64::max);
    st.samples
        .iter()
        .map(|s| {
            let misfit = s.misfit.map(|m| {
                if s.covers_target {
                    m
                } else {
                    m.max(worst_covering)
                }
            });
            let (misfit, log_correction) = match st.settings.weighting {
                Weighting::LastBatch => (misfit.filter(|_| s.iteration == last), 0.0),
                Weighting::PerBatchImportance => (misfit, -log_q(s.proposal, &s.unit)),
                Weighting::DeterministicMixture => (misfit, -densities.log_pooled(&s.unit)),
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
    (s.stop_rule == StopRule::NormalisedCovariance
        && post.ess >= min_ess(st)
        && post.normalised_covariance < tol)
        .then_some(StopReason::Converged {
            normalised_covariance: post.normalised_covariance,
            tolerance: tol,
        })
}
