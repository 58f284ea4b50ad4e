//! `smectite calibrate` on a plain-sphere campaign (`kind = "spheres"`),
//! tiny: the 200-sphere gas of `config/data`, compacted, then loaded,
//! unloaded and reloaded along z; the target is σ_zz against the step
//! through the whole cycle. One iteration of 4 runs on 2 local workers
//! (a few seconds each in release). Checks that the data file travelled
//! inside the submission, that the target was read as written, that every
//! run posted its path and coordination, and that the posterior was written.

use smectite_store::Store;
use std::process::Command;

/// The gas, from the repository (tests run without `../shared`).
const GAS: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../config/data/gas_N200.data"
);

/// The target: σ_zz (Pa) of this protocol at kn = 1000 N/m, μ = 0.3, read
/// at four steps of the load–unload–reload cycle.
const TARGET_STEPS: [f64; 4] = [2500.0, 4500.0, 5500.0, 7000.0];
const TARGET_PA: [f64; 4] = [28776.0, 149401.0, 92591.0, 203957.0];

fn campaign() -> String {
    format!(
        r#"
name = "spheres-tiny"
seed = 3
lease_seconds = 60.0

[model]
kind = "spheres"
data_file = "{GAS}"
timeout_s = 600

[model.law]
kn = 1000.0
kt = 500.0
gamma_n = 3.72884761730072e6
mu = 0.3
dt = 7.435510932052605e-9

[model.protocol]
sample_every = 100

[[model.protocol.stages]]
name = "compaction"
axes = [{{ strain_per_step = -1e-5 }}, {{ strain_per_step = -1e-5 }}, {{ strain_per_step = -1e-5 }}]
until = [{{ stress_at_least = {{ measure = "mean", pa = 2e4 }} }}]
max_steps = 100000
quasi_static = false

[[model.protocol.stages]]
name = "load"
axes = ["fixed", "fixed", {{ strain_per_step = -1e-5 }}]
until = [{{ stress_at_least = {{ measure = "zz", pa = 2e5 }} }}]
max_steps = 50000
quasi_static = false

[[model.protocol.stages]]
name = "unload"
axes = ["fixed", "fixed", {{ strain_per_step = 1e-5 }}]
until = [{{ stress_at_most = {{ measure = "zz", pa = 5e4 }} }}]
max_steps = 50000
quasi_static = false

[[model.protocol.stages]]
name = "reload"
axes = ["fixed", "fixed", {{ strain_per_step = -1e-5 }}]
until = [{{ stress_at_least = {{ measure = "zz", pa = 3e5 }} }}]
max_steps = 50000
quasi_static = false

[model.observable]
stages = ["load", "unload", "reload"]
x = "step"
y = "sigma_zz_pa"

[[parameters]]
name = "kn"
lo = 500.0
hi = 2000.0
scale = "log"

[target]
x = {TARGET_STEPS:?}
y = {TARGET_PA:?}

[filter]
samples_per_iteration = 4
max_iterations = 1

[local]
workers = 2
"#
    )
}

#[test]
fn calibrate_runs_a_spheres_campaign_on_its_carried_data_file_to_a_posterior() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("spheres.toml");
    std::fs::write(&file, campaign()).unwrap();
    let dir = tmp.path().join("out");
    let out = Command::new(env!("CARGO_BIN_EXE_smectite"))
        .args(["calibrate", file.to_str().unwrap(), "--out"])
        .arg(&dir)
        .output()
        .expect("the binary runs");
    assert!(
        out.status.success(),
        "calibrate failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in ["posterior.csv", "posterior.md", "plots/best_curves.svg"] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let csv = std::fs::read_to_string(dir.join("posterior.csv")).unwrap();
    assert!(
        csv.lines().any(|l| l.starts_with("kn,")),
        "kn row in posterior.csv:\n{csv}"
    );

    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    runtime.block_on(async {
        let store = Store::open(&dir.join("campaign.db")).await.unwrap();
        let campaigns = store.campaigns().await.unwrap();
        let c = &campaigns[0];
        assert_eq!(
            c.spec.target.as_ref().unwrap().x,
            TARGET_STEPS.to_vec(),
            "the target as written"
        );
        assert_eq!(c.spec.target.as_ref().unwrap().y, TARGET_PA.to_vec());
        let smectite_api::ModelSpec::Spheres { data, .. } = &c.spec.model else {
            panic!("not a spheres campaign: {:?}", c.spec.model)
        };
        assert_eq!(
            data,
            &std::fs::read_to_string(GAS).unwrap(),
            "data_file read into data"
        );
        let its = store.iterations(c.id).await.unwrap();
        assert!(
            its.iter().any(|it| it.posterior_json.is_some()),
            "a posterior"
        );
        let samples = store.samples(c.id, 0).await.unwrap();
        assert_eq!(samples.len(), 4);
        for s in &samples {
            let curve = store
                .curve(s.job_id)
                .await
                .unwrap()
                .expect("each run posted a curve");
            // Steps since the first load record, increasing through the cycle.
            assert_eq!(curve.x[0], 0.0);
            assert!(curve.x.windows(2).all(|w| w[1] >= w[0]), "x is the step");
            assert!(curve.x.last().unwrap() > TARGET_STEPS.last().unwrap());
            assert_eq!(curve.series["coordination"].len(), curve.x.len());
            // The cycle's peaks: past 2e5 Pa on loading, back near 5e4 after unloading.
            let peak = curve.y.iter().copied().fold(f64::MIN, f64::max);
            assert!(peak >= 3e5, "reload reached {peak} Pa");
        }
        store.close().await;
    });
}
