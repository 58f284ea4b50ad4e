//! `smectite campaign …`, `smectite report` on a coordinator's database and
//! `smectite calibrate --extend`, run as a user runs them: the real binary
//! against a live coordinator on 127.0.0.1, with the analytic synthetic model
//! (instant runs) so that every test takes seconds.

use crate::support;

use std::path::Path;
use std::process::Output;
use std::time::Duration;

use support::*;

/// The synthetic benchmark's campaign as a campaign file, `samples` per
/// iteration for at most `iterations`.
fn synthetic_file(dir: &Path, samples: usize, iterations: usize) -> std::path::PathBuf {
    let (x, y) = synthetic_target();
    let kpa: Vec<String> = x.iter().map(|s| format!("{}", s / 1e3)).collect();
    let e: Vec<String> = y.iter().map(f64::to_string).collect();
    let text = format!(
        r#"
name = "synthetic"
seed = 3
lease_seconds = 30.0

[model]
kind = "synthetic"

[[parameters]]
name = "k1"
lo = 100.0
hi = 5000.0

[[parameters]]
name = "rk_c"
lo = 1e-3
hi = 1.0
scale = "log"

[[parameters]]
name = "rk_t"
lo = 0.0
hi = 1.0

[[parameters]]
name = "mu"
lo = 0.0
hi = 1.0

[fixed]
D_s = 4.0

[target]
stress_kpa = [{}]
void_ratio = [{}]

[filter]
samples_per_iteration = {samples}
max_iterations = {iterations}

[local]
workers = 1
"#,
        kpa.join(", "),
        e.join(", ")
    );
    let path = dir.join(format!("synthetic-{samples}-{iterations}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

/// `smectite campaign ARGS` against `server`; the raw output.
fn campaign(server: &Server, args: &[&str]) -> Output {
    smectite()
        .arg("campaign")
        .args(args)
        .args(["--coordinator", &server.url()])
        .env("SMECTITE_USER_TOKEN", USER_TOKEN)
        .output()
        .expect("the binary runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// As [`campaign`], expecting success; its standard output.
fn campaign_ok(server: &Server, args: &[&str]) -> String {
    let out = campaign(server, args);
    assert!(
        out.status.success(),
        "campaign {args:?} failed:\n{}\n{}",
        text(&out.stdout),
        text(&out.stderr)
    );
    text(&out.stdout)
}

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn submit_twice_list_watch_and_export_every_sample_with_its_curve() {
    let dir = tempfile::tempdir().unwrap();
    let server = Server::start(dir.path(), free_port());
    let file = synthetic_file(dir.path(), 12, 2);
    let file_s = file.to_str().unwrap();

    let id: i64 = campaign_ok(&server, &["submit", file_s])
        .trim()
        .parse()
        .unwrap();
    let again = campaign(&server, &["submit", file_s]);
    assert!(again.status.success());
    assert_eq!(text(&again.stdout).trim(), id.to_string(), "the same id");
    assert!(
        text(&again.stderr).contains("submitted already"),
        "{}",
        text(&again.stderr)
    );
    let api = server.api();
    assert_eq!(
        api.get("/api/v1/campaigns").as_array().unwrap().len(),
        1,
        "no duplicate"
    );

    let worker = Worker::start(&server.url(), dir.path(), "w0", &WorkerOpts::default());
    let watched = campaign_ok(&server, &["watch", &id.to_string()]);
    let view = api.campaign(id);
    let status = view["status"].as_str().unwrap().to_string();
    assert!(status == "finished" || status == "converged", "{view}");
    assert!(
        watched.contains(&status),
        "watch ends on the final status:\n{watched}"
    );
    assert!(watched.contains("posterior after iteration"), "{watched}");
    let log = worker.proc.log_text();
    assert!(log.contains("INFO"), "the worker logged:\n{log}");
    assert!(
        !log.contains('\u{1b}'),
        "no colour codes in a log file:\n{log}"
    );

    let listed = campaign_ok(&server, &["list"]);
    let row = listed
        .lines()
        .find(|l| l.split_whitespace().next() == Some(&id.to_string()))
        .unwrap_or_else(|| panic!("campaign {id} in:\n{listed}"));
    assert!(row.contains(&status) && row.ends_with("synthetic"), "{row}");

    // CSV: one row per job, a curve for every finished one.
    let out = dir.path().join("export");
    campaign_ok(
        &server,
        &["export", &id.to_string(), "--out", out.to_str().unwrap()],
    );
    let mut samples = csv::Reader::from_path(out.join("samples.csv")).unwrap();
    let header: Vec<String> = samples
        .headers()
        .unwrap()
        .iter()
        .map(String::from)
        .collect();
    for column in [
        "iteration",
        "index",
        "job_id",
        "status",
        "worker",
        "attempts",
        "weight",
        "misfit",
        "k1",
        "rk_c",
        "rk_t",
        "mu",
        "D_s",
    ] {
        assert!(header.iter().any(|h| h == column), "{column} in {header:?}");
    }
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let rows: Vec<csv::StringRecord> = samples.records().map(Result::unwrap).collect();
    let jobs = view["jobs_total"]["done"].as_u64().unwrap()
        + view["jobs_total"]["failed"].as_u64().unwrap();
    assert_eq!(rows.len() as u64, jobs, "one row per job");

    let mut curves = csv::Reader::from_path(out.join("curves.csv")).unwrap();
    let mut curve_points: std::collections::BTreeMap<i64, (Vec<f64>, Vec<f64>)> =
        Default::default();
    for r in curves.records().map(Result::unwrap) {
        let c = curve_points.entry(r[0].parse().unwrap()).or_default();
        c.0.push(r[1].parse().unwrap());
        c.1.push(r[2].parse().unwrap());
    }
    let spec = &view["spec"];
    let target = smectite_calib::Target {
        x: floats(&spec["target"]["x"]),
        y: floats(&spec["target"]["y"]),
        y_err: None,
    };
    let mut first_weights = 0.0;
    for r in &rows {
        assert_eq!(&r[col("status")], "done", "the synthetic model never fails");
        assert_eq!(&r[col("worker")], "w0");
        let job: i64 = r[col("job_id")].parse().unwrap();
        let (x, y) = curve_points
            .remove(&job)
            .expect("the job's curve in curves.csv");
        // The misfit column is the filter's S of the exported curve; both
        // cross the CSV as shortest round-trip decimals, so equality is exact
        // up to the order of summation (1e-12 relative).
        let misfit: f64 = r[col("misfit")].parse().unwrap();
        let again = smectite_calib::misfit(&target, &smectite_calib::SimCurve { x, y }).unwrap();
        assert!(
            (misfit - again).abs() <= 1e-12 * again.max(1e-300),
            "job {job}: exported misfit {misfit}, recomputed {again}"
        );
        let weight: f64 = r[col("weight")].parse().unwrap();
        assert!((0.0..=1.0).contains(&weight), "weight {weight}");
        if &r[col("iteration")] == "0" {
            first_weights += weight;
        }
    }
    assert!(curve_points.is_empty(), "no curve without its sample");
    // After iteration 0 the posterior is over its samples alone: weights sum to 1.
    assert!(
        (first_weights - 1.0).abs() < 1e-9,
        "iteration 0 weights sum to {first_weights}"
    );

    // JSON: the same rows, each finished one with its curve inline.
    let json_dir = dir.path().join("export-json");
    campaign_ok(
        &server,
        &[
            "export",
            &id.to_string(),
            "--format",
            "json",
            "--out",
            json_dir.to_str().unwrap(),
        ],
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(json_dir.join("samples.json")).unwrap())
            .unwrap();
    let json = json.as_array().unwrap();
    assert_eq!(json.len(), rows.len());
    assert!(
        json.iter()
            .all(|r| !r["curve"]["x"].as_array().unwrap().is_empty())
    );
    assert_eq!(json[0]["parameters"]["D_s"], 4.0);

    // A second copy on request; `report` on the database then lists both ids.
    let copy: i64 = campaign_ok(&server, &["submit", file_s, "--again"])
        .trim()
        .parse()
        .unwrap();
    assert_ne!(copy, id);
    let report = smectite()
        .args(["report", server.db.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!report.status.success());
    let err = text(&report.stderr);
    assert!(
        err.contains("--campaign")
            && err.contains(&format!("  {id} `synthetic`"))
            && err.contains(&format!("  {copy} `synthetic`")),
        "{err}"
    );
    let report_dir = dir.path().join("report");
    let report = smectite()
        .args([
            "report",
            server.db.to_str().unwrap(),
            "--campaign",
            &id.to_string(),
        ])
        .args(["--out", report_dir.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(report.status.success(), "{}", text(&report.stderr));
    assert!(report_dir.join("posterior.csv").is_file());
}

#[test]
fn cancel_resume_and_extend_from_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let server = Server::start(dir.path(), free_port());
    let file = synthetic_file(dir.path(), 8, 1);
    let id = campaign_ok(&server, &["submit", file.to_str().unwrap()]);
    let id = id.trim();
    let api = server.api();
    let n: i64 = id.parse().unwrap();

    // No worker yet: the campaign is still running when cancelled.
    assert!(campaign_ok(&server, &["cancel", id]).contains("cancelled"));
    assert_eq!(api.campaign(n)["status"], "cancelled");
    let twice = campaign(&server, &["cancel", id]);
    assert!(
        !twice.status.success(),
        "a cancelled campaign cannot be cancelled"
    );
    assert!(
        text(&twice.stderr).contains("409"),
        "{}",
        text(&twice.stderr)
    );
    assert!(campaign_ok(&server, &["resume", id]).contains("running"));

    let _worker = Worker::start(&server.url(), dir.path(), "w0", &WorkerOpts::default());
    wait_finished(&api, n, Duration::from_secs(60));
    let before = api.get(&format!("/api/v1/campaigns/{n}/iterations"));
    assert_eq!(before.as_array().unwrap().len(), 1);

    let refused = campaign(&server, &["extend", id, "--iterations", "0"]);
    assert!(!refused.status.success());
    assert!(
        text(&refused.stderr).contains("--iterations"),
        "{}",
        text(&refused.stderr)
    );
    assert!(campaign_ok(&server, &["extend", id, "--iterations", "1"]).contains("running"));
    campaign_ok(&server, &["watch", id]);
    let after = api.get(&format!("/api/v1/campaigns/{n}/iterations"));
    assert_eq!(after.as_array().unwrap().len(), 2, "one iteration added");
    assert!(after[1]["posterior"].is_object(), "and closed");
}

#[test]
fn calibrate_names_what_changed_and_extends_when_only_the_limit_grew() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let out_s = out.to_str().unwrap();
    let calibrate = |file: &Path, extra: &[&str]| {
        smectite()
            .args(["calibrate", file.to_str().unwrap(), "--out", out_s])
            .args(extra)
            .output()
            .unwrap()
    };
    let first = calibrate(&synthetic_file(dir.path(), 8, 1), &[]);
    assert!(first.status.success(), "{}", text(&first.stderr));

    let grown = synthetic_file(dir.path(), 8, 3);
    let refused = calibrate(&grown, &[]);
    assert!(!refused.status.success());
    let err = text(&refused.stderr);
    assert!(
        err.contains("filter.max_iterations is 1 in the database and 3 in the file"),
        "{err}"
    );
    assert!(err.contains("--extend"), "{err}");

    let other = synthetic_file(dir.path(), 10, 1);
    let err = text(&calibrate(&other, &["--extend"]).stderr);
    assert!(
        err.contains("filter.samples_per_iteration is 8 in the database and 10"),
        "{err}"
    );
    assert!(err.contains("another --out folder"), "{err}");

    let extended = calibrate(&grown, &["--extend"]);
    assert!(extended.status.success(), "{}", text(&extended.stderr));
    let db = out.join("campaign.db");
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    let iterations = runtime.block_on(async {
        let store = smectite_store::Store::open(&db).await.unwrap();
        let n = store.iterations(1).await.unwrap().len();
        store.close().await;
        n
    });
    assert_eq!(iterations, 3, "extended up to the file's limit");
}

#[test]
fn output_into_a_closed_pipe_ends_the_command_quietly() {
    use std::os::unix::process::ExitStatusExt;
    let dir = tempfile::tempdir().unwrap();
    let server = Server::start(dir.path(), free_port());
    let mut child = smectite()
        .args(["campaign", "list", "--coordinator", &server.url()])
        .env("SMECTITE_USER_TOKEN", USER_TOKEN)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // The reader goes away before the table is printed, as `| head` does.
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.signal(), Some(libc::SIGPIPE), "{:?}", out.status);
    assert!(out.stderr.is_empty(), "{}", text(&out.stderr));
}
