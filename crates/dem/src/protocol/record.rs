//! One curve record from the simulation's current state.
//!
//! e = V_box/V_s − 1 with V_s the summed particle volumes. The aggregates'
//! volumes V_A split it into e_m = V_A/V_s − 1 (inside the aggregates) and
//! e_M = V_box/V_A − 1 (between them), so (1+e_m)(1+e_M) = 1+e exactly.
//! A cluster's volume is measured by eq. 3.1 on its current, unwrapped
//! particles (`e_micro`, as in the thesis) and by the gyration ellipsoid
//! anchored to its template (`e_micro_gyration`); see `cluster::geometry`.
//! A single sphere's volume is its own, so the single-porosity model has e_m = 0.

use super::curve::CurveRecord;
use crate::cluster::geometry::{ClusterShape, unwrap};
use crate::contact::{ContactLaws, NormalLaw};
use crate::sample::assemble::Sample;
use crate::{Simulation, Vec3};

/// Aggregate volumes (eq. 3.1, gyration) summed over the sample [m³].
fn aggregate_volumes(
    sim: &Simulation<ContactLaws>,
    sample: &Sample,
    box_lengths: Vec3,
) -> (f64, f64) {
    let p = sim.particles();
    let mut eq31 = 0.0;
    let mut gyration = 0.0;
    for (k, members) in sample.members.iter().enumerate() {
        if members.len() == 1 {
            let v = crate::cluster::geometry::sphere_volume(p.radius[members[0]]);
            eq31 += v;
            gyration += v;
            continue;
        }
        let positions: Vec<Vec3> = members.iter().map(|&i| p.position[i]).collect();
        let radii: Vec<f64> = members.iter().map(|&i| p.radius[i]).collect();
        let shape = ClusterShape::measure(&unwrap(&positions, box_lengths), &radii);
        eq31 += shape.volume();
        gyration += shape.gyration_volume(&sample.templates[sample.template_of[k]].shape);
    }
    (eq31, gyration)
}

/// The penetration depth max δ0 of the intra-cluster law in force (species
/// 0, the models' only one); 0 when that law is not hysteretic (single porosity).
pub fn intra_cluster_delta0(laws: &ContactLaws) -> f64 {
    match laws.law(0, 0, true).normal {
        NormalLaw::Hysteretic(law) => law.params().penetration_depth_max,
        NormalLaw::Linear(_) | NormalLaw::Hertz(_) => 0.0,
    }
}

/// The record of the current step, labelled with `stage`.
pub fn record(sim: &Simulation<ContactLaws>, sample: &Sample, stage: &str) -> CurveRecord {
    let m = sim.measures();
    let b = m
        .periodic
        .as_ref()
        .expect("protocols run in a periodic box");
    let lengths = sim
        .domain()
        .periodic_box()
        .map(|b| b.lengths)
        .unwrap_or_default();
    let (v_eq31, v_gyration) = aggregate_volumes(sim, sample, lengths);
    let sigma = b.contact_stress + b.kinetic_stress;
    CurveRecord {
        stage: stage.to_string(),
        step: sim.step_count(),
        time_s: sim.time(),
        e: b.void_ratio,
        e_macro: b.volume / v_eq31 - 1.0,
        e_micro: v_eq31 / b.solids_volume - 1.0,
        e_micro_gyration: v_gyration / b.solids_volume - 1.0,
        sigma_xx_pa: sigma[(0, 0)],
        sigma_yy_pa: sigma[(1, 1)],
        sigma_zz_pa: sigma[(2, 2)],
        sigma_mean_pa: sigma.trace() / 3.0,
        ke_over_ue: m.energy_ratio,
        inertia_number: b.inertia_number,
        coordination: m.coordination_number,
        delta0: intra_cluster_delta0(sim.laws()),
    }
}
