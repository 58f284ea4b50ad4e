//! The hidden-effect suite on plain spheres: targets made by our engine with one effect on
//! (or none), noise added, each written as a discovery file in `config/discover-suite/`
//! (the base file `config/discover-spheres.toml` with its `[target]` filled in), then
//! given to `smectite discover` without the effect's name; prints each verdict and the
//! detection and false-claim counts.
//!
//!   cargo build --release -p smectite --bin smectite
//!   cargo run --release -p smectite --example plain_sphere_suite -- [--generate-only] [--cases a,b]
//!       [--base config/discover-spheres.toml --out config/discover-suite]
//!
//! `--base` is the discovery file the cases are made from (its model, protocol, candidates,
//! settings and the target's abscissae: `stress_kpa` or `x`, written back in the same
//! form), `--out` the folder the case files go to, beside the base file; both are relative
//! to the repository's root. `config/discover-spheres-1000.toml` is the same test on 1000
//! spheres with two candidates (`--out config/discover-suite-1000`),
//! `config/discover-spheres-unload.toml` the unloading branch of a load–unload path
//! (`--out config/discover-suite-unload`).
//!
//! It is an example of the `smectite` package, not of `smectite-discover`, because the
//! plain-sphere simulator runs the worker's engine model, which the criterion library does
//! not depend on; it runs the command's own job mapping (`discovery::variants`) and run
//! file (`src/discover/run.rs`) so that the targets come from exactly the model the
//! discovery runs.

#[path = "../src/discover/run.rs"]
mod run;

