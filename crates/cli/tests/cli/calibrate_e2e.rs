//! The whole `smectite calibrate` path on a tiny DEM sample for 2
//! iterations: embedded coordinator, local workers, the filter, the report;
//! then every output is checked against the database, `smectite report`
//! regenerates it identically, and a second `calibrate` on the same folder
//! resumes instead of starting over.

use smectite_calib::PosteriorSummary;
use smectite_store::Store;
use std::path::Path;
use std::process::Command;

/// 8 clusters of 6 spheres at ten times the thesis rate: about a second a
/// run, 8 runs per iteration on 2 local workers.
const CAMPAIGN: &str = r#"
name = "tiny"
seed = 11
lease_seconds = 30.0

[model]
kind = "dem_oedometer"
preset = "febex-water"
clusters = 8
particles_per_cluster = 6
templates = 2
strain_rate_scale = 10.0

[model.stiffness]
mode = "anchored"
reference_k1 = 327.0
void_ratio = 0.96
stress_pa = 500e3

[[parameters]]
name = "rk_t"
lo = 0.1
hi = 1.0

[[parameters]]
name = "mu"
lo = 0.02
hi = 0.5

[target]
stress_kpa = [500.0, 1000.0, 2000.0]
void_ratio = [0.96, 0.93, 0.85]

[filter]
samples_per_iteration = 8
max_iterations = 2

[local]
workers = 2
"#;

