//! Chemical loading (thesis ch. 5) on a small sample: 20 clusters of 20
//! particles, every rate ×10 (strain per step, the servo's rate and the δ0
//! ramp's α alike, so the ramp still takes as many strain increments as the
//! servo needs to follow it, and the path is the preset's).
//!
//! A small sample's stresses scatter by ~50 % from record to record and its
//! held-stress stage creeps (the servo keeps compressing a packing whose
//! loading stress was partly dynamic), so the fluid's effect is measured
//! against a control run: the same job whose chemical stages keep δ0 of the
//! starting fluid, for the same steps. Both share every step before the first
//! chemical stage bit for bit, so the differences are the chemistry's.

use smectite_dem::protocol::curve::{CHEMICAL_STAGE, CurveRecord, UNIAXIAL_STAGE};
use smectite_dem::protocol::run::StageSummary;
use smectite_dem::protocol::spec::{AxisDrive, Stage, StopCondition};
use smectite_dem::protocol::{Flow, ProtocolJob, RunOptions, RunOutput, run};
use std::sync::OnceLock;

use crate::protocol_support;
use protocol_support::run_job;

/// Its first chemical stage is `DW_NC_Sa_Mo_1600`'s step for step (the same
/// preparation, loading to 1600 kPa and salinisation), so the servo's check
/// on it is that preset's.
const CYCLE: &str = "DW_NC_Sa_Cy_1600";
const DESALINISATION: &str = "NaCl_NC_Des_Mo_4100";
const DW_DELTA0: f64 = 0.123;
const NACL_DELTA0: f64 = 0.251;

fn small_job(name: &str) -> ProtocolJob {
    protocol_support::small_job(name, 20, 20, 5)
}

/// The cycle as its preset runs it.
fn cycle() -> &'static RunOutput {
    static OUT: OnceLock<RunOutput> = OnceLock::new();
    OUT.get_or_init(|| run_job(&small_job(CYCLE)))
}

/// The summaries of `out`'s chemical stages, in order.
fn chemical_summaries(out: &RunOutput) -> impl Iterator<Item = &StageSummary> {
    out.diagnostics
        .stages
        .iter()
        .filter(|s| s.name == CHEMICAL_STAGE)
}

/// The first chemical stage of `job`'s protocol.
fn first_chemical_stage(job: &ProtocolJob) -> &Stage {
    job.protocol
        .stages
        .iter()
        .find(|s| s.name == CHEMICAL_STAGE)
        .unwrap()
}

/// The control cycle's record at `step`.
fn control_at(step: u64) -> &'static CurveRecord {
    control()
        .curve
        .records
        .iter()
        .find(|r| r.step == step)
        .unwrap()
}

/// The control of `out`, a run of preset `name`: δ0 kept at `delta0` (the
/// starting fluid's), each chemical stage running as many steps as in `out`.
fn control_of(name: &str, out: &RunOutput, delta0: f64) -> RunOutput {
    let mut job = small_job(name);
    let steps = chemical_summaries(out).map(|s| s.steps);
    let chemical = job
        .protocol
        .stages
        .iter_mut()
        .filter(|s| s.name == CHEMICAL_STAGE);
    for (stage, n) in chemical.zip(steps) {
        stage.chemical.as_mut().unwrap().target_delta0 = delta0;
        stage.until = vec![StopCondition::Steps(n)];
    }
    run_job(&job)
}

/// The cycle's control.
fn control() -> &'static RunOutput {
    static OUT: OnceLock<RunOutput> = OnceLock::new();
    OUT.get_or_init(|| control_of(CYCLE, cycle(), DW_DELTA0))
}

/// One desalinisation of a NaCl sample, and its control.
fn desalinisation() -> &'static (RunOutput, RunOutput) {
    static OUT: OnceLock<(RunOutput, RunOutput)> = OnceLock::new();
    OUT.get_or_init(|| {
        let out = run_job(&small_job(DESALINISATION));
        let control = control_of(DESALINISATION, &out, NACL_DELTA0);
        (out, control)
    })
}

