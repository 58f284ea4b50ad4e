//! The hidden-effect suite, small: every case on tuning seeds 0–2 (the example runs the
//! held-out seeds). Each discriminative case must be named and no other case may carry a
//! claim; the report must say the same in JSON and in text.

use smectite_discover::suite::{Expect, Score, cases, run, score};
use smectite_discover::{DiscoveryReport, LaplaceImportance, Verdict};

#[test]
fn small_suite_names_every_discriminative_effect_and_claims_nothing_else() {
    for case in cases() {
        for seed in 0..3 {
            let report = run(&case, seed, &LaplaceImportance::default()).unwrap();
            let s = score(&case, &report);
            let want = match case.expect {
                Expect::Named(_) => Score::Detected,
                Expect::NoClaim => Score::CorrectNone,
            };
            assert_eq!(
                s, want,
                "{} seed {seed}: {:?} ({})",
                case.label, report.verdict, report.reason
            );
        }
    }
}

/// A named effect shrinks the gap to the noise level: the extended model's RMSE is below
/// the base's and within 1.5× the measurement noise's RMS (0.3 % of e ≈ 0.6–1.2, so
/// about 0.0025), and its systematic stretches are gone.
#[test]
fn a_named_effect_shrinks_the_gap_and_its_report_round_trips() {
    let case = cases()
        .into_iter()
        .find(|c| c.expect == Expect::Named("hardening"))
        .unwrap();
    let report = run(&case, 0, &LaplaceImportance::default()).unwrap();
    assert_eq!(report.verdict, Verdict::Effect);
    let after = report.gap_after.unwrap();
    let y_rms =
        (report.data.y.iter().map(|y| y * y).sum::<f64>() / report.data.y.len() as f64).sqrt();
    assert!(
        after < report.gap_before && after < 1.5 * 0.003 * y_rms,
        "{after} vs {}",
        report.gap_before
    );
    assert!(
        !report.disagreement.before.is_empty(),
        "the base misfits along a stretch"
    );
    assert!(
        report.disagreement.after.is_empty(),
        "{:?}",
        report.disagreement.after
    );
    let winner = report.candidate("hardening").unwrap();
    let h = &winner.model.as_ref().unwrap().parameters[2];
    assert_eq!(h.excludes_null, Some(true));
    // The truth, h = 0.005, lies inside the 95 % interval.
    assert!(
        h.posterior.interval.0 < 0.005 && 0.005 < h.posterior.interval.1,
        "{:?}",
        h.posterior
    );
    let json = serde_json::to_value(&report).unwrap();
    for key in [
        "verdict",
        "effect",
        "gap_before",
        "gap_after",
        "candidates",
        "disagreement",
    ] {
        assert!(json.get(key).is_some(), "{key}");
    }
    assert_eq!(json["verdict"], "effect");
    assert_eq!(json["effect"], "hardening");
    let back: DiscoveryReport = serde_json::from_value(json).unwrap();
    assert_eq!(back, report);
    let md = report.to_markdown();
    assert!(md.contains("**Verdict: effect** — `hardening`"), "{md}");
    assert!(md.contains("| hardening | h |"), "{md}");
}

/// The base model's own data give `none`, with no gap after and no candidate calibrated.
#[test]
fn the_base_models_own_data_give_none() {
    let case = cases().into_iter().find(|c| c.effect.is_none()).unwrap();
    let report = run(&case, 1, &LaplaceImportance::default()).unwrap();
    assert_eq!(
        (report.verdict, report.effect.as_deref(), report.gap_after),
        (Verdict::None, None, None)
    );
    assert!(
        report
            .candidates
            .iter()
            .all(|c| c.model.is_none() && c.absorbability.is_some())
    );
    assert!(report.to_markdown().contains("**Verdict: none**"));
}

/// The stored targets are what the suite generates (to 1e-12 relative: a platform's `ln`
/// and `powf` may differ in the last bits), so the data in the repository and the script
/// that made it cannot drift apart.
#[test]
fn stored_targets_are_the_generated_ones() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/data");
    for (file, seeds) in [
        ("hidden_effects_tuning.csv", 0..=9),
        ("hidden_effects_heldout.csv", 100..=149),
    ] {
        let stored = std::fs::read_to_string(format!("{dir}/{file}")).unwrap();
        let generated = smectite_discover::suite::targets_csv(seeds);
        let (s, g): (Vec<&str>, Vec<&str>) =
            (stored.lines().collect(), generated.lines().collect());
        assert_eq!(s.len(), g.len(), "{file}");
        for (a, b) in s.iter().zip(&g).skip(1) {
            let (fa, fb): (Vec<&str>, Vec<&str>) = (a.split(',').collect(), b.split(',').collect());
            assert_eq!(fa[..2], fb[..2], "{file}");
            for k in 2..4 {
                let (x, y): (f64, f64) = (fa[k].parse().unwrap(), fb[k].parse().unwrap());
                assert!((x - y).abs() <= 1e-12 * y.abs(), "{file}: {a} vs {b}");
            }
        }
    }
}

/// With `creep` (close in shape to `second_porosity`) among the candidates, data made with
/// `second_porosity` are explained by both: neither beats the other by 2 ln B ≥ 6, so the
/// answer is `ambiguous` with both names, never one of them.
#[test]
fn a_rival_that_mimics_the_effect_makes_the_answer_ambiguous() {
    use smectite_discover::candidate::{ANALYTIC, analytic_catalogue};
    use smectite_discover::testbed::{
        AnalyticBed, base_parameters, creep_candidate, noise, target,
    };
    use smectite_discover::{DiscoverySettings, Problem, discover};
    let mut candidates = analytic_catalogue();
    candidates.push(creep_candidate());
    for seed in 0..3 {
        let problem = Problem {
            kind: ANALYTIC.into(),
            base: base_parameters(),
            target: target(Some(("second_porosity", 0.05)), seed),
            candidates: candidates.clone(),
        };
        let settings = DiscoverySettings {
            seed,
            ..DiscoverySettings::new(noise())
        };
        let report = discover(
            &AnalyticBed,
            &LaplaceImportance::default(),
            &problem,
            &settings,
        )
        .unwrap();
        let mut between = report.between.clone();
        between.sort();
        assert_eq!(
            (report.verdict, report.effect.as_deref()),
            (Verdict::Ambiguous, None),
            "seed {seed}: {}",
            report.reason
        );
        assert_eq!(between, ["creep", "second_porosity"], "seed {seed}");
    }
}

/// Same seed, same report, to the last bit (every run's seed derives from the discovery's).
#[test]
fn a_discovery_replays_exactly_from_its_seed() {
    let case = cases()
        .into_iter()
        .find(|c| c.expect == Expect::Named("second_porosity"))
        .unwrap();
    let a = run(&case, 4, &LaplaceImportance::default()).unwrap();
    let b = run(&case, 4, &LaplaceImportance::default()).unwrap();
    assert_eq!(a, b);
    let c = run(&case, 5, &LaplaceImportance::default()).unwrap();
    assert_ne!(a.base.log_evidence, c.base.log_evidence);
}
