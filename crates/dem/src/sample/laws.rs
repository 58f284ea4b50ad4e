//! Contact-law tables of the two models (thesis §4.2, §4.3) and the time step they need.

use super::parameters::{DualPorosityParameters, ModelParameters, SinglePorosityParameters};
use crate::cluster::geometry::sphere_volume;
use crate::contact::{
    AreaCohesion, ContactLaw, ContactLaws, Damping, HystereticNormal, HystereticParams, LawError,
    LinearNormal, RollingResistance, SlidingFriction, damping_for_restitution,
};

/// Rolling stiffness of the inter-cluster law over its normal stiffness. For two equal
/// spheres (R_eff = r/2, I = 2/5 m r²) the rolling spring then turns their relative
/// angle at the normal spring's frequency (ω² = 5 k_r/m = 2 k/m), so the time step
/// t_c/50 of the normal spring resolves it too.
pub const ROLLING_STIFFNESS_OVER_K_INTER: f64 = 0.4;

/// Effective mass of two particles of the mean radius [kg]: the damping is
/// set for it, so the restitution is exact for a mean pair.
fn mean_pair_mass(radius: f64, density: f64) -> f64 {
    0.5 * density * sphere_volume(radius)
}

/// Effective mass of two particles of the smallest radius r·2/(1+D_s) [kg],
/// which has the shortest collision time.
fn smallest_pair_mass(radius: f64, dispersity: f64, density: f64) -> f64 {
    mean_pair_mass(radius * 2.0 / (1.0 + dispersity), density)
}

fn sliding(stiffness: f64, mu: f64) -> Result<Option<SlidingFriction>, LawError> {
    (mu > 0.0)
        .then(|| SlidingFriction::new(stiffness, Damping::NONE, mu))
        .transpose()
}

/// The intra-cluster law: Luding's hysteretic force with k1, k2* = 5 k1,
/// kc = rk_c k2*, φ = δ0, and sliding friction kt = rk_t k1, μ.
pub fn intra_cluster_law(p: &DualPorosityParameters) -> Result<ContactLaw, LawError> {
    let s = p.stiffness();
    let m = mean_pair_mass(p.particle_radius_m, p.density_kg_per_m3);
    let normal = HystereticNormal::new(HystereticParams {
        k1: s.k1_intra,
        k2_max: s.k2_intra,
        kc: s.kc_intra,
        penetration_depth_max: p.penetration_depth_max,
        damping: Damping::Absolute(damping_for_restitution(s.k1_intra, p.restitution, m)?),
        constant_unloading_stiffness: false,
    })?;
    let law = ContactLaw::new(normal);
    Ok(match sliding(s.kt_intra, p.mu)? {
        Some(f) => law.with_sliding(f),
        None => law,
    })
}

/// The inter-cluster law: linear k1 = k2 = 5 k2_intra, no cohesion, plasticity or
/// friction (thesis §4.3); with the candidate effects of discovery when their parameters
/// are not 0: rolling resistance (spring k_r = 0.4 k, no damping, torque limit
/// 2 R_eff μ_r |f_n|) and area cohesion (energy density k_coh, LIGGGHTS `cohesion sjkr`).
pub fn inter_cluster_law(p: &DualPorosityParameters) -> Result<ContactLaw, LawError> {
    let k = p.stiffness().k_inter;
    let m = mean_pair_mass(p.particle_radius_m, p.density_kg_per_m3);
    let damping = Damping::Absolute(damping_for_restitution(k, p.restitution, m)?);
    let mut law = ContactLaw::new(LinearNormal::new(k, damping)?);
    if p.mu_r_inter != 0.0 {
        law = law.with_rolling(RollingResistance::new(
            ROLLING_STIFFNESS_OVER_K_INTER * k,
            Damping::NONE,
            p.mu_r_inter,
        )?);
    }
    if p.cohesion_inter != 0.0 {
        law = law.with_cohesion(AreaCohesion::new(p.cohesion_inter)?);
    }
    Ok(law)
}