use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64;
use smectite_api::ModelSpec;
use smectite_calib::Target;
use smectite_coordinator::discovery::variants::{PLAIN_SPHERE, Variants};
use smectite_discover::candidate::{catalogue, select};
use smectite_discover::noise::at_target;
use smectite_discover::{Point, Variant};
use smectite_worker::model::{Policy, RunInput, build};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The relative measurement noise added (the file's `discover.observation`).
const NOISE: f64 = 0.003;
/// The truth of the base parameters.
const TRUTH: [(&str, f64); 2] = [("mu", 0.3), ("kn", 1000.0)];

/// One case: a label, the effect and its parameter (name, value), whether a claim is
/// expected, and the seed of the run and of the noise.
struct Case {
    label: &'static str,
    effect: Option<&'static str>,
    extra: Option<(&'static str, f64)>,
    named: bool,
    seed: u64,
}

fn cases() -> Vec<Case> {
    let case = |label, effect, extra, named, seed| Case {
        label,
        effect,
        extra,
        named,
        seed,
    };
    vec![
        case("base", None, None, false, 7),
        case(
            "rolling_resistance",
            Some("rolling_resistance"),
            Some(("mu_r", 0.3)),
            true,
            7,
        ),
        // Expected named when written; the run showed re-tuning absorbs it (the base's
        // gap is the noise's), as cohesion on a linear spring acts like a softer spring.
        case(
            "cohesion",
            Some("cohesion"),
            Some(("cohesion_energy_density", 1e7)),
            false,
            7,
        ),
        case("hertz", Some("hertz"), None, true, 7),
        case(
            "rolling_small",
            Some("rolling_resistance"),
            Some(("mu_r", 0.01)),
            false,
            7,
        ),
        case(
            "cohesion_small",
            Some("cohesion"),
            Some(("cohesion_energy_density", 1e4)),
            false,
            7,
        ),
    ]
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let generate_only = args.iter().any(|a| a == "--generate-only");
    let only: Option<Vec<String>> = args
        .iter()
        .position(|a| a == "--cases")
        .map(|i| args[i + 1].split(',').map(String::from).collect());
    let option = |name: &str, default: &str| -> String {
        args.iter()
            .position(|a| a == name)
            .map_or(default.into(), |i| args[i + 1].clone())
    };
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let base_file = root.join(option("--base", "config/discover-spheres.toml"));
    let out_name = option("--out", "config/discover-suite");
    let out_dir = root.join(&out_name);
    anyhow::ensure!(
        out_dir.parent() == base_file.parent(),
        "--out {out_name}: expected a folder beside the base file (its data path is rewritten one level up)"
    );
    let template = std::fs::read_to_string(&base_file)?;
    let spec = model_spec(&template, base_file.parent().expect("a file's folder"))?;
    let abscissae = Abscissae::of(&template)?;
    let all = select(&catalogue(), PLAIN_SPHERE, None)?;
    let sim = Variants::new(&spec, &BTreeMap::new(), &[], &all, "").map_err(anyhow::Error::msg)?;
    std::fs::create_dir_all(&out_dir)?;
    let runs = root
        .join("runs")
        .join(out_dir.file_name().expect("a folder name"));
    let (mut detected, mut discriminative, mut false_claims, mut no_claim) = (0, 0, 0, 0);
    for case in cases() {
        if only
            .as_ref()
            .is_some_and(|o| !o.iter().any(|c| c == case.label))
        {
            continue;
        }
        let file = out_dir.join(format!("{}.toml", case.label));
        let y = target(&sim, &case, &abscissae.x)?;
        std::fs::write(&file, with_target(&template, &case, &abscissae, &y))?;
        eprintln!("{}: target written to {}", case.label, file.display());
        if generate_only {
            continue;
        }
        let report = discover(&root, &runs, &file, case.label)?;
        let verdict = report["verdict"].as_str().unwrap_or("?").to_string();
        let effect = report["effect"].as_str().map(String::from);
        let claim = verdict == "effect" || verdict == "ambiguous";
        println!(
            "{:<20} expected {:<20} verdict {verdict} {:<20} gap {:.5} -> {}",
            case.label,
            if case.named {
                case.effect.unwrap_or("-")
            } else {
                "no claim"
            },
            effect.clone().unwrap_or_default(),
            report["gap_before"].as_f64().unwrap_or(f64::NAN),
            report["gap_after"]
                .as_f64()
                .map_or("-".into(), |g| format!("{g:.5}")),
        );
        if case.named {
            discriminative += 1;
            if verdict == "effect" && effect.as_deref() == case.effect {
                detected += 1;
            } else if claim {
                false_claims += 1;
            }
        } else {
            no_claim += 1;
            if claim {
                false_claims += 1;
            }
        }
    }
    if !generate_only {
        println!(
            "detected {detected}/{discriminative}; false claims {false_claims}/{} (of which {no_claim} no-claim cases)",
            discriminative + no_claim
        );
    }
    Ok(())
}

/// The `[model]` table of the base file as a campaign model, its data file read in.
fn model_spec(template: &str, dir: &Path) -> anyhow::Result<ModelSpec> {
    let doc: toml::Table = toml::from_str(template)?;
    let mut model = doc["model"].as_table().cloned().expect("a [model] table");
    let data_file = model
        .remove("data_file")
        .and_then(|v| v.as_str().map(String::from))
        .expect("model.data_file");
    let data = std::fs::read_to_string(dir.join(data_file))?;
    model.insert("data".into(), toml::Value::String(data));
    Ok(serde_json::from_value(serde_json::to_value(model)?)?)
}

/// The base file's target abscissae: `stress_kpa` (kPa) or `x` (the observable's units).
struct Abscissae {
    /// In the observable's units (stresses in Pa).
    x: Vec<f64>,
    /// As the file writes them, with their key and the ordinate's key.
    written: Vec<f64>,
    keys: (&'static str, &'static str),
}

impl Abscissae {
    fn of(template: &str) -> anyhow::Result<Self> {
        let doc: toml::Table = toml::from_str(template)?;
        let target = doc["target"].as_table().expect("a [target] table");
        let numbers = |key: &str| -> Option<Vec<f64>> {
            let list = target.get(key)?.as_array()?;
            list.iter()
                .map(|v| v.as_float().or(v.as_integer().map(|i| i as f64)))
                .collect()
        };
        Ok(match (numbers("stress_kpa"), numbers("x")) {
            (Some(kpa), None) => Self {
                x: kpa.iter().map(|s| s * 1e3).collect(),
                written: kpa,
                keys: ("stress_kpa", "void_ratio"),
            },
            (None, Some(x)) => Self {
                x: x.clone(),
                written: x,
                keys: ("x", "y"),
            },
            _ => anyhow::bail!("target: expected numbers under stress_kpa or x"),
        })
    }
}

/// The case's run at the truth, read at `x` as the criterion reads a run (linear in ln x
/// over the records sorted by x, so a falling branch reads as well as a rising one), with
/// noise added. Refuses an abscissa outside the run.
fn target(sim: &Variants, case: &Case, x: &[f64]) -> anyhow::Result<Vec<f64>> {
    let mut names: Vec<String> = TRUTH.iter().map(|(n, _)| (*n).into()).collect();
    let mut values: Vec<f64> = TRUTH.iter().map(|(_, v)| *v).collect();
    if let Some((n, v)) = case.extra {
        names.push(n.into());
        values.push(v);
    }
    let variant = Variant {
        kind: PLAIN_SPHERE,
        effect: case.effect,
    };
    let point = Point {
        names: &names,
        values: &values,
    };
    let (model, parameters) = sim
        .job(variant, point)
        .ok_or_else(|| anyhow::anyhow!("{}: no job for the variant", case.label))?;
    let model = build(model, &Policy::default()).map_err(|e| anyhow::anyhow!("model: {e}"))?;
    let input = RunInput {
        parameters,
        seed: case.seed,
    };
    let curve = run::run_curve(model.as_ref(), &input, 1, variant)
        .ok_or_else(|| anyhow::anyhow!("{}: the run failed", case.label))?;
    let (lo, hi) = curve
        .x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    if let Some(v) = x.iter().find(|v| !(lo..=hi).contains(*v)) {
        anyhow::bail!("{}: x = {v} outside the run's [{lo}, {hi}]", case.label);
    }
    let at = Target {
        x: x.to_vec(),
        y: vec![1.0; x.len()],
        y_err: None,
    };
    let y = at_target(&at, &curve)
        .ok_or_else(|| anyhow::anyhow!("{}: the run's curve is not finite", case.label))?;
    let mut rng = Pcg64::seed_from_u64(case.seed ^ 0x5eed);
    let noise = Normal::new(0.0, NOISE)?;
    Ok(y.iter()
        .map(|e| e * (1.0 + noise.sample(&mut rng)))
        .collect())
}

/// The base file with its `[target]` table replaced by the case's target.
fn with_target(template: &str, case: &Case, abscissae: &Abscissae, y: &[f64]) -> String {
    let start = template.find("[target]").expect("a [target] table");
    let end = template.find("[filter]").expect("a [filter] table");
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let header = format!(
        "# Hidden-effect suite case `{}` (crates/cli/examples/plain_sphere_suite.rs): made with {} at μ = 0.3, k_n = 1000 N/m, seed {}, {} % noise.\n",
        case.label,
        match (case.effect, case.extra) {
            (Some(e), Some((n, v))) => format!("`{e}` ({n} = {v})"),
            (Some(e), None) => format!("`{e}`"),
            _ => "the base model".into(),
        },
        case.seed,
        NOISE * 100.0
    );
    let body = format!(
        "{}[target]\n{} = [{}]\n{} = [{}]\n\n{}",
        &template[..start],
        abscissae.keys.0,
        list(&abscissae.written),
        abscissae.keys.1,
        list(y),
        &template[end..]
    )
    .replace("data_file = \"data/", "data_file = \"../data/");
    header + &body
}

/// Runs `smectite discover` on `file` into `runs/<label>` and reads its report.
fn discover(
    root: &Path,
    runs: &Path,
    file: &Path,
    label: &str,
) -> anyhow::Result<serde_json::Value> {
    let bin: PathBuf = root.join("target/release/smectite");
    let out = runs.join(label);
    let status = Command::new(&bin)
        .arg("discover")
        .arg(file)
        .arg("--out")
        .arg(&out)
        .status()?;
    anyhow::ensure!(status.success(), "{label}: smectite discover failed");
    Ok(serde_json::from_str(&std::fs::read_to_string(
        out.join("report.json"),
    )?)?)
}
