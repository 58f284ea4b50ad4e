//! The oedometric protocol on a small dual-porosity sample (20 clusters of
//! 12 particles, strain rates ×10 so the run takes seconds): every stage
//! ends on its own condition, the curve is consistent, and the macro/micro
//! split behaves as thesis §4.3.2 describes at low stress.

use smectite_dem::protocol::curve::{CurveRecord, UNIAXIAL_STAGE};
use smectite_dem::protocol::spec::StopCondition;
use smectite_dem::protocol::{Flow, ProtocolJob, RunOptions, RunOutput, run};
use std::sync::OnceLock;

use crate::protocol_support;
use protocol_support::run_job;

fn small_job() -> ProtocolJob {
    protocol_support::small_job("febex-water", 20, 12, 11)
}

/// One run shared by the tests of this file.
fn output() -> &'static RunOutput {
    static OUTPUT: OnceLock<RunOutput> = OnceLock::new();
    OUTPUT.get_or_init(|| run_job(&small_job()))
}

fn stage(name: &str) -> Vec<&'static CurveRecord> {
    output()
        .curve
        .records
        .iter()
        .filter(|r| r.stage == name)
        .collect()
}

#[test]
fn every_stage_ends_on_its_own_stop_condition() {
    let out = output();
    let job = small_job();
    assert_eq!(out.diagnostics.stages.len(), job.protocol.stages.len());
    for (summary, spec) in out.diagnostics.stages.iter().zip(&job.protocol.stages) {
        assert_eq!(summary.name, spec.name);
        assert!(spec.until.contains(&summary.stopped_by), "{summary:?}");
        let records = stage(&spec.name);
        let (first, last) = (records[0], *records.last().unwrap());
        let met = match summary.stopped_by {
            StopCondition::VoidRatioAtMost(e) => last.e <= e,
            StopCondition::VoidRatioAtLeast(e) => last.e >= e,
            StopCondition::StressAtLeast { pa, .. } => last.sigma_mean_pa >= pa,
            // The factor applies to the mean stress at the stage's start,
            // which is the previous stage's last record.
            StopCondition::StressFactorAtLeast { factor, .. } => {
                let before = out
                    .curve
                    .records
                    .iter()
                    .rev()
                    .find(|r| r.step < first.step)
                    .unwrap();
                last.sigma_mean_pa >= factor * before.sigma_mean_pa
            }
            other => panic!("unexpected stop {other:?}"),
        };
        assert!(
            met,
            "stage {} ended without meeting {:?}",
            spec.name, summary.stopped_by
        );
    }
    assert_eq!(out.curve.records.last().unwrap().stage, UNIAXIAL_STAGE);
}

#[test]
fn void_ratios_multiply_as_the_dual_porosity_identity_requires() {
    // 1 + e = (1 + e_m)(1 + e_M) holds by construction of e_m and e_M from
    // the same aggregate volumes; only rounding (1e-12) may separate them.
    for r in &output().curve.records {
        let product = (1.0 + r.e_micro) * (1.0 + r.e_macro);
        assert!((product - (1.0 + r.e)).abs() < 1e-12 * (1.0 + r.e), "{r:?}");
    }
}

#[test]
fn uniaxial_compression_lowers_e_as_vertical_stress_rises() {
    let records = stage(UNIAXIAL_STAGE);
    assert!(records.len() >= 6, "too few samples: {}", records.len());
    // The box is strain driven, so e must fall at every sample (exactly).
    for w in records.windows(2) {
        assert!(w[1].e < w[0].e, "e rose from {} to {}", w[0].e, w[1].e);
    }
    // σ_zz of 240 particles fluctuates by up to its own size between
    // samples, so the rise is checked on thirds of the stage: the last
    // third's mean must exceed the first third's.
    let third = records.len() / 3;
    let mean =
        |rs: &[&CurveRecord]| rs.iter().map(|r| r.sigma_zz_pa).sum::<f64>() / rs.len() as f64;
    let (early, late) = (
        mean(&records[..third]),
        mean(&records[records.len() - third..]),
    );
    assert!(late > early, "σ_zz fell: {early} → {late}");
}

#[test]
fn at_low_stress_the_void_ratio_falls_between_the_clusters() {
    // Thesis §4.3.2: at low stress the change of e is almost all in e_M.
    // Over the isotropic stage until the mean stress first exceeds 10 % of
    // its final value, |Δe_m| must stay below 10 % of |Δe_M|.
    let records = stage("isotropic");
    let final_stress = records.last().unwrap().sigma_mean_pa;
    let end = records
        .iter()
        .position(|r| r.sigma_mean_pa > 0.1 * final_stress)
        .unwrap();
    assert!(end > 2, "the stage loads too early to test: {end}");
    let (a, b) = (records[0], records[end]);
    let (d_macro, d_micro) = (b.e_macro - a.e_macro, b.e_micro - a.e_micro);
    assert!(d_macro < -0.1, "e_M hardly changed: {d_macro}");
    assert!(
        d_micro.abs() < 0.1 * d_macro.abs(),
        "Δe_m = {d_micro}, Δe_M = {d_macro}"
    );
}

#[test]
fn the_same_job_gives_the_same_curve() {
    // Determinism: a short two-stage job run twice is bit-identical.
    let mut job = small_job();
    job.sample.clusters = 6;
    job.protocol.stages.truncate(2);
    job.protocol.stages[1].until = vec![StopCondition::Steps(3000)];
    let (a, b) = (run_job(&job), run_job(&job));
    assert_eq!(a.curve, b.curve);
}

#[test]
fn a_cancelled_run_stops_with_an_error_naming_the_stage() {
    let err = run(&small_job(), &RunOptions::default(), &mut |_| Flow::Cancel).unwrap_err();
    assert!(err.to_string().contains("deposition"), "{err}");
}
