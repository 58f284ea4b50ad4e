//! The ten chemical-loading tests of thesis ch. 5
//! (`shared/data/thesis/chemical_loading.csv`) run at a chosen size, each
//! analysed like tables 5.1–5.5 and printed next to the thesis's row.
//!
//! `cargo run --release -p smectite-dem --example chemical_loading -- --clusters 16 --particles 20 --rate-scale 10 --threads 2 --out target/chemical_loading`
//!
//! `--rate-scale` multiplies every loading rate of the presets (strain per
//! step, servo rate and the δ0 rate α, thesis 1e-6 each) and divides the step
//! limits; the default 10 trades quasi-static accuracy for a tenfold shorter
//! run. Stresses are compared in the thesis's rescaled kPa (§4.3): every
//! stress of a run is multiplied by 500 kPa over its mean σ_zz near e0
//! (0.96 DW, 0.72 NaCl) on the uniaxial stages, the point the presets' named
//! stresses are relative to. λ and κ do not change under that scaling;
//! N and the stresses do. Writes OUT/comparison.md, OUT/comparison.csv and
//! OUT/<test>/curve.csv.

use clap::Parser;
use smectite_dem::analysis::{analyse, table};
use smectite_dem::protocol::curve::{Curve, UNIAXIAL_STAGE};
use smectite_dem::protocol::presets::lookup;
use smectite_dem::protocol::spec::{Protocol, StopCondition, StressMeasure};
use smectite_dem::protocol::{Flow, ProtocolJob, RunOptions, run};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

/// The reference stress of the thesis's stiffness rescaling [Pa].
const REFERENCE_STRESS_PA: f64 = 500e3;

#[derive(Parser)]
struct Args {
    /// Clusters in the sample (thesis: 300).
    #[arg(long, default_value_t = 16)]
    clusters: usize,
    /// Spheres per cluster (thesis: 50).
    #[arg(long, default_value_t = 20)]
    particles: usize,
    /// Distinct cluster templates.
    #[arg(long, default_value_t = 3)]
    templates: usize,
    /// Factor on every loading rate (1 = the thesis's).
    #[arg(long, default_value_t = 10.0)]
    rate_scale: f64,
    /// Engine threads.
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// The `reloading` stage ends at this multiple of the σ_zz it starts
    /// from. The presets' 3 (past the thesis's largest σC'/σ0') is crossed
    /// elastically within a record or two by our present model, far softer
    /// than the thesis's, leaving no virgin line to fit; 0 keeps the preset's.
    #[arg(long, default_value_t = 30.0)]
    reloading_factor: f64,
    /// Sample seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Model parameter overrides NAME=VALUE (e.g. `rk_c=1`), repeatable.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
    /// Only these tests (comma-separated names), default all ten.
    #[arg(long, value_delimiter = ',')]
    tests: Vec<String>,
    /// The thesis's table.
    #[arg(long, default_value = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data/thesis/chemical_loading.csv"))]
    data: PathBuf,
    /// Output folder.
    #[arg(long, default_value = "target/chemical_loading")]
    out: PathBuf,
}

/// A test's name and the thesis's values, quantity → value.
type ThesisRow = (String, BTreeMap<String, f64>);

/// The thesis's row of each test (empty cells left out).
fn thesis_rows(path: &PathBuf) -> Result<Vec<ThesisRow>, Box<dyn std::error::Error>> {
    let mut reader = csv::Reader::from_path(path)?;
    let headers = reader.headers()?.clone();
    let mut rows = Vec::new();
    for record in reader.records() {
        let record = record?;
        let values = headers
            .iter()
            .zip(record.iter())
            .skip(1)
            .filter_map(|(h, v)| Some((h.to_string(), v.parse::<f64>().ok()?)))
            .collect();
        rows.push((record[0].to_string(), values));
    }
    Ok(rows)
}

/// The stop void ratio e0 of the protocol's first uniaxial stage.
fn first_uniaxial_e0(protocol: &Protocol) -> Option<f64> {
    protocol
        .stages
        .iter()
        .find(|s| s.name == UNIAXIAL_STAGE)?
        .until
        .iter()
        .find_map(|c| match c {
            StopCondition::VoidRatioAtMost(e) => Some(*e),
            _ => None,
        })
}

/// Half-width of the void-ratio window over which σ_zz at e0 is averaged
/// (as the worker's anchored stiffness mode does): one record of a small
/// sample scatters.
const E0_WINDOW: f64 = 0.02;

