//! `smectite discover` end to end on the analytic test-bed of `smectite-discover`: a hidden
//! effect is named and the gap shrinks, the base model's own data give `none`, a discovery
//! killed mid-run resumes to the same report without simulating its recorded runs again,
//! two `[[targets]]` are compared at once on their joint curve, and bad input is refused
//! naming the field. The data are the hidden-effect suite's
//! stored targets (`crates/discover/data/hidden_effects_tuning.csv`).

use serde_json::Value;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The example file: the `hardening` case (h = 0.005), seed 0, Laplace calibrator.
const HARDENING: &str = include_str!("../../../../config/discover-analytic.toml");
const TARGETS: &str = include_str!("../../../discover/data/hidden_effects_tuning.csv");

fn smectite() -> Command {
    Command::new(env!("CARGO_BIN_EXE_smectite"))
}

/// `[target]` of the suite's case `label` at `seed`, in the file's form.
fn target_table(label: &str, seed: u64) -> String {
    let rows: Vec<(&str, &str)> = TARGETS
        .lines()
        .skip(1)
        .filter_map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0] == label && f[1] == seed.to_string()).then_some((f[2], f[3]))
        })
        .collect();
    assert_eq!(rows.len(), 12, "{label} seed {seed}");
    let (s, e): (Vec<&str>, Vec<&str>) = rows.into_iter().unzip();
    format!(
        "[target]\nstress_kpa = [{}]\nvoid_ratio = [{}]\n",
        s.join(", "),
        e.join(", ")
    )
}

/// The example file with its `[target]` replaced.
fn with_target(target: &str) -> String {
    let start = HARDENING.find("[target]").unwrap();
    let end = HARDENING.find("[discover]").unwrap();
    format!("{}{target}\n{}", &HARDENING[..start], &HARDENING[end..])
}

fn discover(file: &str, dir: &Path, extra: &[&str]) -> Output {
    let path = dir.join("discover.toml");
    std::fs::write(&path, file).unwrap();
    smectite()
        .arg("discover")
        .arg(&path)
        .arg("--out")
        .arg(dir.join("out"))
        .args(extra)
        .output()
        .expect("the binary runs")
}

fn report(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("out/report.json")).unwrap()).unwrap()
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The count of `runs: N new` in the closing line.
fn new_runs(err: &str) -> usize {
    let line = err.lines().find(|l| l.starts_with("runs: ")).expect(err);
    line["runs: ".len()..]
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap()
}

