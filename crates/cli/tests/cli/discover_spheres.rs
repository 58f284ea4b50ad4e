//! `smectite discover` on plain spheres (campaign kind `spheres`), the small version of the
//! plain-sphere hidden-effect suite (`crates/cli/examples/plain_sphere_suite.rs`): the
//! base model's own curve, made by the engine at another seed with 0.3 % noise
//! (`config/discover-suite/base.toml`), gives `none`. The budget is cut to what a test can
//! spend (the filter at 3 × 8, 20 replicates, 10 absorbability evaluations) and the
//! simulator's scatter is given as `smectite discover config/discover-spheres.toml`
//! measured it (0.0233 relative std of e over 6 seeds at the prior's centre), so the
//! verdict rests on the same criterion with fewer runs.

use serde_json::Value;
use std::process::Command;

const BASE: &str = include_str!("../../../../config/discover-suite/base.toml");

/// The suite's file with the test's budget and `candidates`.
fn small(file: &str, candidates: &str) -> String {
    let start = file.find("[filter]").unwrap();
    let end = file.find("[local]").unwrap();
    format!(
        "{}[filter]\nsamples_per_iteration = 8\nmax_iterations = 3\n\n[discover]\n\
         candidates = [{candidates}]\nobservation = 0.003\nsimulator = 0.0233\nreplicates = 20\n\
         absorb_evaluations = 10\nabsorb_seeds = 1\n\n{}",
        &file[..start],
        &file[end..]
    )
}

fn discover(file: &str) -> (Value, String) {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    std::fs::create_dir(&data).unwrap();
    std::fs::copy(
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../config/data/gas_N200.data"
        ),
        data.join("gas_N200.data"),
    )
    .unwrap();
    let suite = dir.path().join("suite");
    std::fs::create_dir(&suite).unwrap();
    let path = suite.join("case.toml");
    std::fs::write(&path, file).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_smectite"))
        .arg("discover")
        .arg(&path)
        .arg("--out")
        .arg(dir.path().join("out"))
        .args(["--jobs", "2"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{err}");
    let report = std::fs::read_to_string(dir.path().join("out/report.json")).unwrap();
    (serde_json::from_str(&report).unwrap(), err)
}

#[test]
fn the_base_models_own_plain_sphere_curve_gives_none_and_reports_the_hertz_absorbability() {
    let (r, err) = discover(&small(BASE, "\"hertz\""));
    assert_eq!(r["verdict"], "none", "{}", r["reason"]);
    assert!(r["effect"].is_null() && r["gap_after"].is_null());
    assert!(
        r["base"]["p_value"].as_f64().unwrap() >= 0.1,
        "{}",
        r["base"]
    );
    // The target is one realisation of the base model (another sample seed, 0.3 % noise),
    // so the re-tuned base's predictive mean misses it by about that realisation's own
    // deviation from the mean curve: the simulator's scatter, 2.3 % of e (0.017). Over
    // campaign seeds 1–5 the gap was 0.0065–0.026 (4 of 5 under the bound; this is seed 1,
    // 0.0072; `crates/calib/README.md`, "Why 512 kernels are the default"): a gap above the
    // scatter would mean the base does not reach its own curve.
    let gap = r["gap_before"].as_f64().unwrap();
    assert!(gap < 0.017, "gap {gap}");
    let hertz = &r["candidates"][0];
    assert_eq!(hertz["name"], "hertz");
    assert!(
        hertz["model"].is_null(),
        "no run is spent on a candidate after `none`"
    );
    assert!(hertz["absorbability"]["delta_chi2"].is_number(), "{hertz}");
    assert!(
        err.contains("discovery on `plain_sphere`: 1 candidate(s)"),
        "{err}"
    );
}
