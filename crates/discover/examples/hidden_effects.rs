//! The hidden-effect suite: every case of `smectite_discover::suite` on a range of seeds,
//! one line per case and seed, then the detection and false-claim counts.
//!
//! `cargo run --release -p smectite-discover --example hidden_effects -- --seeds 100..109`
//! (seeds 0..9 are the tuning seeds, 100..109 the held-out ones).

use smectite_discover::suite::{Score, cases, run, score};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let seeds = args
        .iter()
        .position(|a| a == "--seeds")
        .and_then(|i| args.get(i + 1))
        .map_or("100..109", String::as_str);
    let (a, b) = seeds
        .split_once("..")
        .and_then(|(a, b)| Some((a.parse::<u64>().ok()?, b.parse::<u64>().ok()?)))
        .unwrap_or_else(|| {
            eprintln!("--seeds: expected FIRST..LAST (inclusive), e.g. 100..109");
            std::process::exit(2)
        });
    let verbose = args.iter().any(|a| a == "--verbose");
    let (mut detected, mut discriminative, mut false_claims, mut no_claim_cases) = (0, 0, 0, 0);
    let mut runs = 0;
    for case in cases() {
        let mut tally = [0usize; 4];
        for seed in a..=b {
            let report = match run(&case, seed) {
                Ok(r) => r,
                Err(e) => {
                    eprintln!("{} seed {seed}: {e}", case.label);
                    std::process::exit(1)
                }
            };
            runs += report.base.runs.calibration + report.base.runs.check;
            for c in &report.candidates {
                runs += c.absorbability.as_ref().map_or(0, |a| a.runs);
                runs += c.model.as_ref().map_or(0, |m| m.runs.calibration + m.runs.check);
            }
            let s = score(&case, &report);
            tally[s as usize] += 1;
            if verbose {
                let bfs: Vec<String> = report
                    .candidates
                    .iter()
                    .map(|c| {
                        let bf = c.over_base.map_or("-".into(), |b| format!("{:.1}±{:.1}", b.two_ln_b, b.se));
                        let ab = c.absorbability.as_ref().map_or("-".into(), |a| format!("{:.1}", a.delta_chi2));
                        let p = c.model.as_ref().map_or("-".into(), |m| format!("{:.3}", m.p_value));
                        format!("{}: 2lnB {bf} dchi2 {ab} p {p}", c.name)
                    })
                    .collect();
                println!(
                    "  {} seed {seed}: {:?} {:?} p_base {:.3} gap {:.4} -> {:?} | {}",
                    case.label,
                    report.verdict,
                    report.effect,
                    report.base.p_value,
                    report.gap_before,
                    report.gap_after,
                    bfs.join(" | ")
                );
            }
        }
        let [det, missed, fc, none] = tally;
        println!("{:<40} detected={det} missed={missed} false_claims={fc} correct_none={none}", case.label);
        if matches!(case.expect, smectite_discover::suite::Expect::Named(_)) {
            discriminative += det + missed + fc;
        } else {
            no_claim_cases += fc + none;
        }
        detected += det;
        false_claims += fc;
    }
    let _ = Score::Detected;
    println!(
        "seeds={seeds} detected={detected}/{discriminative} false_claims={false_claims}/{} runs={runs}",
        discriminative + no_claim_cases
    );
}