/// The record before each chemical stage and the last of every one.
fn chemical_ends(out: &RunOutput) -> Vec<&CurveRecord> {
    let r = &out.curve.records;
    let mut ends = Vec::new();
    for i in 1..r.len() {
        let (was, is) = (
            r[i - 1].stage == CHEMICAL_STAGE,
            r[i].stage == CHEMICAL_STAGE,
        );
        if !was && is {
            ends.push(&r[i - 1]);
        }
        if was && (!is || r[i].delta0 < r[i - 1].delta0 && r[i - 1].delta0 == NACL_DELTA0) {
            ends.push(&r[i - 1]);
        }
    }
    ends
}

#[test]
fn delta0_ramps_geometrically_there_and_back_and_is_recorded() {
    let out = cycle();
    let job = small_job(CYCLE);
    let alpha = first_chemical_stage(&job).chemical.unwrap().alpha;
    let chemical: Vec<&CurveRecord> = out.curve.stage(CHEMICAL_STAGE).collect();
    let peak = chemical
        .iter()
        .position(|r| r.delta0 == NACL_DELTA0)
        .unwrap();
    // Between records n steps apart δ0 grows by (1 + α)^n while ramping up
    // (rounding of at most a few thousand products: 1e-12 relative).
    for w in chemical[..peak].windows(2) {
        let growth = (1.0 + alpha).powi((w[1].step - w[0].step) as i32);
        assert!(
            (w[1].delta0 / w[0].delta0 / growth - 1.0).abs() < 1e-12,
            "{w:?}"
        );
    }
    assert_eq!(chemical.last().unwrap().delta0, DW_DELTA0);
    assert!(
        out.curve
            .records
            .iter()
            .filter(|r| r.stage != CHEMICAL_STAGE)
            .all(|r| r.delta0 == DW_DELTA0 || r.delta0 == NACL_DELTA0)
    );
    let stops: Vec<StopCondition> = chemical_summaries(out).map(|s| s.stopped_by).collect();
    assert_eq!(stops.len(), 2);
    assert!(stops.iter().all(|s| matches!(
        s,
        StopCondition::Delta0ReachedForSteps(_)
            | StopCondition::Delta0ReachedAndKineticOverElasticAtMost(_)
    )));
}

#[test]
fn the_servo_holds_each_axis_within_5_percent_of_the_stress_reached_before_each_fluid_change() {
    let out = cycle();
    let job = small_job(CYCLE);
    let AxisDrive::HoldStress { records, .. } = first_chemical_stage(&job).axes[2] else {
        panic!("the chemical stage holds the stress")
    };
    let mean = |rs: &[CurveRecord], f: fn(&CurveRecord) -> f64| {
        rs.iter().map(f).sum::<f64>() / rs.len() as f64
    };
    let r = &out.curve.records;
    let axes: [fn(&CurveRecord) -> f64; 3] =
        [|r| r.sigma_xx_pa, |r| r.sigma_yy_pa, |r| r.sigma_zz_pa];
    // The two chemical stages: each holds the mean of the `records` records before it.
    let mut stages = Vec::new();
    let mut start = 0;
    for s in chemical_summaries(out) {
        let first = start
            + r[start..]
                .iter()
                .position(|x| x.stage == CHEMICAL_STAGE)
                .unwrap();
        let n = (s.steps / job.protocol.sample_every) as usize;
        stages.push(first..first + n);
        start = first + n;
    }
    assert_eq!(stages.len(), 2);
    for (k, stage) in stages.iter().enumerate() {
        let before = &r[stage.start - records..stage.start];
        for (axis, stress) in axes.into_iter().enumerate() {
            let target = mean(before, stress);
            // Single records of this sample scatter by ~50 %; a tenth of
            // the stage (~70 records) averages that to ~2 %. Every tenth
            // must be within 5 % of the held stress: measured at most 2.3 %
            // (σ_zz, the first tenth, while the servo restores the
            // loading's dynamic part); the servo at the loading rate was
            // 20 % low there and 8.5 % on average. At the thesis's size
            // (2 % asked) it was not measured.
            let during = &r[stage.clone()];
            for (t, tenth) in during.chunks(during.len().div_ceil(10)).enumerate() {
                let held = mean(tenth, stress);
                assert!(
                    (held / target - 1.0).abs() < 0.05,
                    "stage {k}, axis {axis}, tenth {t}: held {held:.1} Pa against {target:.1} Pa"
                );
            }
        }
    }
}

