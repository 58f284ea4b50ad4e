//! `smectite compare` on synthetic run folders whose uniaxial stages lie on
//! known compression lines, and on the real FEBEX data file.

use crate::support;

use smectite_dem::protocol::ProtocolJob;
use smectite_dem::protocol::curve::{Curve, CurveRecord, UNIAXIAL_STAGE};
use smectite_dem::protocol::presets::preset;
use std::path::{Path, PathBuf};
use std::process::Output;

/// The line e = A − B log10(σ/kPa) the measured points lie on.
const A: f64 = 2.0;
const B: f64 = 0.2;
/// Offset of the one measured point off the line (fluid `w`, 2000 kPa).
const OFF: f64 = 0.05;
/// Half the last digit the Markdown tables print (three decimals).
const MD_TOL: f64 = 5e-4;

fn line_e(kpa: f64) -> f64 {
    A - B * kpa.log10()
}

/// A record with what `compare` reads: the stage, e and σ_zz.
fn record(stage: &str, step: u64, e: f64, sigma_zz_pa: f64) -> CurveRecord {
    CurveRecord {
        stage: stage.into(),
        step,
        e,
        sigma_zz_pa,
        ..CurveRecord::default()
    }
}

/// A run folder: deposition and isotropic records (never compared), then a
/// uniaxial stage on the line with every stress divided by `soft`, at the
/// line's 125·2^k kPa (k = 0..6): every stress looked up is a record's own,
/// so the interpolation is exact there, and the records are 0.060 apart in
/// e, so the 0.02 anchor window holds one. With `job`, a job.json at k1.
fn run_folder(root: &Path, name: &str, soft: f64, job: bool) -> PathBuf {
    let dir = root.join(name);
    std::fs::create_dir_all(&dir).unwrap();
    let mut records = vec![
        record("deposition", 0, 5.0, 0.0),
        record("isotropic", 10, line_e(500.0), 3e6),
    ];
    for k in 0..7 {
        let kpa = 125.0 * 2f64.powi(k);
        records.push(record(
            UNIAXIAL_STAGE,
            20 + k as u64,
            line_e(kpa),
            kpa * 1e3 / soft,
        ));
    }
    Curve { records }.write_files(&dir).unwrap();
    if job {
        let p = preset("febex-water").unwrap();
        let job = ProtocolJob {
            parameters: p.model,
            protocol: p.protocol,
            sample: p.sample,
            seed: 1,
        };
        std::fs::write(dir.join("job.json"), serde_json::to_string(&job).unwrap()).unwrap();
    }
    dir
}

/// Fluid `w` on the line except its 2000 kPa point, `s` on it everywhere.
fn data_file(root: &Path) -> PathBuf {
    let path = root.join("data.csv");
    let mut text = String::from("fluid,sigma_v_kpa,e,e_macro,e_micro\n");
    for (fluid, off) in [("w", -OFF), ("s", 0.0)] {
        for kpa in [500.0, 1000.0, 2000.0] {
            let e = line_e(kpa) + if kpa == 2000.0 { off } else { 0.0 };
            text += &format!("{fluid},{kpa},{e},0.3,0.4\n");
        }
    }
    std::fs::write(&path, text).unwrap();
    path
}

fn compare(args: &[String]) -> Output {
    support::smectite()
        .arg("compare")
        .args(args)
        .output()
        .expect("run smectite compare")
}

fn runs_args(runs: &[(&str, &Path)], data: &Path, out: &Path) -> Vec<String> {
    let mut args: Vec<String> = runs
        .iter()
        .flat_map(|(fluid, dir)| ["--run".to_string(), format!("{fluid}={}", dir.display())])
        .collect();
    args.extend([
        "--data".into(),
        data.display().to_string(),
        "--out".into(),
        out.display().to_string(),
    ]);
    args
}

/// The numeric rows of every Markdown table, in order: σ_v, then the cells
/// (`None` for –).
fn table_rows(md: &str) -> Vec<Vec<Option<f64>>> {
    md.lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| σ_v"))
        .map(|l| {
            l.trim_matches('|')
                .split('|')
                .map(|c| c.trim().parse().ok())
                .collect()
        })
        .collect()
}

fn close(actual: Option<f64>, expected: f64, tol: f64) -> bool {
    actual.is_some_and(|a| (a - expected).abs() <= tol)
}

