//! The campaign scheduler: the filter's first proposals on submission, and
//! the advance of each complete iteration through `next_iteration`.

use crate::settings::{self, filter_settings, parameters, target};
use crate::{ApiError, AppState, job_seed};
use smectite_api::{CampaignStatus, CreateCampaign, Curve};
use smectite_calib::{FilterState, Next, SimCurve, StopReason};
use smectite_store::{Decision, IterationInputs, NewJob};
use std::time::Duration;
use tokio::sync::watch;

/// The filter's initial state (JSON) and the first iteration's jobs.
pub(crate) fn plan_start(spec: &CreateCampaign) -> Result<(String, Vec<NewJob>), ApiError> {
    let (state, proposals) =
        smectite_calib::start(&parameters(spec), &filter_settings(spec), &target(spec))
            .map_err(|e| ApiError::invalid(e.to_string()))?;
    Ok((
        serde_json::to_string(&state)?,
        jobs_for(spec, 0, &proposals),
    ))
}

/// The state and jobs that extend a stopped campaign by `iterations`.
pub(crate) fn plan_extend(
    spec: &CreateCampaign,
    final_state_json: &str,
    next_iteration: i64,
    iterations: u32,
) -> Result<(String, Vec<NewJob>), ApiError> {
    let state: FilterState = serde_json::from_str(final_state_json)
        .map_err(|e| ApiError::conflict(format!("stored filter state unreadable: {e}")))?;
    let (state, proposals) = smectite_calib::extend(&state, iterations as usize)
        .map_err(|e| ApiError::conflict(e.to_string()))?;
    Ok((
        serde_json::to_string(&state)?,
        jobs_for(spec, next_iteration, &proposals),
    ))
}

/// One job per proposal and target, target fastest (job index = proposal
/// × targets + target): the free values by parameter order merged with the
/// fixed ones for that target, and the proposal's derived seed, the same
/// for each of its targets (one sample, several loadings).
fn jobs_for(spec: &CreateCampaign, iteration: i64, proposals: &[Vec<f64>]) -> Vec<NewJob> {
    let targets = spec.target_count();
    proposals
        .iter()
        .enumerate()
        .flat_map(|(index, values)| {
            let seed = job_seed(spec.seed, iteration as u64, index as u64);
            (0..targets).map(move |k| NewJob {
                parameters: spec.job_parameters(k, values),
                seed,
            })
        })
        .collect()
}

/// One result per proposal from the jobs' curves (in job order): a
/// proposal's runs joined over the targets ([`smectite_calib::joint_curve`]).
fn proposal_results(spec: &CreateCampaign, curves: Vec<Option<Curve>>) -> Vec<Option<SimCurve>> {
    let parts = settings::parts(spec);
    let runs: Vec<Option<SimCurve>> = curves
        .into_iter()
        .map(|c| c.map(|c| SimCurve { x: c.x, y: c.y }))
        .collect();
    runs.chunks(parts.len())
        .map(|sims| smectite_calib::joint_curve(&parts, sims))
        .collect()
}

/// Feeds a complete iteration's results to the filter.
fn decide(inputs: IterationInputs) -> Decision {
    let fail = |reason: String| Decision::Fail { reason };
    let state: FilterState = match serde_json::from_str(&inputs.state_json) {
        Ok(s) => s,
        Err(e) => {
            return fail(format!(
                "stored filter state of iteration {} unreadable: {e}",
                inputs.iteration
            ));
        }
    };
    let results = proposal_results(&inputs.spec, inputs.results);
    let outcome = match smectite_calib::next_iteration(&state, &results) {
        Ok(o) => o,
        Err(e) => {
            return fail(format!(
                "the filter stopped at iteration {}: {e}",
                inputs.iteration
            ));
        }
    };
    let (posterior_json, state_json) = match (
        serde_json::to_string(&outcome.posterior),
        serde_json::to_string(&outcome.state),
    ) {
        (Ok(p), Ok(s)) => (p, s),
        (Err(e), _) | (_, Err(e)) => {
            return fail(format!("could not serialise the filter output: {e}"));
        }
    };
    match outcome.next {
        Next::Proposals(p) => Decision::Next {
            posterior_json,
            state_json,
            jobs: jobs_for(&inputs.spec, inputs.iteration + 1, &p),
        },
        Next::Stop(reason) => {
            let (status, reason) = match reason {
                StopReason::Converged {
                    normalised_covariance,
                    tolerance,
                } => (
                    CampaignStatus::Converged,
                    format!(
                        "converged: normalised covariance {normalised_covariance:.3e} < tolerance {tolerance:.3e}"
                    ),
                ),
                StopReason::MaxIterations => (
                    CampaignStatus::Finished,
                    format!(
                        "reached the iteration limit after iteration {}",
                        inputs.iteration
                    ),
                ),
            };
            Decision::Stop {
                posterior_json,
                state_json,
                status,
                reason,
            }
        }
    }
}

/// Runs CPU-bound filter work on the blocking pool, so leases and
/// heartbeats are served while it computes.
pub(crate) async fn off_runtime<T, F>(work: F) -> Result<T, ApiError>
where
    F: FnOnce() -> T + Send + 'static,
    T: Send + 'static,
{
    tokio::task::spawn_blocking(work)
        .await
        .map_err(|e| ApiError::internal(format!("filter task: {e}")))
}

/// Expires stale leases, then advances every running campaign whose
/// current iteration is complete: its inputs are read, the filter decides
/// off the async runtime and outside any transaction, and the decision is
/// applied in a short one. Returns how many advanced.
pub(crate) async fn pass(state: &AppState) -> Result<usize, ApiError> {
    let now = state.clock.now();
    let expired = state.store.expire_leases(now).await?;
    if !expired.is_empty() {
        // An expiry past a job's limit fails it: a waiting discovery batch must look.
        state.bump_jobs_changed();
        tracing::info!("{} expired lease(s) returned to the queue", expired.len());
    }
    let mut advanced = 0;
    for id in state.store.running_campaigns().await? {
        let Some(inputs) = state.store.iteration_inputs(id).await? else {
            continue;
        };
        let iteration = inputs.iteration;
        let decision = off_runtime(move || decide(inputs)).await?;
        if state
            .store
            .apply_decision(id, iteration, decision, state.clock.now())
            .await?
        {
            tracing::info!("campaign {id}: iteration {iteration} finished");
            advanced += 1;
        }
    }
    Ok(advanced)
}

/// Runs passes every `tick`, and at once when a job finishes, until `stop`.
/// The first pass runs at start, so a restarted coordinator picks up
/// iterations completed before it went down.
pub(crate) async fn run(state: AppState, tick: Duration, mut stop: watch::Receiver<bool>) {
    loop {
        if let Err(e) = pass(&state).await {
            tracing::error!("scheduler pass failed: {e}");
        }
        tokio::select! {
            _ = state.wake.notified() => {}
            _ = tokio::time::sleep(tick) => {}
            _ = stop.changed() => return,
        }
    }
}