#[test]
fn desalinisation_of_a_nacl_sample_raises_e_and_e_m_against_the_control() {
    let (out, control) = desalinisation();
    let (a, b) = (chemical_ends(out), chemical_ends(control));
    assert_eq!((a.len(), b.len()), (2, 2), "start and end of the change");
    assert_eq!(a[0], b[0], "the same state before the change");
    let de = a[1].e - b[1].e;
    // e_m from the gyration volumes: the eq. 3.1 volumes of this sample
    // drift by more than the effect within the control run itself (and give
    // −0.13 here), an open issue of the cluster measures.
    let de_m = a[1].e_micro_gyration - b[1].e_micro_gyration;
    // Every bond keeps its history in units of δ*, so δ0 falling shrinks
    // every rest overlap with it and the clusters swell; both changes must
    // exceed the record-to-record scatter of ~0.01 in e.
    assert!(de > 0.01, "Δe against the control {de}");
    assert!(de_m > 0.01, "Δe_m against the control {de_m}");
}

/// Salinisation moves every bond's rest overlap out with δ0, so the
/// clusters shrink and the sample compacts; desalinisation gives it back.
/// Measured (seed 5): Δe^S = −0.041, Δe^D = +0.049, Δe_m^S = −0.22 against
/// the control (gyration volumes; eq. 3.1 follows only the outermost
/// particles and drifts by more than the effect).
#[test]
fn salinisation_lowers_e_and_desalinisation_raises_it_against_the_control() {
    let (cy, co) = (chemical_ends(cycle()), chemical_ends(control()));
    assert_eq!(cy.len(), 3, "start, NaCl reached, back to DW");
    assert_eq!(co.len(), 2, "start and end (no peak in the control)");
    // Same steps before the first chemical stage: the same state.
    assert_eq!(cy[0], co[0]);
    let control_mid = control_at(cy[1].step);
    let sa = cy[1].e - control_mid.e;
    let des = (cy[2].e - cy[1].e) - (co[1].e - control_mid.e);
    let sa_micro = cy[1].e_micro_gyration - control_mid.e_micro_gyration;
    println!("Δe^S = {sa:.4}, Δe^D = {des:.4}, Δe_m^S = {sa_micro:.4}");
    assert!(sa < 0.0, "salinisation: Δe against the control {sa}");
    assert!(des > 0.0, "desalinisation: Δe against the control {des}");
    assert!(
        sa_micro < 0.0,
        "salinisation: Δe_m against the control {sa_micro}"
    );
}

#[test]
fn a_normally_consolidated_cycle_ends_near_where_the_control_ends() {
    let (cy, co) = (chemical_ends(cycle()), chemical_ends(control()));
    let control_mid = control_at(cy[1].step);
    let one_way = (cy[1].e - control_mid.e).abs();
    let net = (cy[2].e - co[1].e).abs();
    println!("net Δe {net:.4}, one-way {one_way:.4}");
    // Thesis table 5.3 (DW_NC_Sa_Cy_1100): |Δe| = 0.004 after |Δe^S| = 0.194,
    // 98 % reversible (the thesis's cycle at 1100 kPa; ours is at 1600).
    // This sample gives back 81 % (measured, seed 5: net 0.008 after 0.041,
    // with the servo of `HOLD_STRESS_STRAIN_PER_STEP`; with the servo
    // at the loading rate, the cycle at 1100 kPa gave back half); the bound, 75 % of the one-way change, checks
    // that the cycle reverses a good part of it, with room for the scatter
    // of a 400-particle sample.
    assert!(
        net < 0.75 * one_way,
        "net Δe against the control {net:.4}, one-way {one_way:.4}"
    );
}

#[test]
fn a_stress_the_sample_cannot_reach_fails_naming_stage_stress_and_target() {
    let mut job = small_job("DW_NC_Sa_Mo_9600");
    // The loading to 9600 kPa (19.2 × σ_zz at e0) gets 2000 steps: far too few.
    let loading = job
        .protocol
        .stages
        .iter_mut()
        .filter(|s| s.name == UNIAXIAL_STAGE)
        .nth(1)
        .unwrap();
    loading.max_steps = 2000;
    let err = run(&job, &RunOptions::default(), &mut |_| Flow::Continue)
        .unwrap_err()
        .to_string();
    for part in ["stage `uniaxial`", "σ_zz = ", "Zz stress ≥ 19.2 × "] {
        assert!(err.contains(part), "{part:?} missing from: {err}");
    }
}
