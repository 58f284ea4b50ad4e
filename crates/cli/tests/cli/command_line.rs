//! What the command line says about bad input, before any work starts:
//! flags and parameters named as typed, an earlier run's folder refused,
//! and no empty `[env: VAR=]` in the help.

use crate::support;

use std::process::Output;
use support::smectite;

fn run(args: &[&str]) -> Output {
    smectite()
        .args(args)
        .env_remove("SMECTITE_COORDINATOR")
        .output()
        .expect("the binary runs")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn threads_zero_is_refused_naming_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let out = run(&[
        "simulate",
        "--threads",
        "0",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(
        err.contains("--threads") && err.contains("expected at least 1"),
        "{err}"
    );
}

#[test]
fn a_negative_stiffness_override_names_the_parameter_typed() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("run");
    let out = run(&[
        "simulate",
        "--set",
        "k1=-5",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let err = stderr(&out);
    // The override as typed, not a derived stiffness (k1 = −5 makes kt = rk_t·k1 < 0 too).
    assert!(
        err.contains("--set") && err.contains("k1") && err.contains("-5"),
        "{err}"
    );
    assert!(!err.contains("-125") && !err.contains("stiffness"), "{err}");
    assert!(!out_dir.exists(), "refused before any output: {err}");
}

#[test]
fn simulate_refuses_a_folder_holding_an_earlier_run() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("curve.csv"), "step\n").unwrap();
    let out = run(&[
        "simulate",
        "--preset",
        "febex-water",
        "--clusters",
        "2",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(err.contains("earlier run (curve.csv)"), "{err}");
    assert!(
        !dir.path().join("job.json").exists(),
        "nothing written into the refused folder"
    );
}

#[test]
fn help_names_environment_variables_without_an_empty_value() {
    for command in [
        &["campaign", "list", "--help"][..],
        &["worker", "--help"],
        &["slurm", "submit", "--help"],
    ] {
        let out = run(command);
        assert!(out.status.success(), "{}", stderr(&out));
        let help = String::from_utf8_lossy(&out.stdout);
        assert!(help.contains("[env: SMECTITE_COORDINATOR]"), "{help}");
        assert!(!help.contains("=]"), "{help}");
    }
    let out = run(&["serve", "--help"]);
    let help = String::from_utf8_lossy(&out.stdout);
    assert!(help.contains("[env: SMECTITE_TLS_CERT]"), "{help}");
    assert!(!help.contains("=]"), "{help}");
}
