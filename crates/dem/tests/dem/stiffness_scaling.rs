//! Stiffness scaling of thesis §4.3: with every stiffness multiplied by c,
//! the time step (∝ sqrt(m/k)) shrinks by sqrt(c), forces grow by c, and
//! under strain-per-step control each step moves the particles exactly as
//! before: the run is the same in steps and its stresses are c times larger.
//! Where it stops holding: once the packing is unloaded (relaxation),
//! rounding differences grow into different realisations, and stop
//! conditions in absolute stress units (the thesis deposition ends at a mean
//! stress of 1 kPa) do not scale. The first test is the guarantee of
//! `anchored` mode (config/README.md): on the default path with every stop
//! condition a void ratio, step for step, e to 1e-6 and stresses to 2e-4;
//! the second what is left of it on the thesis's path with its 1 kPa
//! deposition and its unloading relaxation: the uniaxial mean to 25 %.

use smectite_dem::protocol::curve::{Curve, UNIAXIAL_STAGE};
use smectite_dem::protocol::presets::{dual_porosity_protocol, preset};
use smectite_dem::protocol::spec::{Protocol, StopCondition};
use smectite_dem::protocol::{Flow, ProtocolJob, RunOptions, run};
use smectite_dem::sample::SampleSpec;
use smectite_dem::sample::parameters::{DualPorosityParameters, ModelParameters};
use std::collections::BTreeMap;

/// A small sample run ten times faster than the thesis rate: enough contacts
/// for a stress, seconds of run time.
fn job(k1: f64, protocol: Protocol) -> ProtocolJob {
    let mut p = DualPorosityParameters::thesis_water();
    p.k1_n_per_m = k1;
    ProtocolJob {
        parameters: ModelParameters::DualPorosity(p),
        protocol,
        sample: SampleSpec {
            clusters: 8,
            particles_per_cluster: 6,
            templates: 2,
            gas_fraction: 0.25,
        },
        seed: 7,
    }
}

fn curve(job: &ProtocolJob) -> Curve {
    run(job, &RunOptions::default(), &mut |_| Flow::Continue)
        .expect("the protocol runs")
        .curve
}

/// The thesis protocol ten times faster, sampled at the thesis's strain
/// spacing, so stop conditions are checked as often per unit strain.
fn fast_protocol() -> Protocol {
    dual_porosity_protocol().with_strain_rate_scaled(10.0)
}

/// Largest |σ_zz(2k)/σ_zz(k) − 2| per stage over the records loaded above
/// 1 kPa (below, the ratio of two near-zero stresses says nothing).
fn worst_ratio_error(a: &Curve, b: &Curve) -> BTreeMap<String, f64> {
    let mut worst = BTreeMap::new();
    for (ra, rb) in a.records.iter().zip(&b.records) {
        assert_eq!((ra.stage.as_str(), ra.step), (rb.stage.as_str(), rb.step));
        if ra.sigma_zz_pa.abs() > 1e3 {
            let dev = (rb.sigma_zz_pa / ra.sigma_zz_pa - 2.0).abs();
            let w = worst.entry(ra.stage.clone()).or_insert(0.0f64);
            *w = w.max(dev);
        }
    }
    worst
}

#[test]
fn doubling_every_stiffness_doubles_the_stresses_exactly_when_loaded_and_on_average_after() {
    let protocol = fast_protocol();
    let (a, b) = (
        curve(&job(327.0, protocol.clone())),
        curve(&job(654.0, protocol)),
    );
    assert_eq!(a.records.len(), b.records.len(), "same number of records");
    let worst = worst_ratio_error(&a, &b);
    // Loaded compression: the runs differ only by the rounding of sqrt(2) in
    // the time step, grown by collisions over ~1e4 steps (measured 2e-6 in
    // isotropic compression, 1e-5 in compaction; 3e-11 when deposition is
    // ended by void ratio instead of by 1 kPa, which the clusters' own
    // contact stress meets at once). 1e-4 is far below any physical effect.
    for stage in ["isotropic", "compaction"] {
        assert!(
            worst[stage] < 1e-4,
            "{stage}: |ratio − 2| = {:.3e}",
            worst[stage]
        );
    }
    // Relaxation unloads the packing: contacts open, the loose packing
    // rearranges and the rounding differences grow until the two runs are
    // different realisations (record-by-record ratios off by up to 3). The
    // scaling then holds only on average: over the uniaxial stage the mean
    // stress ratio was measured at 2.23 for this 8-cluster sample; 25 %
    // bounds that scatter while still failing if the stress did not scale.
    let mean = |c: &Curve| {
        let s: Vec<f64> = c.stage(UNIAXIAL_STAGE).map(|r| r.sigma_zz_pa).collect();
        s.iter().sum::<f64>() / s.len() as f64
    };
    let ratio = mean(&b) / mean(&a);
    assert!(
        (ratio - 2.0).abs() < 0.5,
        "mean uniaxial σ_zz ratio {ratio}"
    );
}

/// Void ratio that ends the deposition of [`void_ratio_protocol`]: the
/// gas's, well above jamming, so no stress decides where it stops.
const DEPOSITION_VOID_RATIO: f64 = 3.0;

/// The default calibration's path (`febex-water-nc`, ten times faster) with
/// its deposition ended by void ratio instead of by 1 kPa: every stop
/// condition is then a void ratio, which strain control reaches at the same
/// step whatever the stiffness.
fn void_ratio_protocol() -> Protocol {
    let mut p = preset("febex-water-nc")
        .unwrap()
        .protocol
        .with_strain_rate_scaled(10.0);
    p.stages[0].until = vec![StopCondition::VoidRatioAtMost(DEPOSITION_VOID_RATIO)];
    p
}

#[test]
fn with_every_stop_a_void_ratio_doubling_every_stiffness_doubles_every_stress_step_for_step() {
    let protocol = void_ratio_protocol();
    let (a, b) = (
        curve(&job(327.0, protocol.clone())),
        curve(&job(654.0, protocol)),
    );
    assert_eq!(a.records.len(), b.records.len(), "same number of records");
    let mut worst_e = 0.0f64;
    let mut worst_stress = 0.0f64;
    for (ra, rb) in a.records.iter().zip(&b.records) {
        assert_eq!((ra.stage.as_str(), ra.step), (rb.stage.as_str(), rb.step));
        worst_e = worst_e.max((ra.e - rb.e).abs());
        for (x, y) in [
            (ra.sigma_xx_pa, rb.sigma_xx_pa),
            (ra.sigma_yy_pa, rb.sigma_yy_pa),
            (ra.sigma_zz_pa, rb.sigma_zz_pa),
            (ra.sigma_mean_pa, rb.sigma_mean_pa),
        ] {
            if x.abs() > 1e3 {
                worst_stress = worst_stress.max((y / x - 2.0).abs() / 2.0);
            }
        }
    }
    println!("|Δe| ≤ {worst_e:.1e}, relative stress error ≤ {worst_stress:.1e}");
    // The box follows the strains alone, so e is the same to rounding (1e-6
    // bounds it; measured 0). The stresses differ by the rounding of
    // sqrt(2) in the time step grown over the run (measured 4.5e-7, 8
    // clusters, seed 7); 2e-4 is the bound config/README.md states for
    // `anchored` mode, far below the record-to-record scatter of any sample.
    assert!(worst_e < 1e-6, "|Δe| = {worst_e:.3e}");
    assert!(
        worst_stress < 2e-4,
        "relative stress error {worst_stress:.3e}"
    );
}