/// The run's stresses in thesis kPa: scaled so that the mean σ_zz of the
/// uniaxial records within ±[`E0_WINDOW`] of e0 is 500 kPa. Returns the factor too.
fn rescaled(mut curve: Curve, e0: f64) -> Result<(Curve, f64), String> {
    let sigma = curve
        .mean_sigma_zz_near_void_ratio(UNIAXIAL_STAGE, e0, E0_WINDOW)
        .filter(|s| *s > 0.0)
        .ok_or(format!(
            "no positive σ_zz on the uniaxial stages near e0 = {e0}"
        ))?;
    let c = REFERENCE_STRESS_PA / sigma;
    for r in &mut curve.records {
        r.sigma_xx_pa *= c;
        r.sigma_yy_pa *= c;
        r.sigma_zz_pa *= c;
        r.sigma_mean_pa *= c;
    }
    Ok((curve, c))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let thesis = thesis_rows(&args.data)?;
    let selected: Vec<&ThesisRow> = thesis
        .iter()
        .filter(|(name, _)| args.tests.is_empty() || args.tests.contains(name))
        .collect();
    std::fs::create_dir_all(&args.out)?;
    let mut md = format!(
        "# Chemical loading: our runs against thesis tables 5.1–5.5\n\n{} clusters × {} spheres, \
         {} templates, rate scale {}, reloading to {} × σ0' (0: the preset's), seed {}, {} thread(s). \
         Stresses in the thesis's rescaled kPa (σ_zz = 500 kPa at e0).\n\n",
        args.clusters,
        args.particles,
        args.templates,
        args.rate_scale,
        args.reloading_factor,
        args.seed,
        args.threads
    );
    let mut csv = String::from("test,quantity,ours,thesis\n");
    let mut summary = Vec::new();
    for (name, reference) in selected {
        let p = lookup(name)?;
        let e0 = first_uniaxial_e0(&p.protocol)
            .ok_or("the preset's first uniaxial stage has no stop void ratio")?;
        let mut sample = p.sample;
        sample.clusters = args.clusters;
        sample.particles_per_cluster = args.particles;
        sample.templates = args.templates;
        // Records keep the preset's strain spacing at a faster rate, so each
        // branch has enough of them to fit.
        let mut protocol = p.protocol.with_strain_rate_scaled(args.rate_scale);
        if args.reloading_factor > 0.0 {
            for stage in protocol.stages.iter_mut().filter(|s| s.name == "reloading") {
                stage.until = vec![StopCondition::StressFactorAtLeast {
                    measure: StressMeasure::Zz,
                    factor: args.reloading_factor,
                }];
            }
        }
        let mut parameters = p.model;
        for item in &args.set {
            parameters.apply_override(item)?;
        }
        let job = ProtocolJob {
            parameters,
            protocol,
            sample,
            seed: args.seed,
        };
        let started = Instant::now();
        let mut last_stage = usize::MAX;
        let out = run(
            &job,
            &RunOptions {
                threads: args.threads,
                output_dir: None,
            },
            &mut |p| {
                if p.stage_index != last_stage {
                    last_stage = p.stage_index;
                    eprintln!(
                        "{name}: stage {}/{} {} at step {} ({:.0} s)",
                        p.stage_index + 1,
                        p.stage_count,
                        p.record.stage,
                        p.record.step,
                        started.elapsed().as_secs_f64()
                    );
                }
                Flow::Continue
            },
        )?;
        let dir = args.out.join(name);
        std::fs::create_dir_all(&dir)?;
        out.curve.write_files(&dir)?;
        let (curve, c) = rescaled(out.curve, e0)?;
        let analysis = analyse(&curve)?;
        let rows = table::rows(&analysis);
        let thesis_of = |key: &str| match key {
            "sigmaC_over_sigma0" => reference
                .get("sigmaC_kpa")
                .zip(reference.get("sigma0_kpa"))
                .map(|(c, s)| c / s),
            k => reference.get(k).copied(),
        };
        let lines: Vec<(String, Vec<Option<f64>>)> = rows
            .iter()
            .map(|r| (r.label.clone(), vec![r.value, thesis_of(&r.key)]))
            .collect();
        let wall = started.elapsed().as_secs_f64();
        md += &format!(
            "## {name}\n\n{} particles, {:.0} s wall, stress factor to thesis kPa {c:.3}; {} warning(s).\n\n{}\n",
            out.diagnostics.particles,
            wall,
            out.diagnostics.warnings.len(),
            table::markdown(&["quantity", "ours", "thesis"], &lines)
        );
        for r in &rows {
            let cell = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
            csv += &format!(
                "{name},{},{},{}\n",
                r.key,
                cell(r.value),
                cell(thesis_of(&r.key))
            );
        }
        let get = |key: &str| rows.iter().find(|r| r.key == key).and_then(|r| r.value);
        let keys = [
            "delta_e",
            "delta_e_micro",
            "delta_e_macro",
            "sigmaC_over_sigma0",
            "lambda",
            "kappa",
        ];
        let mut values = Vec::new();
        for k in keys {
            values.push(get(k));
            values.push(thesis_of(k));
        }
        println!(
            "{name}: {}",
            keys.iter()
                .zip(values.chunks(2))
                .map(|(k, v)| format!("{k} {} (thesis {})", fmt(v[0]), fmt(v[1])))
                .collect::<Vec<_>>()
                .join(", ")
        );
        summary.push((name.clone(), values));
        std::fs::write(args.out.join("comparison.md"), &md)?;
        std::fs::write(args.out.join("comparison.csv"), &csv)?;
    }
    let headers = [
        "test",
        "Δe",
        "thesis",
        "Δe_m",
        "thesis",
        "Δe_M",
        "thesis",
        "σC'/σ0'",
        "thesis",
        "λ",
        "thesis",
        "κ",
        "thesis",
    ];
    md += &format!(
        "## Summary (ours, thesis)\n\n{}",
        table::markdown(&headers, &summary)
    );
    std::fs::write(args.out.join("comparison.md"), &md)?;
    println!("wrote {}", args.out.join("comparison.md").display());
    Ok(())
}

fn fmt(v: Option<f64>) -> String {
    v.map_or("–".into(), |v| format!("{v:.3}"))
}
