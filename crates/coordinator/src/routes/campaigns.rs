//! User-scope campaign endpoints: submit, list, inspect, cancel, resume.

use crate::extract::{Json, Path};
use crate::settings::filter_settings;
use crate::{ApiError, AppState, scheduler, validate};
use axum::extract::State;
use axum::http::StatusCode;
use smectite_api::*;
use smectite_store::CampaignRow;

/// The window over which the result rate behind the ETA is measured.
const RATE_WINDOW_S: f64 = 600.0;

/// Submit a campaign: stored with its first iteration's jobs.
#[utoipa::path(post, path = "/api/v1/campaigns", tag = "campaigns", request_body = CreateCampaign,
    security(("bearer" = [])),
    responses((status = 201, body = CampaignView), (status = 400, body = ErrorBody), (status = 401, body = ErrorBody),
        (status = 403, body = ErrorBody), (status = 413, body = ErrorBody), (status = 422, body = ErrorBody)))]
pub(crate) async fn create(
    State(s): State<AppState>,
    Json(spec): Json<CreateCampaign>,
) -> Result<(StatusCode, axum::Json<CampaignView>), ApiError> {
    if s.refuse_command_models && matches!(spec.model, ModelSpec::Command { .. }) {
        return Err(ApiError::invalid(
            "model.kind: `command` is refused by this coordinator (started with \
             --refuse-command-models); expected dem_oedometer or synthetic",
        ));
    }
    validate::campaign(&spec)?;
    let (spec, (state_json, jobs)) = scheduler::off_runtime(move || {
        let plan = scheduler::plan_start(&spec);
        plan.map(|p| (spec, p))
    })
    .await??;
    let id = s
        .store
        .create_campaign(&spec, &state_json, &jobs, s.clock.now())
        .await?;
    let row = s
        .store
        .campaign(id)
        .await?
        .ok_or_else(|| ApiError::not_found(format!("campaign {id} vanished")))?;
    Ok((StatusCode::CREATED, axum::Json(view(&s, row).await?)))
}

/// Every campaign.
#[utoipa::path(get, path = "/api/v1/campaigns", tag = "campaigns", security(("bearer" = [])),
    responses((status = 200, body = Vec<CampaignView>), (status = 401, body = ErrorBody)))]
pub(crate) async fn list(
    State(s): State<AppState>,
) -> Result<axum::Json<Vec<CampaignView>>, ApiError> {
    let mut out = Vec::new();
    for row in s.store.campaigns().await? {
        out.push(view(&s, row).await?);
    }
    Ok(axum::Json(out))
}

/// One campaign: status, iteration, job counts, ETA.
#[utoipa::path(get, path = "/api/v1/campaigns/{id}", tag = "campaigns",
    params(("id" = i64, Path, description = "the campaign")), security(("bearer" = [])),
    responses((status = 200, body = CampaignView), (status = 404, body = ErrorBody)))]
pub(crate) async fn get(
    State(s): State<AppState>,
    Path(id): Path<i64>,
) -> Result<axum::Json<CampaignView>, ApiError> {
    Ok(axum::Json(view(&s, load(&s, id).await?).await?))
}

/// Stop handing out a campaign's jobs (leased ones return to the queue).
#[utoipa::path(post, path = "/api/v1/campaigns/{id}/cancel", tag = "campaigns",
    params(("id" = i64, Path, description = "the campaign")), security(("bearer" = [])),
    responses((status = 200, body = CampaignView), (status = 404, body = ErrorBody),
        (status = 409, body = ErrorBody, description = "not running")))]
pub(crate) async fn cancel(
    State(s): State<AppState>,
    Path(id): Path<i64>,
) -> Result<axum::Json<CampaignView>, ApiError> {
    s.store.cancel_campaign(id, s.clock.now()).await?;
    Ok(axum::Json(view(&s, load(&s, id).await?).await?))
}

/// Continue a cancelled campaign where it stopped.
#[utoipa::path(post, path = "/api/v1/campaigns/{id}/resume", tag = "campaigns",
    params(("id" = i64, Path, description = "the campaign")), security(("bearer" = [])),
    responses((status = 200, body = CampaignView), (status = 404, body = ErrorBody),
        (status = 409, body = ErrorBody, description = "not cancelled")))]
pub(crate) async fn resume(
    State(s): State<AppState>,
    Path(id): Path<i64>,
) -> Result<axum::Json<CampaignView>, ApiError> {
    s.store.resume_campaign(id, s.clock.now()).await?;
    s.wake.notify_one();
    Ok(axum::Json(view(&s, load(&s, id).await?).await?))
}

/// Add iterations to a converged or finished campaign, proposed from its
/// stored posterior.
#[utoipa::path(post, path = "/api/v1/campaigns/{id}/extend", tag = "campaigns", request_body = ExtendCampaign,
    params(("id" = i64, Path, description = "the campaign")), security(("bearer" = [])),
    responses((status = 200, body = CampaignView), (status = 404, body = ErrorBody),
        (status = 409, body = ErrorBody, description = "not stopped"), (status = 422, body = ErrorBody)))]
pub(crate) async fn extend(
    State(s): State<AppState>,
    Path(id): Path<i64>,
    Json(r): Json<ExtendCampaign>,
) -> Result<axum::Json<CampaignView>, ApiError> {
    validate::extend_iterations(r.iterations)?;
    let (spec, final_state, last) = s.store.extension_inputs(id).await?;
    let (state_json, jobs) = scheduler::off_runtime(move || {
        scheduler::plan_extend(&spec, &final_state, last + 1, r.iterations)
    })
    .await??;
    s.store
        .extend_campaign(id, last, &state_json, &jobs, s.clock.now())
        .await?;
    Ok(axum::Json(view(&s, load(&s, id).await?).await?))
}

pub(crate) async fn load(s: &AppState, id: i64) -> Result<CampaignRow, ApiError> {
    s.store
        .campaign(id)
        .await?
        .ok_or_else(|| ApiError::not_found(format!("campaign {id} does not exist")))
}

async fn view(s: &AppState, row: CampaignRow) -> Result<CampaignView, ApiError> {
    let now = s.clock.now();
    let jobs = s.store.job_counts(row.id, Some(row.iteration)).await?;
    let jobs_total = s.store.job_counts(row.id, None).await?;
    let eta_s = if row.status == CampaignStatus::Running {
        let window = RATE_WINDOW_S.min(now - row.created_at);
        let recent = s.store.results_since(row.id, now - window).await? as f64;
        let settings = filter_settings(&row.spec);
        let later = settings
            .max_iterations
            .saturating_sub(row.iteration as usize + 1)
            * settings.samples_per_iteration
            * row.spec.target_count();
        let remaining = (jobs.queued + jobs.leased) as f64 + later as f64;
        (recent > 0.0 && window > 0.0).then(|| remaining / (recent / window))
    } else {
        None
    };
    Ok(CampaignView {
        id: row.id,
        name: row.spec.name.clone(),
        status: row.status,
        iteration: row.iteration,
        jobs,
        jobs_total,
        stop_reason: row.stop_reason,
        eta_s,
        created_at: row.created_at,
        spec: row.spec,
    })
}
