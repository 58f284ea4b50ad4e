//! `smectite calibrate` on a campaign file with two `[[targets]]` (the
//! analytic synthetic model: instant runs): one job per target and parameter
//! set, each set's stored misfit the sum of its two jobs' misfits against
//! their own targets, and outputs per target.

use smectite_calib::synthetic::{TRUTH, target_stresses_kpa, void_ratio_ordered};
use smectite_calib::{FilterState, SimCurve, Target, misfit};
use smectite_store::Store;
use std::process::Command;

/// Target `a` at the truth with D_s = 4, `b` with D_s = 1.5; k1 and mu free.
fn campaign_file() -> (String, [Target; 2]) {
    let kpa = target_stresses_kpa();
    let mut b = TRUTH;
    b[4] = 1.5;
    let curves = [
        void_ratio_ordered(&kpa, &TRUTH),
        void_ratio_ordered(&kpa, &b),
    ];
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let text = format!(
        r#"
name = "two-targets"
seed = 5
lease_seconds = 30.0

[model]
kind = "synthetic"

[[parameters]]
name = "k1"
lo = 100.0
hi = 5000.0

[[parameters]]
name = "mu"
lo = 0.0
hi = 1.0

[fixed]
rk_c = {rk_c:?}
rk_t = {rk_t:?}
"D_s@a" = 4.0
"D_s@b" = 1.5

[[targets]]
name = "a"
stress_kpa = [{kpa}]
void_ratio = [{a}]

[[targets]]
name = "b"
stress_kpa = [{kpa}]
void_ratio = [{b}]

[filter]
samples_per_iteration = 10
max_iterations = 2
relative_noise = 0.01

[local]
workers = 1
"#,
        rk_c = TRUTH[1],
        rk_t = TRUTH[2],
        kpa = list(&kpa),
        a = list(&curves[0]),
        b = list(&curves[1]),
    );
    let x: Vec<f64> = kpa.iter().map(|s| s * 1e3).collect();
    let target = |y: &Vec<f64>| Target {
        x: x.clone(),
        y: y.clone(),
        y_err: None,
    };
    (text, [target(&curves[0]), target(&curves[1])])
}

#[test]
fn two_targets_run_one_job_each_per_parameter_set_and_sum_their_misfits() {
    let tmp = tempfile::tempdir().unwrap();
    let (text, targets) = campaign_file();
    let file = tmp.path().join("two.toml");
    std::fs::write(&file, text).unwrap();
    let dir = tmp.path().join("out");
    let out = Command::new(env!("CARGO_BIN_EXE_smectite"))
        .args([
            "calibrate",
            file.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("target a: most probable run") && stdout.contains("target b:"),
        "{stdout}"
    );

    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    let (jobs, state) = runtime.block_on(async {
        let store = Store::open(&dir.join("campaign.db")).await.unwrap();
        let id = store.campaigns().await.unwrap()[0].id;
        let mut jobs = Vec::new();
        for it in store.iterations(id).await.unwrap() {
            for s in store.samples(id, it.iteration).await.unwrap() {
                let c = store
                    .curve(s.job_id)
                    .await
                    .unwrap()
                    .expect("every job done");
                jobs.push((s, SimCurve { x: c.x, y: c.y }));
            }
        }
        let last = store.filter_states(id).await.unwrap().pop().unwrap().2;
        store.close().await;
        let state: FilterState = serde_json::from_str(&last.unwrap()).unwrap();
        (jobs, state)
    });
    assert_eq!(jobs.len(), 2 * 10 * 2, "2 iterations × 10 sets × 2 targets");
    assert_eq!(state.samples.len(), 20, "the filter sees parameter sets");
    for (set, pair) in jobs.chunks(2).enumerate() {
        let [(a, ca), (b, cb)] = pair else {
            unreachable!()
        };
        assert_eq!((a.index % 2, b.index % 2), (0, 1), "target fastest");
        assert_eq!(a.seed, b.seed, "one packing seed per set");
        assert_eq!(a.parameters["k1"], b.parameters["k1"]);
        assert_eq!((a.parameters["D_s"], b.parameters["D_s"]), (4.0, 1.5));
        // The likelihood at a fixed σ is exp(−S/2σ): S summed means the
        // log-likelihoods summed.
        let sum = misfit(&targets[0], ca).unwrap() + misfit(&targets[1], cb).unwrap();
        let got = state.samples[set].misfit.unwrap();
        assert!(
            (got - sum).abs() <= 1e-12 * sum,
            "set {set}: {got} vs {sum}"
        );
        // A set scored on one target alone would miss the other's misfit.
        assert!(misfit(&targets[1], cb).unwrap() > 0.0);
    }

    let md = std::fs::read_to_string(dir.join("posterior.md")).unwrap();
    for name in ["a", "b"] {
        assert!(md.contains(&format!("## Target `{name}`")), "{md}");
        let fig = dir.join("plots").join(name).join("best_curves.svg");
        let svg = std::fs::read_to_string(&fig).unwrap_or_else(|e| panic!("{fig:?}: {e}"));
        assert!(svg.contains("measured"), "{fig:?} shows its data");
    }
}

#[test]
fn a_file_with_both_target_and_targets_is_refused_naming_them() {
    let tmp = tempfile::tempdir().unwrap();
    let (text, _) = campaign_file();
    let both = text.replacen(
        "[[targets]]",
        "[target]\nx = [1.0]\ny = [1.0]\n\n[[targets]]",
        1,
    );
    let file = tmp.path().join("both.toml");
    std::fs::write(&file, both).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_smectite"))
        .args(["calibrate", file.to_str().unwrap(), "--out"])
        .arg(tmp.path().join("out"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("targets") && err.contains("[target]"),
        "{err}"
    );
}