#[test]
fn errors_as_simulated_and_rescaled_are_written_and_plotted() {
    let tmp = tempfile::tempdir().unwrap();
    let soft = run_folder(tmp.path(), "soft", 2.0, true);
    let exact = run_folder(tmp.path(), "exact", 1.0, false);
    let data = data_file(tmp.path());
    let out = tmp.path().join("out");
    let output = compare(&runs_args(&[("w", &soft), ("s", &exact)], &data, &out));
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let md = std::fs::read_to_string(out.join("comparison.md")).unwrap();
    assert!(stdout.contains(&md), "the tables are printed");
    assert!(md.contains("factor σ_ref/σ_res = 2.0000"), "{md}");
    assert!(md.contains("factor σ_ref/σ_res = 1.0000"), "{md}");
    let rows = table_rows(&md);
    assert_eq!(rows.len(), 6, "{md}");
    // Run `w` is softer by 2: as simulated, e at σ_v is the line's at 2σ_v,
    // an error of −B log10 2 (−OFF less at the point below the line);
    // rescaled by 2 it is the line, an error of +OFF at that point.
    let shift = -B * 2f64.log10();
    for (row, kpa) in rows[..3].iter().zip([500.0, 1000.0, 2000.0]) {
        let off = if kpa == 2000.0 { OFF } else { 0.0 };
        assert_eq!(row[0], Some(kpa), "{md}");
        assert!(close(row[2], line_e(2.0 * kpa), MD_TOL), "{row:?}");
        assert!(close(row[3], shift + off, MD_TOL), "{row:?}");
        assert!(close(row[4], line_e(kpa), MD_TOL), "{row:?}");
        assert!(close(row[5], off, MD_TOL), "{row:?}");
    }
    // Run `s` lies on the line: every error is zero either way.
    for row in &rows[3..] {
        assert!(
            close(row[3], 0.0, MD_TOL) && close(row[5], 0.0, MD_TOL),
            "{row:?}"
        );
    }
    // The CSV: one row per run and point, full precision; the implied k1 of
    // the run with a job file is its k1 times the factor.
    let csv = std::fs::read_to_string(out.join("comparison.csv")).unwrap();
    let lines: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(lines.len(), 6, "{csv}");
    let k1 = preset("febex-water").unwrap().model.k1();
    let w_2000 = &lines[2];
    assert_eq!(w_2000[0], "w");
    let number = |s: &str| s.parse::<f64>().unwrap();
    // 1e-12: exact interpolation at a record's stress, values O(1).
    assert!((number(w_2000[7]) - OFF).abs() < 1e-12, "{csv}");
    assert_eq!(number(w_2000[9]), 2.0);
    assert_eq!(number(w_2000[10]), k1);
    assert_eq!(number(w_2000[11]), 2.0 * k1);
    assert_eq!((lines[3][10], lines[3][11]), ("", ""), "no job.json, no k1");
    // The figure: per run the rescaled and the as-simulated stage, each one
    // polyline of all seven uniaxial records (axes and legend lines have two points).
    let svg = std::fs::read_to_string(out.join("uniaxial_vs_data.svg")).unwrap();
    let curves = svg
        .split("<polyline")
        .skip(1)
        .filter(|p| {
            let points = p
                .split("points=\"")
                .nth(1)
                .unwrap()
                .split('"')
                .next()
                .unwrap();
            points.split_whitespace().count() == 7
        })
        .count();
    assert_eq!(curves, 4, "two runs, two curves each");
    assert!(
        svg.matches("<circle").count() >= 6,
        "the six measured points"
    );
}

