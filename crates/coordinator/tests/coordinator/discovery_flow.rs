//! Discoveries through the REST API: submitted, their runs leased and run by a worker
//! loop (the worker's own model code), the report the same as the in-process workflow's
//! on the same request and seed; a coordinator closed mid-discovery and opened again
//! finishes it without running a finished job twice; two targets at once (one job per
//! target and run, the workflow on their joint curve) the same way; refusals.

use crate::common;

use axum::http::StatusCode;
use common::*;
use serde_json::{Value, json};
use smectite_api::{CreateDiscovery, ModelSpec};
use smectite_calib::SimCurve;
use smectite_coordinator::Coordinator;
use smectite_coordinator::discovery::joint::TargetSimulator;
use smectite_coordinator::discovery::plan::{Plan, execute};
use smectite_discover::{Point, Silent, Variant};
use smectite_worker::model::{Policy, RunContext, RunInput, build};
use tokio_util::sync::CancellationToken;

/// The analytic test-bed's data with `hardening` (h = 0.01) on, seed 0 (x in Pa), and a
/// small budget: the filter at 4 × 16 per calibration, 20 replicates, 10 absorbability
/// evaluations; `bond_stress` (exactly a larger p_c) as the second candidate.
fn request() -> Value {
    let t = smectite_discover::testbed::target(Some(("hardening", 0.01)), 0);
    json!({
        "name": "hardening",
        "model": {"kind": "analytic"},
        "parameters": [{"name": "lambda", "lo": 0.05, "hi": 0.25},
                       {"name": "p_c", "lo": 5.0, "hi": 200.0, "scale": "log"}],
        "target": {"x": t.x.iter().map(|s| s * 1e3).collect::<Vec<_>>(), "y": t.y},
        "filter": {"samples_per_iteration": 12, "max_iterations": 3},
        "seed": 0,
        "discover": {"candidates": ["hardening"], "observation": 0.003,
                     "simulator": 0.0017, "replicates": 20, "absorb_evaluations": 10,
                     "absorb_seeds": 1}
    })
}

/// Two samples of the test-bed's material with `hardening` (h = 0.01) on, preconsolidated
/// to p_c = 20 and 60 kPa (`loose`, `dense`; seeds 0 and 1): one λ and h, p_c per target
/// (`discover.per_target`), the Laplace calibrator and otherwise the budget of [`request`].
fn two_targets() -> Value {
    let sample = |p_c: f64, seed| {
        let t = smectite_discover::testbed::target_at([0.12, p_c], Some(("hardening", 0.01)), seed);
        (t.x.iter().map(|s| s * 1e3).collect::<Vec<_>>(), t.y)
    };
    let ((x0, y0), (x1, y1)) = (sample(20.0, 0), sample(60.0, 1));
    let mut r = request();
    let body = body_of(&mut r);
    body.remove("target");
    body.insert(
        "targets".into(),
        json!([{"name": "loose", "x": x0, "y": y0}, {"name": "dense", "x": x1, "y": y1}]),
    );
    r["discover"]["per_target"] = json!(["p_c"]);
    // Four parameters in the extension: the filter at 3 × 12 leaves its evidence short of
    // 6 on these data; the Laplace calibrator is the test-bed's own.
    body_of(&mut r).remove("filter");
    r["discover"]["calibrator"] = json!("laplace");
    r
}

fn body_of(r: &mut Value) -> &mut serde_json::Map<String, Value> {
    r.as_object_mut().unwrap()
}

/// The job of a variant, target and point, run in-process by the worker's model code:
/// what `smectite discover` does without a coordinator.
struct InProcess<'a>(&'a Plan);

impl TargetSimulator for InProcess<'_> {
    fn simulate(
        &self,
        variant: Variant<'_>,
        target: usize,
        point: Point<'_>,
        seed: u64,
    ) -> Option<SimCurve> {
        let (model, parameters) = self.0.job(variant, target, point)?;
        run(model, parameters, seed).map(|c| SimCurve { x: c.x, y: c.y })
    }
}

