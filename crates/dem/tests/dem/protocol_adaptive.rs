//! The quasi-static adaptive rate (`spec::AdaptiveRate`) on a small
//! single-porosity sample (300 spheres, linear contacts, every rate ×10):
//! its uniaxial stage keeps the inertia number and K/U under their targets
//! once started, ends at the fixed-rate stage's stop condition, and the run
//! repeats bit for bit. On a small cluster sample at the thesis's rates
//! (`presets::CLUSTER_ADAPTIVE_RATE`), the isotropic stage runs fast while
//! the packing is unjammed.

use smectite_dem::protocol::curve::{CurveRecord, UNIAXIAL_STAGE};
use smectite_dem::protocol::presets::{CLUSTER_ADAPTIVE_RATE, THESIS_STRAIN_PER_STEP, preset};
use smectite_dem::protocol::spec::AdaptiveRate;
use smectite_dem::protocol::{ProtocolJob, RunOutput};
use std::sync::OnceLock;

use crate::protocol_support;
use protocol_support::{run_job, small_job};

/// Targets this sample can meet (the fixed ×10 run reaches K/U 1e-5 and
/// I 1.2e-3 in its uniaxial stage), and rates from 1e-7 to 1e-4 per step.
const ADAPTIVE: AdaptiveRate = AdaptiveRate {
    inertia_number_max: 1e-2,
    kinetic_over_elastic_max: 1e-3,
    min_strain_per_step: 1e-8,
    max_strain_per_step: 1e-5,
    loaded_above_pa: 1e3,
    unjammed_inertia_number: f64::INFINITY,
};

fn fixed_job() -> ProtocolJob {
    small_job("single-porosity", 300, 1, 5)
}

fn adaptive_job() -> ProtocolJob {
    let mut job = small_job("single-porosity", 300, 1, 5);
    // The bounds scale with the rates like the preset's strains (×10).
    job.protocol = preset("single-porosity")
        .unwrap()
        .protocol
        .with_adaptive_rate(ADAPTIVE)
        .with_strain_rate_scaled(10.0);
    job
}

fn fixed() -> &'static RunOutput {
    static OUT: OnceLock<RunOutput> = OnceLock::new();
    OUT.get_or_init(|| run_job(&fixed_job()))
}

fn adaptive() -> &'static RunOutput {
    static OUT: OnceLock<RunOutput> = OnceLock::new();
    OUT.get_or_init(|| run_job(&adaptive_job()))
}

#[test]
fn only_the_quasi_static_strain_stages_become_adaptive() {
    let job = adaptive_job();
    let adaptive: Vec<bool> = job
        .protocol
        .stages
        .iter()
        .map(|s| s.adaptive_rate.is_some())
        .collect();
    // Deposition (not quasi-static) keeps its rate.
    assert_eq!(adaptive, [false, true, true]);
    assert_eq!(
        job.protocol.stages[1]
            .adaptive_rate
            .unwrap()
            .max_strain_per_step,
        1e-4
    );
}

#[test]
fn an_adaptive_uniaxial_stage_keeps_inertia_and_k_over_u_under_their_targets() {
    let out = adaptive();
    let uniaxial: Vec<&CurveRecord> = out.curve.stage(UNIAXIAL_STAGE).collect();
    // Start-up: the rate needs a few records to move from the previous
    // stage's to its own (a factor of 2 per record); a tenth of the stage
    // is left out.
    let skip = uniaxial.len() / 10;
    for r in &uniaxial[skip..] {
        assert!(
            r.inertia_number < ADAPTIVE.inertia_number_max,
            "step {}: I = {:.3e}",
            r.step,
            r.inertia_number
        );
        assert!(
            r.ke_over_ue < ADAPTIVE.kinetic_over_elastic_max,
            "step {}: K/U = {:.3e}",
            r.step,
            r.ke_over_ue
        );
    }
}

#[test]
fn adaptive_stages_end_at_the_fixed_stages_stop_conditions() {
    let (a, f) = (adaptive(), fixed());
    let stops = |o: &RunOutput| -> Vec<String> {
        o.diagnostics
            .stages
            .iter()
            .map(|s| format!("{} {}", s.name, s.stopped_by))
            .collect()
    };
    assert_eq!(stops(a), stops(f));
    let steps =
        |o: &RunOutput| -> Vec<u64> { o.diagnostics.stages.iter().map(|s| s.steps).collect() };
    println!(
        "steps per stage: fixed {:?}, adaptive {:?}",
        steps(f),
        steps(a)
    );
    // Where the packing is loaded and the targets allow it the stage runs
    // faster than at the fixed rate: the uniaxial stage (measured 5100
    // steps fixed, 1200 adaptive) takes at most half the fixed steps.
    let (fu, au) = (steps(f)[2], steps(a)[2]);
    assert!(2 * au <= fu, "uniaxial: {au} adaptive steps, {fu} fixed");
    let e_end = |o: &RunOutput| o.curve.records.last().unwrap().e;
    assert!(e_end(a) <= 0.28 && e_end(f) <= 0.28);
}

#[test]
fn an_adaptive_run_repeats_bit_for_bit() {
    let again = run_job(&adaptive_job());
    assert_eq!(&again.curve, &adaptive().curve);
}

#[test]
fn an_adaptive_isotropic_stage_on_clusters_runs_fast_while_unjammed() {
    // febex-water-nc on 20 clusters of 10 at the thesis's rates, adaptive.
    let mut job = small_job("febex-water-nc", 20, 10, 5);
    job.protocol = preset("febex-water-nc")
        .unwrap()
        .protocol
        .with_adaptive_rate(CLUSTER_ADAPTIVE_RATE);
    let out = run_job(&job);
    let stages = &out.diagnostics.stages;
    assert_eq!(stages[1].name, "isotropic");
    // At the fixed rate the stage's steps follow from its void ratios:
    // 1 + e shrinks by (1 − ε)³ per step.
    let e0 = out.curve.stage("deposition").last().unwrap().e;
    let e1 = out.curve.stage("isotropic").last().unwrap().e;
    let fixed = ((1.0 + e0) / (1.0 + e1)).ln() / (-3.0 * (1.0 - THESIS_STRAIN_PER_STEP).ln());
    println!(
        "isotropic e {e0:.3} → {e1:.3}: {} adaptive steps, {fixed:.0} at the fixed rate",
        stages[1].steps
    );
    // Measured: 39000 adaptive against 144375 fixed (e 2.11 → 1.02). Down
    // to e ≈ 1.35 the packing is collisional (I ≥ 0.1 under up to 3 kPa of
    // dynamic stress) or below the jamming stress, and the rate runs at its
    // maximum, ten times the fixed one: at most half the fixed steps.
    assert!(2.0 * (stages[1].steps as f64) <= fixed);
    assert!(e1 <= 1.02 && out.curve.records.last().unwrap().e <= 0.85);
}
