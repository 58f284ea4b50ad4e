//! `smectite simulate --params` on the shipped plain-sphere example
//! `config/spheres-load-unload.toml` (the peers' 1000 dense spheres, about
//! 33 000 steps, seconds in release): each stage stops at its stress
//! threshold, and the box follows the imposed strain.

use crate::support;

use std::path::Path;
use support::smectite;

/// The example's stages: name, strain of z per step, the σ_zz threshold
/// and whether it is reached from below (loading) or above (unloading).
const STAGES: [(&str, f64, f64, bool); 3] = [
    ("load", -1e-5, 3e6, true),
    ("unload", 1e-5, 1e6, false),
    ("reload", -1e-5, 4e6, true),
];

struct Record {
    stage: String,
    step: u64,
    e: f64,
    sigma_zz: f64,
}

fn read_curve(path: &Path) -> Vec<Record> {
    let text = std::fs::read_to_string(path).expect("curve.csv written");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("column {name} in {header:?}"))
    };
    let (stage, step, e, szz) = (col("stage"), col("step"), col("e"), col("sigma_zz_pa"));
    lines
        .map(|line| {
            let f: Vec<&str> = line.split(',').collect();
            Record {
                stage: f[stage].to_string(),
                step: f[step].parse().unwrap(),
                e: f[e].parse().unwrap(),
                sigma_zz: f[szz].parse().unwrap(),
            }
        })
        .collect()
}

#[test]
fn the_load_unload_reload_example_stops_each_stage_at_its_threshold_and_follows_the_imposed_strain()
{
    let config = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../config/spheres-load-unload.toml"
    );
    let dir = tempfile::tempdir().unwrap();
    let out = smectite()
        .args(["simulate", "--params", config, "--threads", "1", "--out"])
        .arg(dir.path())
        .output()
        .expect("the binary runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let curve = read_curve(&dir.path().join("curve.csv"));

    // Steps count over the whole run, so a load–unload–reload path is a
    // curve whose x (the step) increases.
    assert!(curve.windows(2).all(|w| w[1].step > w[0].step));

    let mut previous_end: Option<&Record> = None;
    for (name, strain_per_step, threshold, loading) in STAGES {
        let records: Vec<&Record> = curve.iter().filter(|r| r.stage == name).collect();
        assert!(
            records.len() >= 2,
            "stage {name}: {} records",
            records.len()
        );
        let (last, before) = (records[records.len() - 1], records[records.len() - 2]);
        // The threshold is tested at each record (sample_every = 100), so the
        // stage ends on the first record past it.
        if loading {
            assert!(
                last.sigma_zz >= threshold && before.sigma_zz < threshold,
                "{name}"
            );
        } else {
            assert!(
                last.sigma_zz <= threshold && before.sigma_zz > threshold,
                "{name}"
            );
        }
        // x and y fixed: the volume, hence 1 + e, goes as the z length,
        // (1 + ε)^n after n steps. The reference is the previous stage's end
        // (or the stage's first record); 1e-9 relative allows the rounding
        // of some 10^4 multiplications and of the printed e.
        let reference = previous_end.unwrap_or(records[0]);
        for r in &records {
            let n = (r.step - reference.step) as f64;
            let expected = (1.0 + reference.e) * (1.0 + strain_per_step).powf(n);
            let rel = ((1.0 + r.e) - expected).abs() / expected;
            assert!(rel < 1e-9, "{name} step {}: 1+e off by {rel:e}", r.step);
        }
        previous_end = Some(last);
    }
}
