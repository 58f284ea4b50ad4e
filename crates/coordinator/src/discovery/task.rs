//! A discovery's workflow on the coordinator: a blocking task whose simulator queues
//! each batch of runs as jobs of its variant's campaign (one per target) (found again, not queued twice,
//! when a job with the same parameters and seed exists) and waits for the workers'
//! results. The workflow is a pure function of its seed, so a coordinator started again
//! re-runs it ([`resume_all`]) and the runs already done come back from the jobs table.

use super::joint::TargetSimulator;
use super::plan::{Plan, execute};
use crate::AppState;
use smectite_api::{CreateCampaign, CreateDiscovery, DiscoveryStatus, FilterSpec, TargetSpec};
use smectite_calib::SimCurve;
use smectite_discover::{Point, Progress, Run, Variant, via_batch};
use smectite_store::{NewJob, RunState, StoreError};
use std::collections::BTreeMap;
use std::sync::Mutex;
use std::sync::atomic::Ordering;
use std::time::Duration;
use tokio::runtime::Handle;

/// The longest a waiting batch sleeps between reads of its jobs' states when nothing
/// wakes it (every result, failure, expiry, cancel and close does).
const IDLE_CHECK: Duration = Duration::from_secs(2);

/// The campaign that carries each variant's jobs on each target ([`Plan::run_label`]):
/// that model, the discovery's parameters and the target's curve; one attempt per job (a
/// run that fails once fails again).
pub(crate) fn carriers(req: &CreateDiscovery, plan: &Plan) -> Vec<(String, CreateCampaign)> {
    let mut effects = vec![None];
    effects.extend(
        plan.problem
            .candidates
            .iter()
            .map(|c| Some(c.name.as_str())),
    );
    let runs = effects
        .into_iter()
        .flat_map(|effect| (0..plan.targets.len()).map(move |k| (effect, k)));
    runs.filter_map(|(effect, k)| {
        let t = &plan.targets[k];
        let model = t.variants.model(effect)?.clone();
        let label = plan.run_label(effect, k);
        Some((
            label.clone(),
            CreateCampaign {
                name: format!("{} [{label}]", req.name),
                model,
                parameters: req.parameters.clone(),
                fixed: req.fixed.clone(),
                target: Some(TargetSpec {
                    x: t.curve.x.clone(),
                    y: t.curve.y.clone(),
                    y_err: None,
                }),
                targets: Vec::new(),
                filter: FilterSpec::default(),
                seed: req.seed,
                max_attempts: 1,
                max_lease_expiries: 10,
                lease_seconds: 300.0,
            },
        ))
    })
    .collect()
}

/// Starts the workflow of every running discovery (a coordinator's start).
pub(crate) async fn resume_all(state: &AppState) -> Result<usize, StoreError> {
    let ids = state.store.running_discoveries().await?;
    for id in &ids {
        spawn(state.clone(), *id);
    }
    Ok(ids.len())
}

/// Runs discovery `id`'s workflow on a blocking thread.
pub(crate) fn spawn(state: AppState, id: i64) {
    let handle = Handle::current();
    tokio::task::spawn_blocking(move || run(&state, &handle, id));
}

fn run(state: &AppState, handle: &Handle, id: i64) {
    let outcome = (|| -> Result<Result<(String, String), String>, StoreError> {
        let Some(row) = handle.block_on(state.store.discovery(id))? else {
            return Ok(Err(format!("discovery {id} vanished")));
        };
        let plan = match Plan::new(&row.spec) {
            Ok(p) => p,
            Err(e) => return Ok(Err(e)),
        };
        let campaigns = handle
            .block_on(state.store.discovery_variants(id))?
            .into_iter()
            .collect();
        let sim = Jobs {
            state,
            handle,
            id,
            plan: &plan,
            campaigns,
            stopped: Mutex::new(None),
        };
        let result = execute(&plan, &plan.joint(&sim), &sim);
        if let Some(e) = sim.stopped.into_inner().expect("stop lock") {
            return Err(e);
        }
        Ok(result.and_then(|report| {
            let json = serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?;
            Ok((json + "\n", report.to_markdown()))
        }))
    })();
    let now = state.clock.now();
    let ended = match outcome {
        Ok(Ok((json, md))) => handle.block_on(state.store.end_discovery(
            id,
            DiscoveryStatus::Done,
            Some((&json, &md)),
            None,
            now,
        )),
        Ok(Err(e)) => handle.block_on(state.store.end_discovery(
            id,
            DiscoveryStatus::Failed,
            None,
            Some(&e),
            now,
        )),
        // Cancelled, or the coordinator is closing: the discovery stays as it is.
        Err(e) => {
            tracing::info!("discovery {id}: stopped: {e}");
            return;
        }
    };
    match ended {
        Ok(()) => tracing::info!("discovery {id}: ended"),
        Err(e) => tracing::info!("discovery {id}: not ended here: {e}"),
    }
}