#[test]
fn a_common_factor_rescales_every_run_with_the_named_runs_factor() {
    let tmp = tempfile::tempdir().unwrap();
    let soft = run_folder(tmp.path(), "soft", 2.0, true);
    let exact = run_folder(tmp.path(), "exact", 1.0, false);
    let data = data_file(tmp.path());
    let out = tmp.path().join("out");
    let mut args = runs_args(&[("w", &soft), ("s", &exact)], &data, &out);
    args.extend(["--factor-from".into(), "w".into()]);
    let output = compare(&args);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let md = std::fs::read_to_string(out.join("comparison.md")).unwrap();
    let rows = table_rows(&md);
    // `w`'s own factor is the common one: the last two columns repeat its
    // rescaled ones. `s` lies on the line as simulated; doubled stresses put
    // e at σ_v on the line at σ_v/2, an error of +B log10 2.
    for row in &rows[..3] {
        assert!(close(row[6], row[4].unwrap(), 1e-12), "{row:?}");
        assert!(close(row[7], row[5].unwrap(), 1e-12), "{row:?}");
    }
    for (row, kpa) in rows[3..].iter().zip([500.0, 1000.0, 2000.0]) {
        assert!(close(row[6], line_e(kpa / 2.0), MD_TOL), "{row:?}");
        assert!(close(row[7], B * 2f64.log10(), MD_TOL), "{row:?}");
    }
    let csv = std::fs::read_to_string(out.join("comparison.csv")).unwrap();
    let s_500: Vec<&str> = csv.lines().nth(4).unwrap().split(',').collect();
    assert_eq!(s_500[0], "s");
    assert_eq!(s_500[12].parse::<f64>().unwrap(), 2.0, "{csv}");
    assert!((s_500[14].parse::<f64>().unwrap() - B * 2f64.log10()).abs() < 1e-12);
    // A fluid without a run is refused by name.
    let mut args = runs_args(&[("w", &soft)], &data, &tmp.path().join("out2"));
    args.extend(["--factor-from".into(), "s".into()]);
    let refused = compare(&args);
    assert!(!refused.status.success());
    assert!(
        String::from_utf8_lossy(&refused.stderr)
            .contains("--factor-from s: no --run of that fluid")
    );
}

#[test]
fn unknown_fluids_and_folders_without_a_curve_are_refused_by_name() {
    let tmp = tempfile::tempdir().unwrap();
    let run = run_folder(tmp.path(), "run", 1.0, false);
    let data = data_file(tmp.path());
    let out = tmp.path().join("out");
    let stderr = |o: &Output| String::from_utf8_lossy(&o.stderr).into_owned();

    let unknown = compare(&runs_args(&[("water", &run)], &data, &out));
    assert!(!unknown.status.success());
    assert!(
        stderr(&unknown).contains("fluid `water` is not in the data file; its fluids are w, s"),
        "{}",
        stderr(&unknown)
    );

    let empty = tmp.path().join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let missing = compare(&runs_args(&[("w", &empty)], &data, &out));
    assert!(!missing.status.success());
    let expected = format!("{} not found", empty.join("curve.csv").display());
    assert!(stderr(&missing).contains(&expected), "{}", stderr(&missing));

    let isotropic = tmp.path().join("isotropic");
    std::fs::create_dir_all(&isotropic).unwrap();
    Curve {
        records: vec![record("isotropic", 0, 1.0, 1e5)],
    }
    .write_files(&isotropic)
    .unwrap();
    let no_stage = compare(&runs_args(&[("w", &isotropic)], &data, &out));
    assert!(!no_stage.status.success());
    let message = stderr(&no_stage);
    assert!(
        message.contains(&isotropic.display().to_string())
            && message.contains("no `uniaxial` stage"),
        "{message}"
    );
    assert!(!out.exists(), "nothing is written when an input is refused");
}

#[test]
fn the_febex_file_gives_both_fluids_three_points() {
    let febex = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/data/oedometer_febex.csv");
    let tmp = tempfile::tempdir().unwrap();
    let run = run_folder(tmp.path(), "run", 1.0, false);
    let out = tmp.path().join("out");
    let output = compare(&runs_args(
        &[("distilled_water", &run), ("nacl_5.5M", &run)],
        &febex,
        &out,
    ));
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let csv = std::fs::read_to_string(out.join("comparison.csv")).unwrap();
    let points: Vec<(String, f64, f64)> = csv
        .lines()
        .skip(1)
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            (
                c[0].to_string(),
                c[2].parse().unwrap(),
                c[3].parse().unwrap(),
            )
        })
        .collect();
    // Thesis table 4.1, the file's rows.
    let expected = [
        ("distilled_water", 500.0, 0.96),
        ("distilled_water", 1000.0, 0.93),
        ("distilled_water", 2000.0, 0.85),
        ("nacl_5.5M", 500.0, 0.72),
        ("nacl_5.5M", 1000.0, 0.68),
        ("nacl_5.5M", 2000.0, 0.60),
    ];
    let expected: Vec<(String, f64, f64)> = expected
        .iter()
        .map(|(f, s, e)| (f.to_string(), *s, *e))
        .collect();
    assert_eq!(points, expected);
}