fn run(
    model: &ModelSpec,
    parameters: std::collections::BTreeMap<String, f64>,
    seed: u64,
) -> Option<smectite_api::Curve> {
    let ctx = RunContext {
        cancel: CancellationToken::new(),
        threads: 1,
    };
    let out = build(model, &Policy::default())
        .ok()?
        .run(&RunInput { parameters, seed }, &ctx)
        .ok()?;
    Some(out.curve)
}

/// Leases and runs jobs until the discovery ends or `limit` jobs ran; returns how many ran.
async fn work(c: &Coordinator, worker: &Registered, id: i64, limit: usize) -> usize {
    let mut ran = 0;
    while ran < limit {
        let jobs = lease(c, worker, (limit - ran).min(50) as u32).await;
        if jobs.is_empty() {
            let (_, v) = get(c, &format!("/api/v1/discoveries/{id}")).await;
            if v["status"] != "running" {
                return ran;
            }
            tokio::time::sleep(std::time::Duration::from_millis(5)).await;
            continue;
        }
        for job in &jobs {
            let model: ModelSpec = serde_json::from_value(job["model"].clone()).unwrap();
            let parameters = serde_json::from_value(job["parameters"].clone()).unwrap();
            let seed = job["seed"].as_u64().unwrap();
            let curve = run(&model, parameters, seed).expect("the test-bed runs");
            let (s, v) = post_result(c, worker, job, serde_json::to_value(curve).unwrap()).await;
            assert_eq!(s, StatusCode::OK, "{v}");
            ran += 1;
        }
    }
    ran
}

async fn submit_discovery(c: &Coordinator, body: Value) -> (StatusCode, Value) {
    post_as_user(c, "/api/v1/discoveries", Some(body)).await
}