/// The simulator of one discovery: each run a job of its variant's campaign on its target.
struct Jobs<'a> {
    state: &'a AppState,
    handle: &'a Handle,
    id: i64,
    plan: &'a Plan,
    campaigns: BTreeMap<String, i64>,
    /// Why the discovery stopped running (cancelled, closing, storage): every later
    /// batch fails at once and nothing is written.
    stopped: Mutex<Option<StoreError>>,
}

impl Jobs<'_> {
    fn stop(&self, e: StoreError) {
        self.stopped.lock().expect("stop lock").get_or_insert(e);
    }

    fn is_stopped(&self) -> bool {
        self.stopped.lock().expect("stop lock").is_some()
    }

    /// Whether the discovery may go on: still running and the coordinator open.
    fn still_running(&self) -> Result<(), StoreError> {
        if self.state.closing.load(Ordering::SeqCst) {
            return Err(StoreError::Conflict("the coordinator is closing".into()));
        }
        match self
            .handle
            .block_on(self.state.store.discovery_status(self.id))?
        {
            Some(DiscoveryStatus::Running) => Ok(()),
            _ => Err(StoreError::Conflict(format!(
                "discovery {} is no longer running",
                self.id
            ))),
        }
    }

    fn batch(
        &self,
        variant: Variant<'_>,
        names: &[String],
        runs: &[(usize, Run)],
    ) -> Result<Vec<Option<SimCurve>>, StoreError> {
        // Subscribed before queueing, so no result of these jobs can be missed.
        let mut changed = self.state.jobs_changed.subscribe();
        // Each target's jobs go to its campaign; the ids come back in the order of `runs`.
        let mut ids = vec![0; runs.len()];
        for k in 0..self.plan.targets.len() {
            let label = self.plan.run_label(variant.effect, k);
            let campaign = *self.campaigns.get(&label).ok_or_else(|| {
                StoreError::Conflict(format!("no campaign for variant `{label}`"))
            })?;
            let mine: Vec<usize> = (0..runs.len()).filter(|&i| runs[i].0 == k).collect();
            if mine.is_empty() {
                continue;
            }
            let jobs: Vec<NewJob> = mine
                .iter()
                .map(|&i| {
                    let r = &runs[i].1;
                    let point = Point {
                        names,
                        values: &r.values,
                    };
                    let (_, parameters) = self.plan.job(variant, k, point).ok_or_else(|| {
                        StoreError::Conflict(format!("no job for variant `{label}`"))
                    })?;
                    Ok(NewJob {
                        parameters,
                        seed: r.seed,
                    })
                })
                .collect::<Result<_, StoreError>>()?;
            let queued = self
                .handle
                .block_on(self.state.store.queue_runs(campaign, &jobs))?;
            for (i, id) in mine.into_iter().zip(queued) {
                ids[i] = id;
            }
        }
        loop {
            // Seen before the read: a job ending after it wakes the wait below.
            changed.borrow_and_update();
            if self.handle.block_on(self.state.store.pending_runs(&ids))? == 0 {
                break;
            }
            self.still_running()?;
            // Elapsed or changed alike: read the states again.
            let _ = self
                .handle
                .block_on(tokio::time::timeout(IDLE_CHECK, changed.changed()));
        }
        let states = self.handle.block_on(self.state.store.run_states(&ids))?;
        Ok(states
            .into_iter()
            .map(|s| match s {
                RunState::Done(c) => Some(SimCurve { x: c.x, y: c.y }),
                _ => None,
            })
            .collect())
    }
}

impl TargetSimulator for Jobs<'_> {
    fn simulate(
        &self,
        variant: Variant<'_>,
        target: usize,
        point: Point<'_>,
        seed: u64,
    ) -> Option<SimCurve> {
        via_batch(point, seed, |names, run| {
            self.simulate_batch(variant, names, &[(target, run)])
        })
    }

    fn simulate_batch(
        &self,
        variant: Variant<'_>,
        names: &[String],
        runs: &[(usize, Run)],
    ) -> Vec<Option<SimCurve>> {
        if !self.is_stopped() {
            match self.batch(variant, names, runs) {
                Ok(curves) => return curves,
                Err(e) => self.stop(e),
            }
        }
        vec![None; runs.len()]
    }
}

impl Progress for Jobs<'_> {
    fn stage(&self, name: &str, _runs: usize) {
        let now = self.state.clock.now();
        if let Err(e) = self
            .handle
            .block_on(self.state.store.set_discovery_stage(self.id, name, now))
        {
            self.stop(e);
        }
    }
}
