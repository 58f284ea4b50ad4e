//! Every kind of oversized input is refused by a real `smectite serve` with
//! 413 or 422 naming the field, while the coordinator's peak memory (VmHWM
//! from /proc) stays bounded; and `simulate --set` refuses a value outside
//! the parameter's physical domain, naming the parameter.

use crate::support;

use serde_json::{Value, json};
use smectite_api::limits::*;
use support::*;

/// Peak resident memory (VmHWM) of process `pid`, bytes.
fn peak_rss(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).expect("/proc status");
    let kb: u64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .expect("VmHWM in /proc status");
    kb * 1024
}

/// The status and error message of a refused request.
fn refused(what: &str, (status, body): (u16, String), expected: u16, field: &str) {
    assert_eq!(status, expected, "{what}: {body}");
    let v: Value = serde_json::from_str(&body).unwrap_or_else(|_| panic!("{what}: {body}"));
    let msg = v["error"].as_str().unwrap_or_default();
    assert!(msg.contains(field), "{what}: {msg:?} should name {field:?}");
}

/// A JSON list of `n` zeros: 2 bytes of body per 8-byte number once parsed.
fn zeros(n: usize) -> String {
    let mut s = String::with_capacity(2 * n + 1);
    s.push('[');
    for i in 0..n {
        s.push_str(if i == 0 { "0" } else { ",0" });
    }
    s.push(']');
    s
}

/// A JSON object of `n` short keys: a few bytes of body per map entry.
fn many_keys(n: usize, value: &str) -> String {
    let entries: Vec<String> = (0..n).map(|i| format!("\"{i:x}\":{value}")).collect();
    format!("{{{}}}", entries.join(","))
}

/// A valid synthetic campaign with `field` replaced by the raw JSON `raw`.
fn campaign_with(base: &Value, field: &str, raw: &str) -> String {
    let mut v = base.clone();
    v[field] = json!("__RAW__");
    v.to_string().replace("\"__RAW__\"", raw)
}