/// Runs planned over every variant of a discovery.
fn planned(view: &Value) -> i64 {
    view["runs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["planned"].as_i64().unwrap())
        .sum()
}

fn local_report(body: Value) -> Value {
    let req: CreateDiscovery = serde_json::from_value(body).unwrap();
    let plan = Plan::new(&req).unwrap();
    let sim = InProcess(&plan);
    serde_json::to_value(execute(&plan, &plan.joint(&sim), &Silent).unwrap()).unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_discovery_run_by_workers_reports_what_the_in_process_workflow_reports() {
    let clock = ManualClock::new(1000.0);
    let (_dir, c) = open_temp(&clock).await;
    let (s, v) = submit_discovery(&c, request()).await;
    assert_eq!(s, StatusCode::CREATED, "{v}");
    let id = v["id"].as_i64().unwrap();
    assert_eq!(v["status"], "running");
    let worker = register(&c).await;
    let ran = work(&c, &worker, id, usize::MAX).await;
    let (_, view) = get(&c, &format!("/api/v1/discoveries/{id}")).await;
    assert_eq!(view["status"], "done", "{view}");
    // Every job ran once: the runs asked for are the runs made.
    assert_eq!(planned(&view) as usize, ran, "{view}");
    assert!(ran as i64 <= view["runs_most"].as_i64().unwrap(), "{view}");
    let (s, r) = get(&c, &format!("/api/v1/discoveries/{id}/report")).await;
    assert_eq!(s, StatusCode::OK, "{r}");
    let local = local_report(request());
    assert_eq!(
        r["report"], local,
        "the coordinator's report is the in-process one"
    );
    assert_eq!(view["verdict"], local["verdict"]);
    assert_eq!(view["effect"], local["effect"]);
    assert_eq!(
        (&local["verdict"], &local["effect"]),
        (&json!("effect"), &json!("hardening")),
        "{}",
        local["reason"]
    );
    assert!(r["markdown"].as_str().unwrap().contains("hardening"));
    // The variants' campaigns are not campaigns of the filter's listing.
    let (_, campaigns) = get(&c, "/api/v1/campaigns").await;
    assert_eq!(campaigns, json!([]));
    // A finished discovery cannot be cancelled.
    let (s, _) = post_as_user(&c, &format!("/api/v1/discoveries/{id}/cancel"), None).await;
    assert_eq!(s, StatusCode::CONFLICT);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn two_targets_run_by_workers_report_what_the_in_process_workflow_reports() {
    let clock = ManualClock::new(1000.0);
    let (_dir, c) = open_temp(&clock).await;
    let (s, v) = submit_discovery(&c, two_targets()).await;
    assert_eq!(s, StatusCode::CREATED, "{v}");
    let id = v["id"].as_i64().unwrap();
    let worker = register(&c).await;
    let ran = work(&c, &worker, id, usize::MAX).await;
    let (_, view) = get(&c, &format!("/api/v1/discoveries/{id}")).await;
    assert_eq!(view["status"], "done", "{view}");
    assert_eq!(planned(&view) as usize, ran, "{view}");
    assert!(ran as i64 <= view["runs_most"].as_i64().unwrap(), "{view}");
    // One campaign per variant and target (a target's job is queued once for runs that
    // differ only in another target's parameters, so their counts may differ).
    let labels: Vec<&str> = view["runs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["model"].as_str().unwrap())
        .collect();
    assert_eq!(
        labels,
        [
            "base@loose",
            "base@dense",
            "hardening@loose",
            "hardening@dense"
        ]
    );
    let (_, r) = get(&c, &format!("/api/v1/discoveries/{id}/report")).await;
    let local = local_report(two_targets());
    assert_eq!(
        r["report"], local,
        "the coordinator's report is the in-process one"
    );
    // The hidden effect is named on the two samples together, and the gap shrinks.
    assert_eq!(
        (&local["verdict"], &local["effect"]),
        (&json!("effect"), &json!("hardening")),
        "{}",
        local["reason"]
    );
    assert!(local["gap_after"].as_f64().unwrap() < local["gap_before"].as_f64().unwrap());
    // The base has one p_c per target, and the joint target holds both samples' points.
    let names: Vec<&str> = local["base"]["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["prior"]["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["lambda", "p_c@loose", "p_c@dense"]);
    assert_eq!(local["data"]["x"].as_array().unwrap().len(), 24);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_coordinator_opened_again_finishes_the_discovery_without_rerunning_finished_jobs() {
    let clock = ManualClock::new(1000.0);
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("c.sqlite");
    let c = open(&db, &clock).await;
    let (s, v) = submit_discovery(&c, request()).await;
    assert_eq!(s, StatusCode::CREATED, "{v}");
    let id = v["id"].as_i64().unwrap();
    let worker = register(&c).await;
    let before = work(&c, &worker, id, 40).await;
    let (_, view) = get(&c, &format!("/api/v1/discoveries/{id}")).await;
    assert_eq!(before, 40, "{view}");
    c.close().await;
    // The old workflow stops on the closed store; a new coordinator runs it again.
    tokio::time::sleep(std::time::Duration::from_millis(200)).await;
    let c = open(&db, &clock).await;
    assert_eq!(c.resume_discoveries().await.unwrap(), 1);
    let (_, view) = get(&c, &format!("/api/v1/discoveries/{id}")).await;
    assert_eq!(view["status"], "running", "{view}");
    let worker = register(&c).await;
    let after = work(&c, &worker, id, usize::MAX).await;
    let (_, view) = get(&c, &format!("/api/v1/discoveries/{id}")).await;
    assert_eq!(view["status"], "done", "{view}");
    // No job ran twice: the runs made before and after are the jobs asked for.
    assert_eq!((before + after) as i64, planned(&view), "{view}");
    let (_, r) = get(&c, &format!("/api/v1/discoveries/{id}/report")).await;
    assert_eq!(r["report"], local_report(request()));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_discoveries_are_refused_naming_the_field_and_workers_and_unknown_ids_too() {
    let clock = ManualClock::new(1000.0);
    let (_dir, c) = open_temp(&clock).await;
    let with = |path: &[&str], value: Value| {
        let mut r = request();
        let (last, parents) = path.split_last().unwrap();
        let mut at = &mut r;
        for p in parents {
            at = &mut at[*p];
        }
        at[*last] = value;
        r
    };
    let cases = [
        (
            with(&["discover", "candidates"], json!(["hardening", "gravity"])),
            "discover.candidates[1]",
        ),
        (
            with(&["discover", "candidates"], json!(["micro_porosity"])),
            "cannot extend model kind",
        ),
        (
            with(&["discover", "observation"], Value::Null),
            "discover.observation",
        ),
        (
            with(&["discover", "replicates"], json!(5)),
            "discover.replicates",
        ),
        (
            with(&["discover", "max_runs"], json!(10)),
            "discover.max_runs = 10",
        ),
        (
            with(
                &["target"],
                json!({"x": [1e4, 2e4, 3e4], "y": [1.0, 0.9, 0.8]}),
            ),
            "target: 3 points",
        ),
        (
            with(
                &["parameters"],
                json!([{"name": "kappa", "lo": 0.05, "hi": 0.25},
                       {"name": "p_c", "lo": 5.0, "hi": 200.0, "scale": "log"}]),
            ),
            "parameters",
        ),
    ];
    let two = |edit: &dyn Fn(&mut Value)| {
        let mut r = two_targets();
        edit(&mut r);
        r
    };
    let two_target_cases = [
        (
            two(&|r| r["discover"]["per_target"] = json!(["p_c", "kappa"])),
            "discover.per_target[1]: `kappa` is no free parameter",
        ),
        (
            two(&|r| r["parameters"][1]["name"] = json!("p_c@nowhere")),
            "parameters[1].name (\"p_c@nowhere\")",
        ),
        (
            two(&|r| {
                for t in r["targets"].as_array_mut().unwrap() {
                    t["x"] = json!([1e4, 2e4]);
                    t["y"] = json!([1.0, 0.9]);
                }
            }),
            "targets: the 2 targets' joint curve has 4 points; expected at least 5",
        ),
        (
            two(&|r| r["discover"]["micro_porosity_presets"] = json!({"nowhere": "febex-nacl-nc"})),
            "discover.micro_porosity_presets.nowhere: no target `nowhere`",
        ),
        (
            two(&|r| r["targets"][1]["name"] = json!("loose")),
            "targets[1].name (\"loose\"): the name appears twice",
        ),
        (
            with(&["discover", "per_target"], json!(["p_c"])),
            "discover.per_target: given with one target",
        ),
    ];
    for (body, needle) in cases.into_iter().chain(two_target_cases) {
        assert_refused(
            submit_discovery(&c, body).await,
            StatusCode::UNPROCESSABLE_ENTITY,
            &[needle],
        );
    }
    let (s, _) = call(
        &c,
        "POST",
        "/api/v1/discoveries",
        Some(WORKER),
        Some(request()),
    )
    .await;
    assert_eq!(s, StatusCode::FORBIDDEN, "a worker token cannot submit");
    let (s, _) = call(&c, "GET", "/api/v1/discoveries", Some(WORKER), None).await;
    assert_eq!(s, StatusCode::FORBIDDEN, "nor read");
    for uri in ["/api/v1/discoveries/99", "/api/v1/discoveries/99/report"] {
        assert_refused(get(&c, uri).await, StatusCode::NOT_FOUND, &["discovery 99"]);
    }
    assert_refused(
        post_as_user(&c, "/api/v1/discoveries/99/cancel", None).await,
        StatusCode::NOT_FOUND,
        &["discovery 99"],
    );
    // A running discovery has no report yet, and cancelling it stops its jobs.
    let (_, v) = submit_discovery(&c, request()).await;
    let id = v["id"].as_i64().unwrap();
    loop {
        let (_, v) = get(&c, &format!("/api/v1/discoveries/{id}")).await;
        if planned(&v) > 0 {
            break;
        }
        tokio::time::sleep(std::time::Duration::from_millis(5)).await;
    }
    assert_refused(
        get(&c, &format!("/api/v1/discoveries/{id}/report")).await,
        StatusCode::CONFLICT,
        &["running"],
    );
    let (s, v) = post_as_user(&c, &format!("/api/v1/discoveries/{id}/cancel"), None).await;
    assert_eq!(
        (s, &v["status"]),
        (StatusCode::OK, &json!("cancelled")),
        "{v}"
    );
    let worker = register(&c).await;
    assert!(
        lease(&c, &worker, 10).await.is_empty(),
        "no job of a cancelled discovery"
    );
}