/// The single-porosity law: linear k1, sliding friction kt = rk_t k1 and μ.
pub fn single_porosity_law(p: &SinglePorosityParameters) -> Result<ContactLaw, LawError> {
    let m = mean_pair_mass(p.particle_radius_m, p.density_kg_per_m3);
    let damping = Damping::Absolute(damping_for_restitution(p.k1_n_per_m, p.restitution, m)?);
    let law = ContactLaw::new(LinearNormal::new(p.k1_n_per_m, damping)?);
    Ok(match sliding(p.rk_t * p.k1_n_per_m, p.mu)? {
        Some(f) => law.with_sliding(f),
        None => law,
    })
}

/// The law table of a model: one species; contacts inside a cluster use the
/// intra-cluster law, all others the inter-cluster law.
pub fn contact_laws(model: &ModelParameters) -> Result<ContactLaws, LawError> {
    Ok(match model {
        ModelParameters::DualPorosity(p) => {
            ContactLaws::clustered(inter_cluster_law(p)?, intra_cluster_law(p)?)
        }
        ModelParameters::SinglePorosity(p) => ContactLaws::uniform(single_porosity_law(p)?),
    })
}

/// Time step t_c/50 of the stiffest law for the lightest pair.
pub fn time_step(model: &ModelParameters) -> Result<f64, LawError> {
    match model {
        ModelParameters::DualPorosity(p) => {
            let m = smallest_pair_mass(p.particle_radius_m, p.size_dispersity, p.density_kg_per_m3);
            let intra = intra_cluster_law(p)?.recommended_time_step(m)?;
            Ok(intra.min(inter_cluster_law(p)?.recommended_time_step(m)?))
        }
        ModelParameters::SinglePorosity(p) => {
            let m = smallest_pair_mass(p.particle_radius_m, p.size_dispersity, p.density_kg_per_m3);
            single_porosity_law(p)?.recommended_time_step(m)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::NormalLaw;

    /// Products taken in another order differ in the last bits only.
    fn close(a: f64, b: f64) -> bool {
        (a / b - 1.0).abs() < 1e-12
    }

    #[test]
    fn dual_porosity_table_follows_the_thesis_relations() {
        let p = DualPorosityParameters::thesis_water();
        let laws = contact_laws(&ModelParameters::DualPorosity(p)).unwrap();
        let NormalLaw::Hysteretic(intra) = laws.law(0, 0, true).normal else {
            panic!("intra-cluster law must be hysteretic")
        };
        let h = intra.params();
        assert!(close(h.k1, 327.0) && close(h.k2_max, 5.0 * 327.0));
        assert!(close(h.kc, 0.019 * 5.0 * 327.0));
        assert_eq!(h.penetration_depth_max, 0.123);
        let friction = laws.law(0, 0, true).sliding.unwrap().params();
        assert_eq!(
            (friction.stiffness, friction.friction),
            (0.48 * 327.0, 0.12)
        );
        let inter = laws.law(0, 0, false);
        assert!(inter.sliding.is_none() && inter.rolling.is_none());
        let NormalLaw::Linear(linear) = inter.normal else {
            panic!("inter-cluster law must be linear")
        };
        assert!(close(linear.params().stiffness, 25.0 * 327.0));
    }

    #[test]
    fn damping_gives_the_asked_restitution() {
        // The restitution helper inverts eq. 2.5; for the mean pair it must
        // come back to 0.5 to rounding (1e-12).
        let p = DualPorosityParameters::thesis_water();
        let m = mean_pair_mass(p.particle_radius_m, p.density_kg_per_m3);
        let NormalLaw::Linear(linear) = inter_cluster_law(&p).unwrap().normal else {
            panic!("linear expected")
        };
        assert!((linear.restitution(m).unwrap() - 0.5).abs() < 1e-12);
    }

    #[test]
    fn time_step_resolves_the_stiffest_contact() {
        // The inter-cluster spring (8175 N/m) is the stiffest; for the
        // smallest pair the step must be t_c/50 of it.
        let p = DualPorosityParameters::thesis_water();
        let dt = time_step(&ModelParameters::DualPorosity(p)).unwrap();
        let m = smallest_pair_mass(p.particle_radius_m, p.size_dispersity, p.density_kg_per_m3);
        let undamped = std::f64::consts::PI * (m / p.stiffness().k_inter).sqrt() / 50.0;
        // Damping lengthens t_c by 1/sqrt(1 − ζ²) ≈ 1.05 at e = 0.5.
        assert!(dt > undamped && dt < 1.1 * undamped, "{dt} vs {undamped}");
    }
}
