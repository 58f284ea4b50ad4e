//! The predictive check's replicates in batches (`src/check.rs`): it stops before its
//! most replicates only once it has passed whatever the rest would give, so a model fails
//! only on all of them, and data the base explains cost one batch.

use smectite_discover::check::MIN_REPLICATES;
use smectite_discover::report::ModelReport;
use smectite_discover::suite::{Expect, cases, run};
use smectite_discover::testbed::noise;
use smectite_discover::{DiscoverySettings, LaplaceImportance};

/// Every model checked in every case of the small suite (tuning seeds 0–2): an early stop
/// has passed (p ≥ 0.1), a failing check ran all its replicates, and the base model's own
/// data pass on the first batch (their p lies at 0.7–1, so 20 replicates already hold the
/// ten exceedances that keep p at 100 replicates ≥ 11/101).
#[test]
fn the_check_stops_early_only_to_pass_and_null_data_cost_one_batch() {
    let most = DiscoverySettings::new(noise()).replicates;
    let threshold = DiscoverySettings::new(noise()).thresholds.p_value;
    let mut failed = 0;
    for case in cases() {
        for seed in 0..3 {
            let report = run(&case, seed, &LaplaceImportance::default()).unwrap();
            let models: Vec<&ModelReport> = std::iter::once(&report.base)
                .chain(report.candidates.iter().filter_map(|c| c.model.as_ref()))
                .collect();
            for m in models {
                let label = format!("{} seed {seed} {}", case.label, m.name);
                assert!(m.runs.check <= most, "{label}");
                if m.p_value < threshold {
                    assert_eq!(m.runs.check, most, "{label}: failed early");
                    failed += 1;
                }
                if m.runs.check < most {
                    assert!(m.p_value >= threshold, "{label}: stopped early below");
                }
            }
            if case.effect.is_none() {
                assert_eq!(report.base.runs.check, MIN_REPLICATES, "{}", case.label);
            }
            if let Expect::Named(_) = case.expect {
                assert!(
                    report.base.p_value < threshold,
                    "{} seed {seed}",
                    case.label
                );
            }
        }
    }
    assert!(
        failed >= 6,
        "the discriminative cases' bases fail: {failed}"
    );
}