fn smectite(args: &[&str]) -> std::process::Output {
    let out = Command::new(env!("CARGO_BIN_EXE_smectite"))
        .args(args)
        .output()
        .expect("the binary runs");
    assert!(
        out.status.success(),
        "smectite {args:?} failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

struct Stored {
    status: String,
    iterations: usize,
    jobs: usize,
    posterior: PosteriorSummary,
    best_job: i64,
}

fn stored(dir: &Path) -> Stored {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    runtime.block_on(async {
        let store = Store::open(&dir.join("campaign.db")).await.unwrap();
        let campaigns = store.campaigns().await.unwrap();
        assert_eq!(campaigns.len(), 1, "one campaign in the database");
        let c = &campaigns[0];
        let its = store.iterations(c.id).await.unwrap();
        let mut samples = Vec::new();
        for it in &its {
            samples.extend(store.samples(c.id, it.iteration).await.unwrap());
        }
        let json = its
            .iter()
            .rev()
            .find_map(|it| it.posterior_json.clone())
            .expect("a posterior");
        let posterior: PosteriorSummary = serde_json::from_str(&json).unwrap();
        let best_job = samples[posterior.most_probable_index].job_id;
        store.close().await;
        Stored {
            status: c.status.as_str().into(),
            iterations: its.len(),
            jobs: samples.len(),
            posterior,
            best_job,
        }
    })
}

#[test]
fn calibrate_writes_outputs_consistent_with_its_database_and_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("tiny.toml");
    std::fs::write(&file, CAMPAIGN).unwrap();
    let dir = tmp.path().join("out");
    let (file_s, dir_s) = (file.to_str().unwrap(), dir.to_str().unwrap());
    let first = smectite(&["calibrate", file_s, "--out", dir_s]);

    // The dashboard's address is printed, its token left owner-only beside the database.
    let stderr = String::from_utf8_lossy(&first.stderr);
    assert!(stderr.contains("dashboard: http://127.0.0.1:"), "{stderr}");
    let token = dir.join("user-token");
    assert!(stderr.contains(&token.display().to_string()), "{stderr}");
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(&token).unwrap().permissions().mode();
        assert_eq!(
            mode & 0o777,
            0o600,
            "user-token is readable by its owner only"
        );
        let text = std::fs::read_to_string(&token).unwrap();
        assert_eq!(text.len(), 32, "128 random bits in hex");
        assert!(!stderr.contains(&text), "the token itself is never printed");
    }

    let db = stored(&dir);
    assert!(
        db.status == "finished" || db.status == "converged",
        "status {}",
        db.status
    );
    assert!(
        db.iterations <= 2 && db.iterations >= 1,
        "{} iterations",
        db.iterations
    );
    for f in [
        "posterior.csv",
        "posterior.md",
        "plots/best_curves.svg",
        "plots/void_ratios_best_run.svg",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    for n in 0..db.iterations {
        let f = dir.join(format!("plots/samples_iteration_{n}.svg"));
        assert!(
            std::fs::read_to_string(&f).unwrap().contains("<svg"),
            "{} is not an SVG",
            f.display()
        );
    }

    // posterior.csv prints the stored posterior's numbers in full precision,
    // so they must read back bit for bit; k1 is the derived row.
    let csv = std::fs::read_to_string(dir.join("posterior.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    let p = &db.posterior;
    assert_eq!(
        rows.len(),
        p.names.len() + 1,
        "free parameters plus derived k1:\n{csv}"
    );
    for (j, name) in p.names.iter().enumerate() {
        let row = rows
            .iter()
            .find(|r| r[0] == name)
            .unwrap_or_else(|| panic!("{name} not in posterior.csv"));
        let num = |k: usize| row[k].parse::<f64>().unwrap();
        assert_eq!((num(1), num(2)), (p.mean[j], p.std[j]), "{name}");
        assert_eq!((num(3), num(4)), p.credible_intervals[j], "{name}");
        assert_eq!(num(5), p.most_probable[j], "{name}");
    }
    let k1 = rows.iter().find(|r| r[0] == "k1").expect("derived k1 row");
    assert_eq!(k1[6], "true");
    let (lo, mean, hi) = (
        k1[3].parse::<f64>().unwrap(),
        k1[1].parse::<f64>().unwrap(),
        k1[4].parse::<f64>().unwrap(),
    );
    assert!(
        lo <= hi && mean > 0.0,
        "k1 interval [{lo}, {hi}], mean {mean}"
    );
    let md = std::fs::read_to_string(dir.join("posterior.md")).unwrap();
    assert!(
        md.contains(&format!("job {}", db.best_job)),
        "posterior.md names the most probable job"
    );

    // `report` rebuilds the same files from the database alone.
    std::fs::remove_file(dir.join("posterior.csv")).unwrap();
    std::fs::remove_dir_all(dir.join("plots")).unwrap();
    smectite(&["report", dir_s]);
    assert_eq!(
        std::fs::read_to_string(dir.join("posterior.csv")).unwrap(),
        csv
    );
    assert!(dir.join("plots/best_curves.svg").is_file());

    // A second run on the finished folder resumes: no new jobs.
    let again = smectite(&["calibrate", file_s, "--out", dir_s]);
    assert!(String::from_utf8_lossy(&again.stderr).contains("resuming"));
    assert_eq!(stored(&dir).jobs, db.jobs);
}

/// A one-parameter `command` model: e = 1 - k ln(σ / 100 kPa) at three
/// stresses, so the campaign's best k is known (0.05).
const LINE_MODEL: &str = r#"#!/bin/sh
awk -v k="$1" 'BEGIN { print "sigma_zz_pa,e"; for (i = 1; i <= 3; i++) { s = 1e5 * 2 ^ i; print s "," 1 - k * log(s / 1e5) } }' > "$2"
"#;

#[test]
fn calibrate_runs_the_campaign_files_own_command_without_extra_flags() {
    use std::os::unix::fs::PermissionsExt;
    let tmp = tempfile::tempdir().unwrap();
    let program = tmp.path().join("line-model.sh");
    std::fs::write(&program, LINE_MODEL).unwrap();
    std::fs::set_permissions(&program, std::fs::Permissions::from_mode(0o755)).unwrap();
    // The target is the model at k = 0.05: e = 1 - 0.05 ln 2^i.
    let campaign = format!(
        r#"
name = "line"
seed = 5
lease_seconds = 30.0

[model]
kind = "command"
program = "{}"
args = ["{{k}}", "{{out}}"]
x_column = "sigma_zz_pa"
y_column = "e"

[[parameters]]
name = "k"
lo = 0.0
hi = 0.2

[target]
stress_kpa = [200.0, 400.0, 800.0]
void_ratio = [0.9653426, 0.9306853, 0.8960279]

[filter]
samples_per_iteration = 6
max_iterations = 1

[local]
workers = 2
"#,
        program.display()
    );
    let file = tmp.path().join("line.toml");
    std::fs::write(&file, campaign).unwrap();
    let dir = tmp.path().join("out");
    smectite(&[
        "calibrate",
        file.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]);
    let db = stored(&dir);
    assert!(
        db.status == "finished" || db.status == "converged",
        "status {}: the embedded workers ran the file's program",
        db.status
    );
    assert_eq!(db.jobs, 6, "every job of the one iteration ran");
    assert!(dir.join("posterior.csv").is_file());
}