#[test]
fn a_hidden_effect_is_named_and_the_gap_shrinks() {
    let dir = tempfile::tempdir().unwrap();
    let out = discover(HARDENING, dir.path(), &["--jobs", "2"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let r = report(dir.path());
    assert_eq!(r["verdict"], "effect", "{}", r["reason"]);
    assert_eq!(r["effect"], "hardening");
    let (before, after) = (
        r["gap_before"].as_f64().unwrap(),
        r["gap_after"].as_f64().unwrap(),
    );
    // The measurement noise alone leaves an RMSE of about 0.3 % of e ≈ 0.0025.
    assert!(after < before && after < 0.004, "{before} → {after}");
    // The truth, h = 0.005, inside the named candidate's 95 % interval.
    let winner = r["candidates"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "hardening")
        .unwrap();
    let h = &winner["model"]["parameters"][2]["posterior"]["interval"];
    assert!(
        h[0].as_f64().unwrap() < 0.005 && 0.005 < h[1].as_f64().unwrap(),
        "{h}"
    );
    let md = std::fs::read_to_string(dir.path().join("out/report.md")).unwrap();
    assert!(
        md.contains("hardening") && md.contains("](fit.svg)"),
        "{md}"
    );
    for svg in ["fit.svg", "residuals.svg"] {
        let text = std::fs::read_to_string(dir.path().join("out").join(svg)).unwrap();
        assert!(text.contains("<svg") && text.contains("<polygon"), "{svg}");
    }
    let err = stderr(&out);
    for stage in [
        "base calibration: up to",
        "base check: up to 100 runs",
        "hardening calibration:",
    ] {
        assert!(err.contains(stage), "{stage}: {err}");
    }
}

/// The suite's `hardening` case on two specimens (seeds 0 and 1) as two `[[targets]]`:
/// each run is one job per target and the workflow sees the 24 points together; it names
/// `hardening`, and `report.md` says which points are whose.
#[test]
fn two_targets_name_the_hidden_effect_on_their_joint_curve() {
    let dir = tempfile::tempdir().unwrap();
    let table = |name: &str, seed| {
        target_table("hardening h=0.005", seed)
            .replace("[target]\n", &format!("[[targets]]\nname = \"{name}\"\n"))
    };
    let file = with_target(&format!("{}\n{}", table("first", 0), table("second", 1)));
    let out = discover(&file, dir.path(), &["--jobs", "2"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let r = report(dir.path());
    assert_eq!(
        (&r["verdict"], &r["effect"]),
        (&Value::from("effect"), &Value::from("hardening")),
        "{}",
        r["reason"]
    );
    assert_eq!(r["data"]["x"].as_array().unwrap().len(), 24);
    let md = std::fs::read_to_string(dir.path().join("out/report.md")).unwrap();
    assert!(
        md.contains("## Targets")
            && md.contains("| first | 1–12 |")
            && md.contains("| second | 13–24 |"),
        "{md}"
    );
    // One parameter per target for a name the base and candidates lack is refused.
    let bad = file.replace("[discover]\n", "[discover]\nper_target = [\"kappa\"]\n");
    let err = refused(&bad);
    assert!(
        err.contains("discover.per_target[0]: `kappa` is no free parameter"),
        "{err}"
    );
}

/// The default calibrator (the filter) on data the base model made: `none`, and no
/// candidate is calibrated.
#[test]
fn the_base_models_own_data_give_none() {
    let dir = tempfile::tempdir().unwrap();
    let file = with_target(&target_table("null", 0)).replace("calibrator = \"laplace\"\n", "");
    let out = discover(&file, dir.path(), &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    let r = report(dir.path());
    assert_eq!(r["verdict"], "none", "{}", r["reason"]);
    assert!(r["effect"].is_null() && r["gap_after"].is_null());
    assert!(r["base"]["p_value"].as_f64().unwrap() >= 0.1);
    for c in r["candidates"].as_array().unwrap() {
        assert!(c["model"].is_null(), "{}", c["name"]);
        assert!(c["absorbability"]["delta_chi2"].is_number());
    }
}

/// Killed with SIGKILL mid-run, the discovery resumes from its journal: the same report
/// as an uninterrupted run, and only the runs not yet recorded are simulated.
#[test]
fn a_killed_discovery_resumes_to_the_same_report_with_fewer_new_runs() {
    // 2 ms a run: about 3300 runs take 3–4 s on two jobs, long enough to kill midway.
    let slow = HARDENING.replace("kind = \"analytic\"", "kind = \"analytic\"\ndelay_ms = 2");
    let whole = tempfile::tempdir().unwrap();
    let out = discover(&slow, whole.path(), &["--jobs", "2"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let total = new_runs(&stderr(&out));

    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("discover.toml");
    std::fs::write(&path, &slow).unwrap();
    let journal = dir.path().join("out/runs.jsonl");
    let mut child = smectite()
        .arg("discover")
        .arg(&path)
        .args([
            "--out",
            dir.path().join("out").to_str().unwrap(),
            "--jobs",
            "2",
        ])
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    let lines = || {
        std::fs::read_to_string(&journal)
            .map(|t| t.lines().count())
            .unwrap_or(0)
    };
    while lines() < total / 3 {
        assert!(start.elapsed() < Duration::from_secs(30), "no progress");
        assert!(child.try_wait().unwrap().is_none(), "ended before the kill");
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let recorded = lines() - 1; // the header
    assert!(recorded < total, "{recorded} of {total}");

    let out = discover(&slow, dir.path(), &["--jobs", "2"]);
    let err = stderr(&out);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("resuming:"), "{err}");
    let resumed = new_runs(&err);
    // Every recorded run is replayed; a line cut short by the kill is made again.
    assert!(
        resumed + recorded >= total && resumed <= total - recorded + 1,
        "{resumed} new after {recorded} recorded, {total} in all"
    );
    assert_eq!(report(dir.path()), report(whole.path()));
}

fn refused(file: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let out = discover(file, dir.path(), &[]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(!dir.path().join("out/runs.jsonl").exists());
    stderr(&out)
}

#[test]
fn bad_input_is_refused_naming_the_field() {
    // Three points cannot constrain the largest model's three parameters.
    let three = with_target(
        "[target]\nstress_kpa = [10.0, 100.0, 1000.0]\nvoid_ratio = [1.15, 0.97, 0.80]\n",
    );
    let err = refused(&three);
    assert!(
        err.contains("target: 3 points; expected at least 4"),
        "{err}"
    );

    let unknown = HARDENING.replace(
        "[discover]\n",
        "[discover]\ncandidates = [\"hardening\", \"magnetism\"]\n",
    );
    let err = refused(&unknown);
    assert!(
        err.contains("discover.candidates[1]: unknown candidate `magnetism`"),
        "{err}"
    );

    let foreign = HARDENING.replace(
        "[discover]\n",
        "[discover]\ncandidates = [\"micro_porosity\"]\n",
    );
    let err = refused(&foreign);
    assert!(
        err.contains(
            "discover.candidates[0]: candidate `micro_porosity` cannot extend model kind `analytic`"
        ),
        "{err}"
    );

    // An unknown key, with its line and column.
    let typo = HARDENING.replace("[discover]\n", "[discover]\nreplicate = 50\n");
    let err = refused(&typo);
    let line = typo
        .lines()
        .position(|l| l.starts_with("replicate ="))
        .unwrap()
        + 1;
    assert!(
        err.contains("unknown field `replicate`") && err.contains(&format!("line {line}")),
        "{err}"
    );

    let noise = HARDENING.replace("simulator = 0.0017", "simulator = \"guess\"");
    let err = refused(&noise);
    assert!(err.contains("discover.simulator"), "{err}");

    let scatter = HARDENING.replace("[discover]\n", "[discover]\nscatter = \"shared\"\n");
    let err = refused(&scatter);
    assert!(
        err.contains("discover.scatter = \"shared\": expected \"independent\" or \"common_mode\""),
        "{err}"
    );
    // The common mode is measured with the scatter: a fixed scatter has none.
    let fixed = HARDENING.replace("[discover]\n", "[discover]\nscatter = \"common_mode\"\n");
    let err = refused(&fixed);
    assert!(
        err.contains("discover.scatter = \"common_mode\": given with a fixed discover.simulator"),
        "{err}"
    );

    let budget = HARDENING.replace("[discover]\n", "[discover]\nmax_runs = 100\n");
    let err = refused(&budget);
    assert!(err.contains("discover.max_runs = 100"), "{err}");

    let refit = HARDENING.replace("[discover]\n", "[discover]\nabsorb_evaluations = 5\n");
    let err = refused(&refit);
    assert!(
        err.contains("discover.absorb_evaluations = 5: expected at least 10"),
        "{err}"
    );
}
