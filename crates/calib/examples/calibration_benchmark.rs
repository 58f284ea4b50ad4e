//! The filter on every problem of the benchmark suite (`smectite_calib::benchmark`), each
//! over several seeds, against the exact posteriors and evidence.
//!
//! `cargo run --release -p smectite-calib --example calibration_benchmark -- --seeds 100..109 --budget 280`
//!
//! Options: `--seeds A..B` (inclusive; default 0..9, the tuning seeds), `--budget N`
//! (simulator calls, split into `--iterations K` equal batches, default 5), `--only NAME`
//! (one problem), `--set KEY=JSON` (a `FilterSettings` field, repeatable), `--verbose` (a
//! line per seed). Every run uses the filter's defaults (and the
//! overrides) with the problem's known noise (`sigma_rule = fixed`). Prints one line per problem, then
//! `problems=.. calls=.. max_median_abs_z=.. std_ratio_min=.. std_ratio_max=..
//! mode_mass_err_max=.. log_evidence_err_max=..` (medians over seeds, worst over problems).

use smectite_calib::benchmark::{self, Problem, Score};
use smectite_calib::{FilterSettings, SigmaRule, calibrate};

type Error = Box<dyn std::error::Error>;

fn main() -> Result<(), Error> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let opt = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let seeds = parse_seeds(&opt("--seeds").unwrap_or_else(|| "0..9".into()))?;
    let budget: usize = opt("--budget").map_or(Ok(280), |v| v.parse())?;
    let iterations: usize = opt("--iterations").map_or(Ok(5), |v| v.parse())?;
    let only = opt("--only");
    let verbose = args.iter().any(|a| a == "--verbose");
    let base = with_overrides(&args)?;
    let problems: Vec<Problem> = benchmark::suite()
        .into_iter()
        .filter(|p| only.as_deref().is_none_or(|o| o == p.name))
        .collect();
    if problems.is_empty() {
        return Err(format!("--only {only:?}: no such problem").into());
    }
    println!(
        "seeds {}..{}, {iterations} x {} calls, sigma fixed at the known noise",
        seeds[0],
        seeds[seeds.len() - 1],
        budget / iterations
    );
    let mut worst = Worst::new();
    for p in &problems {
        let mut scores = vec![];
        let mut calls = 0;
        let mut ess = vec![];
        for &seed in &seeds {
            let settings = FilterSettings {
                seed,
                samples_per_iteration: budget / iterations,
                max_iterations: iterations,
                sigma_rule: SigmaRule::Fixed { sigma: p.sigma },
                ..base.clone()
            };
            settings.validate()?;
            let run = calibrate(&p.params, &settings, &p.target, |x, s| p.simulate(x, s))?;
            let post = run.posterior();
            let sc = benchmark::score(p, post);
            if verbose {
                println!(
                    "  {} seed {seed}: ess {:.1}{} abs_z {:?} std_ratio {:?} mode_mass_err {:.3} log_z {:?} ± {:?} (exact {:.3})",
                    p.name,
                    post.ess,
                    if post.low_ess { " (low)" } else { "" },
                    round(&sc.abs_z),
                    round(&sc.std_ratio),
                    sc.mode_mass_err,
                    post.log_evidence,
                    post.log_evidence_se,
                    p.exact.log_evidence
                );
            }
            calls = calls.max(run.calls);
            ess.push(post.ess);
            scores.push(sc);
        }
        let line = summarise(&scores);
        println!(
            "{:<15} calls={calls} median_abs_z={:.3} std_ratio=[{:.3}, {:.3}] mode_mass_err={:.3} log_evidence_err={:.3} within_2se={}/{} median_ess={:.1}",
            p.name,
            line.max_median_abs_z,
            line.std_ratio_min,
            line.std_ratio_max,
            line.mode_mass_err,
            line.log_evidence_err,
            line.within_2se,
            scores.len(),
            benchmark::median(&ess)
        );
        worst.update(calls, &line);
    }
    println!(
        "problems={} calls={} max_median_abs_z={:.3} std_ratio_min={:.3} std_ratio_max={:.3} mode_mass_err_max={:.3} log_evidence_err_max={:.3}",
        problems.len(),
        worst.calls,
        worst.line.max_median_abs_z,
        worst.line.std_ratio_min,
        worst.line.std_ratio_max,
        worst.line.mode_mass_err,
        worst.line.log_evidence_err
    );
    Ok(())
}

