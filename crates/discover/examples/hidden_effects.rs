//! The hidden-effect suite: every case of `smectite_discover::suite` on a range of seeds,
//! one line per case (and with `--verbose` per seed), then the detection and false-claim
//! counts. `--calibrator filter` calibrates with the iterative Bayesian filter instead of
//! the Laplace importance sampler (`--iterations N`, `--samples N` set its budget);
//! `--data FILE` writes the targets instead.
//!
//! `cargo run --release -p smectite-discover --example hidden_effects -- --seeds 100..109`
//! (seeds 0..9 are the tuning seeds, 100 and above the held-out ones).

use smectite_discover::suite::{Expect, Score, cases, run, score, targets_csv};
use smectite_discover::{Calibrator, DiscoveryReport, FilterCalibrator, LaplaceImportance};

fn arg<'a>(args: &'a [String], name: &str) -> Option<&'a str> {
    let i = args.iter().position(|a| a == name)?;
    args.get(i + 1).map(String::as_str)
}

fn runs_of(report: &DiscoveryReport) -> usize {
    let models = std::iter::once(&report.base)
        .chain(report.candidates.iter().filter_map(|c| c.model.as_ref()));
    let absorb: usize = report
        .candidates
        .iter()
        .filter_map(|c| c.absorbability.as_ref())
        .map(|a| a.runs)
        .sum();
    models
        .map(|m| m.runs.calibration + m.runs.check)
        .sum::<usize>()
        + absorb
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let seeds = arg(&args, "--seeds").unwrap_or("100..109");
    let (a, b) = seeds
        .split_once("..")
        .and_then(|(a, b)| Some((a.parse::<u64>().ok()?, b.parse::<u64>().ok()?)))
        .filter(|(a, b)| a <= b)
        .unwrap_or_else(|| {
            eprintln!("--seeds: expected FIRST..LAST (inclusive), e.g. 100..109");
            std::process::exit(2)
        });
    if let Some(path) = arg(&args, "--data") {
        if let Err(e) = std::fs::write(path, targets_csv(a..=b)) {
            eprintln!("--data {path}: {e}");
            std::process::exit(1)
        }
        return;
    }
    let calibrator: Box<dyn Calibrator> = match arg(&args, "--calibrator").unwrap_or("laplace") {
        "laplace" => Box::new(LaplaceImportance::default()),
        "filter" => {
            let mut f = FilterCalibrator::default();
            let number = |name: &str, default: usize| {
                arg(&args, name).map_or(default, |v| {
                    v.parse().unwrap_or_else(|_| {
                        eprintln!("{name} {v}: expected a count");
                        std::process::exit(2)
                    })
                })
            };
            f.settings.max_iterations = number("--iterations", f.settings.max_iterations);
            f.settings.samples_per_iteration =
                number("--samples", f.settings.samples_per_iteration);
            Box::new(f)
        }
        other => {
            eprintln!("--calibrator {other}: expected laplace or filter");
            std::process::exit(2)
        }
    };
    let verbose = args.iter().any(|a| a == "--verbose");
    let (mut detected, mut discriminative, mut false_claims, mut no_claim, mut runs) =
        (0, 0, 0, 0, 0);
    for case in cases() {
        let mut tally = [0usize; 4];
        let (mut before, mut after) = (Vec::new(), Vec::new());
        for seed in a..=b {
            let report = run(&case, seed, calibrator.as_ref()).unwrap_or_else(|e| {
                eprintln!("{} seed {seed}: {e}", case.label);
                std::process::exit(1)
            });
            runs += runs_of(&report);
            let s = score(&case, &report);
            tally[s as usize] += 1;
            before.push(report.gap_before);
            if s == Score::Detected {
                after.extend(report.gap_after);
            }
            if verbose {
                let per: Vec<String> = report
                    .candidates
                    .iter()
                    .map(|c| {
                        let bf = c
                            .over_base
                            .map_or("-".into(), |b| format!("{:.1}±{:.1}", b.two_ln_b, b.se));
                        let ab = c
                            .absorbability
                            .as_ref()
                            .map_or("-".into(), |a| format!("{:.1}", a.delta_chi2));
                        let p = c
                            .model
                            .as_ref()
                            .map_or("-".into(), |m| format!("{:.3}", m.p_value));
                        format!("{}: 2lnB {bf} dchi2 {ab} p {p}", c.name)
                    })
                    .collect();
                println!(
                    "  {} seed {seed}: {:?} {:?} p_base {:.3} | {}",
                    case.label,
                    report.verdict,
                    report.effect,
                    report.base.p_value,
                    per.join(" | ")
                );
            }
        }
        let [det, missed, fc, none] = tally;
        println!(
            "{:<40} detected={det} missed={missed} false_claims={fc} correct_none={none} median_gap_before={:.4} median_gap_after={:.4}",
            case.label,
            median(before),
            median(after)
        );
        match case.expect {
            Expect::Named(_) => discriminative += det + missed + fc,
            Expect::NoClaim => no_claim += fc + none,
        }
        detected += det;
        false_claims += fc;
    }
    println!(
        "seeds={seeds} detected={detected}/{discriminative} false_claims={false_claims}/{} runs={runs}",
        discriminative + no_claim
    );
}