#[test]
fn oversized_inputs_of_each_kind_are_refused_naming_the_field_with_bounded_memory() {
    let dir = tempfile::tempdir().unwrap();
    // The default body limit (4 MiB): the largest bodies a client may send.
    let server = Server::start(dir.path(), free_port());
    let pid = server.proc.child.id();
    let user = server.api();
    let (worker, worker_id) = registered_worker(&server, "limits");
    assert_eq!(worker_id, 1, "the bodies below name worker 1");
    let good = synthetic_campaign(8, 1, 1, 30.0);
    let id = user.submit(&good);
    let before = peak_rss(pid);

    // Bodies just under 4 MiB whose items are a couple of bytes each: parsed
    // without a bound they would hold several times the body.
    let body_items = (4 << 20) / 2 - 4096;
    let big_target = json!({"x": "__X__", "y": [1.0]})
        .to_string()
        .replace("\"__X__\"", &zeros(body_items));
    let campaigns = "/api/v1/campaigns";
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "target points",
            campaign_with(&good, "target", &big_target),
            "target.x",
        ),
        (
            "fixed parameters",
            campaign_with(&good, "fixed", &many_keys(350_000, "0")),
            "fixed",
        ),
        (
            "free parameters",
            campaign_with(
                &good,
                "parameters",
                &serde_json::to_string(&vec![json!({"name": "k1", "lo": 0, "hi": 1}); 100_000])
                    .unwrap(),
            ),
            "parameters",
        ),
        (
            "campaign name",
            campaign_with(
                &good,
                "name",
                &json!("n".repeat(MAX_NAME_LEN + 1)).to_string(),
            ),
            "name",
        ),
        (
            "command arguments",
            campaign_with(
                &good,
                "model",
                &json!({"kind": "command", "program": "p", "x_column": "x", "y_column": "y",
                    "args": vec![""; 500_000]})
                .to_string(),
            ),
            // The model is tagged by `kind`, so serde reads it whole before
            // its fields: the error names `model` and the bound.
            "model: more than 64 items",
        ),
    ];
    for (what, body, field) in &cases {
        refused(what, user.post_raw(campaigns, body.clone()), 422, field);
    }
    let mut long_param = good.clone();
    long_param["parameters"][0]["name"] = json!("k".repeat(MAX_KEY_LEN + 1));
    refused(
        "parameter name",
        user.post_raw(campaigns, long_param.to_string()),
        422,
        "parameters[0].name",
    );
    let mut dem = good.clone();
    dem["model"] = json!({"kind": "dem_oedometer", "preset": "febex-water-nc",
        "clusters": 1000, "particles_per_cluster": 1000});
    dem["parameters"] = json!([{"name": "mu", "lo": 0.0, "hi": 0.5}]);
    dem["fixed"] = json!({});
    refused(
        "DEM sample size",
        user.post_raw(campaigns, dem.to_string()),
        422,
        "model.clusters × model.particles_per_cluster",
    );
    dem["model"]["clusters"] = json!(8);
    dem["model"]["particles_per_cluster"] = json!(10);
    dem["model"]["timeout_s"] = json!(MAX_TIMEOUT_S + 1);
    refused(
        "DEM wall-clock limit",
        user.post_raw(campaigns, dem.to_string()),
        422,
        "model.timeout_s",
    );
    refused(
        "extend iterations",
        user.post_raw(
            &format!("/api/v1/campaigns/{id}/extend"),
            json!({"iterations": MAX_ITERATIONS + 1}).to_string(),
        ),
        422,
        "iterations",
    );
    refused(
        "a body over the limit",
        user.post_announcing(campaigns, 5 << 20),
        413,
        "bytes",
    );

    // Worker-side bodies: curves, series, error texts, labels.
    let result = |curve: String| {
        format!(
            "{{\"worker_id\": 1, \"attempt\": 1, \"curve\": {curve}, \"diagnostics\": {{\"wall_time_s\": 1}}}}"
        )
    };
    refused(
        "curve points",
        worker.post_raw(
            "/api/v1/jobs/1/result",
            result(format!("{{\"x\": {}, \"y\": [0]}}", zeros(body_items))),
        ),
        422,
        "curve.x",
    );
    let series = many_keys(MAX_CURVE_SERIES + 1, "[0]");
    refused(
        "curve series",
        worker.post_raw(
            "/api/v1/jobs/1/result",
            result(format!("{{\"x\": [0], \"y\": [0], \"series\": {series}}}")),
        ),
        422,
        "curve.series",
    );
    refused(
        "points of one series",
        worker.post_raw(
            "/api/v1/jobs/1/result",
            result(format!(
                "{{\"x\": [0], \"y\": [0], \"series\": {{\"e\": {}}}}}",
                zeros(body_items)
            )),
        ),
        422,
        "curve.series",
    );
    refused(
        "error text",
        worker.post_raw(
            "/api/v1/jobs/1/failure",
            json!({"worker_id": 1, "attempt": 1, "error": "e".repeat(MAX_ERROR_LEN + 1)})
                .to_string(),
        ),
        422,
        "error",
    );
    refused(
        "worker labels",
        worker.post_raw(
            "/api/v1/workers",
            format!(
                "{{\"name\": \"w\", \"host\": \"h\", \"slots\": 1, \"labels\": {}}}",
                many_keys(300_000, "\"\"")
            ),
        ),
        422,
        "labels",
    );

    // Each request held its body (at most 4 MiB), a copy of it while read,
    // and collections cut off at their bounds (the largest, a curve of
    // 100 000 points, is 0.8 MB): measured, those add about 5 MB to the
    // peak. The exception is the `model` object: tagged by `kind`, serde
    // reads it whole into its own buffer before its fields' bounds apply,
    // about 13 times its JSON for a list of empty strings, so the 1.5 MB of
    // `args` above add about 20 MB. 40 MiB covers both with the allocator's
    // slack; unbounded, the 4 MiB lists alone parse into 16 MB of numbers
    // each (32 MB while the vector doubles) and the 350 000-key map into
    // about 30 MB.
    let grown = peak_rss(pid).saturating_sub(before);
    eprintln!(
        "coordinator peak RSS grew by {:.1} MiB",
        grown as f64 / 1048576.0
    );
    assert!(
        grown < 40 << 20,
        "the coordinator's peak RSS grew by {grown} bytes while refusing oversized inputs"
    );
    // And it still serves.
    assert_eq!(user.campaign(id)["id"], id);
}

#[test]
fn simulate_set_outside_the_physical_domain_names_the_parameter() {
    let dir = tempfile::tempdir().unwrap();
    let out = smectite()
        .args([
            "simulate",
            "--preset",
            "febex-water",
            "--clusters",
            "2",
            "--set",
            "mu=-0.3",
        ])
        .arg("--out")
        .arg(dir.path())
        .output()
        .expect("run smectite simulate");
    assert!(!out.status.success(), "simulate ran with mu = -0.3");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("`mu` = -0.3") && err.contains(">= 0"), "{err}");
    assert!(
        !dir.path().join("curve.csv").exists(),
        "nothing is simulated"
    );
}
