//! User-scope reads: iterations, samples with weights, posteriors, curves.

use super::campaigns::load;
use crate::extract::{Path, Query};
use crate::{ApiError, AppState, csv_out};
use axum::extract::State;
use axum::http::{HeaderMap, header};
use axum::response::{IntoResponse, Response};
use serde::Deserialize;
use smectite_api::*;
use smectite_calib::PosteriorSummary;
use utoipa::{IntoParams, ToSchema};

/// A campaign's iterations with their posteriors.
#[utoipa::path(get, path = "/api/v1/campaigns/{id}/iterations", tag = "reads",
    params(("id" = i64, Path, description = "the campaign")), security(("bearer" = [])),
    responses((status = 200, body = Vec<IterationView>), (status = 404, body = ErrorBody)))]
pub(crate) async fn iterations(
    State(s): State<AppState>,
    Path(id): Path<i64>,
) -> Result<axum::Json<Vec<IterationView>>, ApiError> {
    load(&s, id).await?;
    let mut out = Vec::new();
    for it in s.store.iterations(id).await? {
        let posterior = it
            .posterior_json
            .as_deref()
            .map(|p| posterior_view(it.iteration, p))
            .transpose()?;
        out.push(IterationView {
            iteration: it.iteration,
            jobs: it.jobs,
            started_at: it.started_at,
            finished_at: it.finished_at,
            duration_s: it.finished_at.map(|f| f - it.started_at),
            posterior,
        });
    }
    Ok(axum::Json(out))
}

/// The parameter sets of one iteration, with their weights once computed.
#[utoipa::path(get, path = "/api/v1/campaigns/{id}/iterations/{n}/samples", tag = "reads",
    params(("id" = i64, Path, description = "the campaign"), ("n" = i64, Path, description = "the iteration, from 0")),
    security(("bearer" = [])),
    responses((status = 200, body = Vec<SampleView>), (status = 404, body = ErrorBody)))]
pub(crate) async fn samples(
    State(s): State<AppState>,
    Path((id, n)): Path<(i64, i64)>,
) -> Result<axum::Json<Vec<SampleView>>, ApiError> {
    let spec = load(&s, id).await?.spec;
    let its = s.store.iterations(id).await?;
    let Some(it) = its.iter().find(|it| it.iteration == n) else {
        return Err(ApiError::not_found(format!(
            "campaign {id} has no iteration {n}"
        )));
    };
    // The filter's weights run over every parameter set so far, iteration
    // by iteration; each set ran one job per target, target fastest.
    let targets = spec.target_count() as i64;
    let offset: i64 = its
        .iter()
        .filter(|i| i.iteration < n)
        .map(|i| total(&i.jobs))
        .sum::<i64>()
        / targets;
    let weights = match &it.posterior_json {
        Some(p) => Some(serde_json::from_str::<PosteriorSummary>(p)?.weights),
        None => None,
    };
    let rows = s.store.samples(id, n).await?;
    Ok(axum::Json(
        rows.into_iter()
            .map(|record| SampleView {
                weight: weights
                    .as_ref()
                    .and_then(|w| w.get((offset + record.index / targets) as usize).copied()),
                target: Some(spec.target_name((record.index % targets) as usize).into()),
                record,
            })
            .collect(),
    ))
}

/// The latest posterior summary.
#[utoipa::path(get, path = "/api/v1/campaigns/{id}/posterior", tag = "reads",
    params(("id" = i64, Path, description = "the campaign")), security(("bearer" = [])),
    responses((status = 200, body = PosteriorView), (status = 404, body = ErrorBody, description = "no iteration finished yet")))]
pub(crate) async fn posterior(
    State(s): State<AppState>,
    Path(id): Path<i64>,
) -> Result<axum::Json<PosteriorView>, ApiError> {
    load(&s, id).await?;
    let its = s.store.iterations(id).await?;
    let latest = its
        .iter()
        .rev()
        .find_map(|it| it.posterior_json.as_deref().map(|p| (it.iteration, p)));
    let (n, p) = latest.ok_or_else(|| {
        ApiError::not_found(format!(
            "campaign {id} has no posterior yet: iteration 0 is still running"
        ))
    })?;
    Ok(axum::Json(posterior_view(n, p)?))
}

/// `?format=json|csv` for a curve.
#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub(crate) struct CurveFormat {
    /// `json` or `csv`; left out, `Accept: text/csv` selects CSV and anything else JSON.
    #[param(inline)]
    format: Option<CurveFormatName>,
}

/// The formats a curve is served in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub(crate) enum CurveFormatName {
    /// `application/json`: the [`Curve`] object.
    Json,
    /// `text/csv`: a header and one row per point.
    Csv,
}

/// The accepted curve of a job, as JSON or CSV.
#[utoipa::path(get, path = "/api/v1/jobs/{job_id}/curve", tag = "reads",
    params(("job_id" = i64, Path, description = "the job"), CurveFormat), security(("bearer" = [])),
    responses((status = 200, description = "the curve", content((Curve = "application/json"), (String = "text/csv"))),
        (status = 404, body = ErrorBody, description = "no such job, or no result yet")))]
pub(crate) async fn curve(
    State(s): State<AppState>,
    Path(job_id): Path<i64>,
    Query(q): Query<CurveFormat>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let csv = match q.format {
        Some(f) => f == CurveFormatName::Csv,
        None => headers
            .get(header::ACCEPT)
            .and_then(|v| v.to_str().ok())
            .is_some_and(|v| v.contains("text/csv")),
    };
    let curve = s
        .store
        .curve(job_id)
        .await?
        .ok_or_else(|| ApiError::not_found(format!("job {job_id} has no result yet")))?;
    if csv {
        let text =
            csv_out::curve_csv(&curve).map_err(|e| ApiError::invalid(format!("curve: {e}")))?;
        Ok(([(header::CONTENT_TYPE, "text/csv")], text).into_response())
    } else {
        Ok(axum::Json(curve).into_response())
    }
}

fn total(j: &JobCounts) -> i64 {
    j.queued + j.leased + j.done + j.failed
}

fn posterior_view(iteration: i64, json: &str) -> Result<PosteriorView, ApiError> {
    let p: PosteriorSummary = serde_json::from_str(json)?;
    Ok(PosteriorView {
        iteration,
        names: p.names,
        mean: p.mean,
        std: p.std,
        covariance: p.covariance,
        credible_intervals: p
            .credible_intervals
            .into_iter()
            .map(|(a, b)| [a, b])
            .collect(),
        most_probable: p.most_probable,
        ess: p.ess,
        min_ess: p.min_ess,
        low_ess: p.low_ess,
        sigma: p.sigma,
        log_evidence: p.log_evidence,
        log_evidence_se: p.log_evidence_se,
        modes: p
            .modes
            .into_iter()
            .map(|m| ParameterModesView {
                name: m.name,
                modes: m
                    .modes
                    .into_iter()
                    .map(|m| ModeView {
                        mass: m.mass,
                        mean: m.mean,
                        std: m.std,
                    })
                    .collect(),
            })
            .collect(),
    })
}