/// One problem's figures over its seeds: medians per entry (parameter or mode), worst entry.
struct Line {
    max_median_abs_z: f64,
    std_ratio_min: f64,
    std_ratio_max: f64,
    mode_mass_err: f64,
    log_evidence_err: f64,
    within_2se: usize,
}

fn summarise(scores: &[Score]) -> Line {
    let entries = scores[0].abs_z.len();
    let med =
        |f: &dyn Fn(&Score) -> f64| benchmark::median(&scores.iter().map(f).collect::<Vec<_>>());
    let z: Vec<f64> = (0..entries).map(|k| med(&|s| s.abs_z[k])).collect();
    let r: Vec<f64> = (0..entries).map(|k| med(&|s| s.std_ratio[k])).collect();
    Line {
        max_median_abs_z: z.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        std_ratio_min: r.iter().copied().fold(f64::INFINITY, f64::min),
        std_ratio_max: r.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        mode_mass_err: med(&|s| s.mode_mass_err),
        log_evidence_err: med(&|s| s.log_evidence_err.map_or(f64::INFINITY, f64::abs)),
        within_2se: scores
            .iter()
            .filter(|s| s.log_evidence_z.is_some_and(|z| z.abs() <= 2.0))
            .count(),
    }
}

/// The worst of every problem's line.
struct Worst {
    calls: usize,
    line: Line,
}

impl Worst {
    fn new() -> Self {
        Self {
            calls: 0,
            line: Line {
                max_median_abs_z: 0.0,
                std_ratio_min: f64::INFINITY,
                std_ratio_max: 0.0,
                mode_mass_err: 0.0,
                log_evidence_err: 0.0,
                within_2se: 0,
            },
        }
    }

    fn update(&mut self, calls: usize, l: &Line) {
        self.calls = self.calls.max(calls);
        let w = &mut self.line;
        w.max_median_abs_z = w.max_median_abs_z.max(l.max_median_abs_z);
        w.std_ratio_min = w.std_ratio_min.min(l.std_ratio_min);
        w.std_ratio_max = w.std_ratio_max.max(l.std_ratio_max);
        w.mode_mass_err = w.mode_mass_err.max(l.mode_mass_err);
        w.log_evidence_err = w.log_evidence_err.max(l.log_evidence_err);
        w.within_2se += l.within_2se;
    }
}

/// The filter's defaults with every `--set KEY=JSON` applied (a `FilterSettings` field and
/// its value as JSON, e.g. `--set linearised_weight=0`); an unknown key is refused.
fn with_overrides(args: &[String]) -> Result<FilterSettings, Error> {
    let mut v = serde_json::to_value(FilterSettings::default())?;
    for pair in args.windows(2).filter(|w| w[0] == "--set").map(|w| &w[1]) {
        let (key, value) = pair
            .split_once('=')
            .ok_or_else(|| format!("--set {pair}: expected KEY=VALUE"))?;
        let slot = v
            .get_mut(key)
            .ok_or_else(|| format!("--set {key}: not a FilterSettings field"))?;
        *slot = serde_json::from_str(value)
            .map_err(|e| format!("--set {key}={value}: not a JSON value ({e})"))?;
    }
    Ok(serde_json::from_value(v)?)
}

/// `A..B`, inclusive of both ends.
fn parse_seeds(v: &str) -> Result<Vec<u64>, Error> {
    let (a, b) = v
        .split_once("..")
        .ok_or_else(|| format!("--seeds {v}: expected A..B (inclusive)"))?;
    let (a, b): (u64, u64) = (a.parse()?, b.parse()?);
    if b < a {
        return Err(format!("--seeds {v}: the last seed is below the first").into());
    }
    Ok((a..=b).collect())
}

fn round(v: &[f64]) -> Vec<f64> {
    v.iter().map(|x| (x * 100.0).round() / 100.0).collect()
}
