//! A complete contact law: a normal force plus optional sliding friction,
//! rolling resistance (a spring or a constant torque) and area cohesion,
//! evaluated per contact in the engine's force loop.

use super::cohesion::AreaCohesion;
use super::collision;
use super::constant_torque::ConstantTorqueRolling;
use super::error::LawError;
use super::hertz::HertzNormal;
use super::hysteretic::HystereticNormal;
use super::linear::LinearNormal;
use super::rolling::RollingResistance;
use super::sliding::SlidingFriction;
use super::spring::SpringRotation;
use super::{ContactForce, ContactHistory, PairKinematics};
use crate::Vec3;
use serde::{Deserialize, Serialize};

/// The normal force of a contact law.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum NormalLaw {
    /// Linear spring-dashpot (eq. 2.3).
    Linear(LinearNormal),
    /// Luding's adhesive elasto-plastic hysteretic force (eq. 2.7).
    Hysteretic(HystereticNormal),
    /// Hertz with Mindlin's tangential scaling (LAMMPS `gran/hertz/history`).
    Hertz(HertzNormal),
}

impl NormalLaw {
    /// The factor of the tangential springs and dashpots at `overlap`:
    /// sqrt(δ R_eff) for Hertz–Mindlin, 1 otherwise.
    #[inline]
    fn tangential_scale(&self, overlap: f64, r_eff: f64) -> f64 {
        match self {
            NormalLaw::Hertz(_) => HertzNormal::scale(overlap, r_eff),
            NormalLaw::Linear(_) | NormalLaw::Hysteretic(_) => 1.0,
        }
    }
}

impl From<LinearNormal> for NormalLaw {
    fn from(law: LinearNormal) -> Self {
        Self::Linear(law)
    }
}

impl From<HystereticNormal> for NormalLaw {
    fn from(law: HystereticNormal) -> Self {
        Self::Hysteretic(law)
    }
}

impl From<HertzNormal> for NormalLaw {
    fn from(law: HertzNormal) -> Self {
        Self::Hertz(law)
    }
}

/// Normal force plus optional sliding friction, rolling resistance and
/// cohesion. Every part is validated when built, so any combination is a
/// valid law; an absent part costs one untaken branch per contact.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactLaw {
    /// The normal force.
    pub normal: NormalLaw,
    /// Sliding friction (frictionless if absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sliding: Option<SlidingFriction>,
    /// Rolling resistance as a spring with a Coulomb-like limit
    /// (MercuryDPM; none if absent, the default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rolling: Option<RollingResistance>,
    /// Rolling resistance as a constant directional torque (LIGGGHTS
    /// `rolling_friction cdt`; none if absent). With `rolling` too, the torques add.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rolling_torque: Option<ConstantTorqueRolling>,
    /// Attraction proportional to the contact area (LIGGGHTS `cohesion sjkr`; none if absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cohesion: Option<AreaCohesion>,
    /// How the sliding and rolling springs follow the turning normal.
    #[serde(default)]
    pub spring_rotation: SpringRotation,
}

impl ContactLaw {
    /// A frictionless law with the given normal force.
    pub fn new(normal: impl Into<NormalLaw>) -> Self {
        Self {
            normal: normal.into(),
            sliding: None,
            rolling: None,
            rolling_torque: None,
            cohesion: None,
            spring_rotation: SpringRotation::default(),
        }
    }

    /// The law with sliding friction added.
    pub fn with_sliding(self, sliding: SlidingFriction) -> Self {
        Self {
            sliding: Some(sliding),
            ..self
        }
    }

    /// The law with rolling resistance added.
    pub fn with_rolling(self, rolling: RollingResistance) -> Self {
        Self {
            rolling: Some(rolling),
            ..self
        }
    }

    /// The law with the constant directional rolling torque added.
    pub fn with_rolling_torque(self, rolling_torque: ConstantTorqueRolling) -> Self {
        Self {
            rolling_torque: Some(rolling_torque),
            ..self
        }
    }

    /// The law with area cohesion added.
    pub fn with_cohesion(self, cohesion: AreaCohesion) -> Self {
        Self {
            cohesion: Some(cohesion),
            ..self
        }
    }

    /// The law with the given spring rotation scheme.
    pub fn with_spring_rotation(self, spring_rotation: SpringRotation) -> Self {
        Self {
            spring_rotation,
            ..self
        }
    }

    /// Force on P (and extra torque) for one contact at this step; advances
    /// the contact's history. Zero, with the history untouched, unless the
    /// overlap is > 0 (laws act only in contact, as in MercuryDPM).
    #[inline(always)]
    pub fn force(&self, kin: &PairKinematics, hist: &mut ContactHistory, dt: f64) -> ContactForce {
        let overlap = kin.overlap;
        if overlap <= 0.0 {
            return ContactForce::default();
        }
        let n = kin.normal;
        let v_n = kin.v_rel.dot(&n);
        let mut tangential_scale = 1.0;
        let mut normal_force = match &self.normal {
            NormalLaw::Linear(law) => law.force(overlap, v_n, kin.m_eff),
            NormalLaw::Hysteretic(law) => {
                law.force(overlap, v_n, kin.r_eff, kin.m_eff, &mut hist.max_overlap)
            }
            NormalLaw::Hertz(law) => {
                tangential_scale = HertzNormal::scale(overlap, kin.r_eff);
                law.force(overlap, v_n, kin.m_eff, tangential_scale)
            }
        };
        // LIGGGHTS adds the cohesive force to the normal force the friction
        // limit sees (`cdata.Fn += Fn_coh`).
        if let Some(cohesion) = &self.cohesion {
            normal_force -= cohesion.force(kin);
        }
        let mut force = n * normal_force;
        let mut torque = Vec3::zeros();
        // Friction uses |f_n|, so adhesive contacts have a friction cone too;
        // without a normal force there is no friction and the springs stay as
        // they are (MercuryDPM §2.3).
        let limit = normal_force.abs();
        if limit > 0.0 {
            if let Some(sliding) = &self.sliding {
                let v_t = kin.v_rel - n * v_n;
                // Mindlin's spring and dashpot, s·k_t and s·c_t, give s times
                // the force of k_t and c_t under the limit μ|f_n|/s, and the
                // same spring; s = 1 keeps every bit.
                force += sliding.force(
                    kin,
                    v_t,
                    limit / tangential_scale,
                    &mut hist.sliding_spring,
                    self.spring_rotation,
                    dt,
                ) * tangential_scale;
            }
            if let Some(rolling) = &self.rolling {
                torque = rolling.torque(
                    kin,
                    limit,
                    &mut hist.rolling_spring,
                    self.spring_rotation,
                    dt,
                );
            }
        }
        // LIGGGHTS's torque follows the elastic normal force alone, also
        // where cohesion or damping make the net force vanish.
        if let Some(rolling_torque) = &self.rolling_torque {
            torque += rolling_torque.torque(
                kin,
                self.elastic_normal_force(overlap, kin.r_eff, normal_force),
            );
        }
        ContactForce {
            force,
            torque,
            normal_force,
            // The engine drops this; computed apart, it costs nothing there once inlined.
            elastic_energy: self.elastic_energy(overlap, kin.r_eff, normal_force, hist),
        }
    }

    /// The elastic part of the normal force: k δ (linear), k sqrt(δ R_eff) δ
    /// (Hertz); the hysteretic law's `normal_force` itself.
    #[inline]
    fn elastic_normal_force(&self, overlap: f64, r_eff: f64, normal_force: f64) -> f64 {
        match &self.normal {
            NormalLaw::Linear(law) => law.params().stiffness * overlap,
            NormalLaw::Hertz(law) => law.elastic_force(overlap, r_eff),
            NormalLaw::Hysteretic(_) => normal_force.abs(),
        }
    }

    /// The elastic energy of a contact right after the [`ContactLaw::force`]
    /// call that left `hist` and returned `normal_force` at `overlap` (for
    /// effective radius `r_eff`): the normal spring's, plus the sliding and
    /// rolling springs' if they acted (only under a normal force). The
    /// cohesion's work is not counted.
    #[inline]
    pub fn elastic_energy(
        &self,
        overlap: f64,
        r_eff: f64,
        normal_force: f64,
        hist: &ContactHistory,
    ) -> f64 {
        let mut energy = match &self.normal {
            NormalLaw::Linear(law) => law.elastic_energy(overlap),
            NormalLaw::Hysteretic(law) => law.elastic_energy(overlap),
            NormalLaw::Hertz(law) => law.elastic_energy(overlap, r_eff),
        };
        if normal_force.abs() > 0.0 {
            if let Some(sliding) = &self.sliding {
                energy += self.normal.tangential_scale(overlap, r_eff)
                    * sliding.elastic_energy(&hist.sliding_spring);
            }
            if let Some(rolling) = &self.rolling {
                energy += rolling.elastic_energy(&hist.rolling_spring);
            }
        }
        energy
    }

    /// The hysteretic law's penetration depth max φ, changed at run time.
    pub fn set_penetration_depth_max(&mut self, phi: f64) -> Result<(), LawError> {
        match &mut self.normal {
            NormalLaw::Hysteretic(law) => law.set_penetration_depth_max(phi),
            NormalLaw::Linear(_) | NormalLaw::Hertz(_) => Err(LawError::NotHysteretic),
        }
    }

    /// The stiffest normal spring the law can show (k, or k2* for the
    /// hysteretic law): it sets the shortest collision time. None for Hertz,
    /// whose stiffness grows with the overlap.
    pub fn max_normal_stiffness(&self) -> Option<f64> {
        match &self.normal {
            NormalLaw::Linear(law) => Some(law.params().stiffness),
            NormalLaw::Hysteretic(law) => Some(law.max_stiffness()),
            NormalLaw::Hertz(_) => None,
        }
    }

    /// The shortest collision time of a contact of effective mass `m_eff`:
    /// eq. 2.4 with the stiffest normal spring and the normal damping. An
    /// error for Hertz, whose collision time depends on the impact velocity.
    pub fn min_collision_time(&self, m_eff: f64) -> Result<f64, LawError> {
        let damping = match &self.normal {
            NormalLaw::Linear(law) => law.params().damping,
            NormalLaw::Hysteretic(law) => law.params().damping,
            NormalLaw::Hertz(_) => return Err(LawError::VelocityDependentCollisionTime),
        };
        let stiffness = self
            .max_normal_stiffness()
            .ok_or(LawError::VelocityDependentCollisionTime)?;
        collision::collision_time(stiffness, damping, m_eff)
    }

    /// The recommended time step for contacts of effective mass `m_eff`:
    /// the shortest collision time over 50 (MercuryDPM's `computeTimeStep`).
    pub fn recommended_time_step(&self, m_eff: f64) -> Result<f64, LawError> {
        self.min_collision_time(m_eff)
            .map(collision::recommended_time_step)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::{Damping, HystereticParams};

    /// A contact along z with a sliding velocity along x.
    fn kinematics(overlap: f64) -> PairKinematics {
        PairKinematics {
            overlap,
            normal: Vec3::z(),
            distance: 2e-3 - overlap,
            v_rel: Vec3::new(1e-3, 0.0, 0.0),
            v_centres: Vec3::new(1e-3, 0.0, 0.0),
            w_rel: Vec3::zeros(),
            r_eff: 5e-4,
            m_eff: 1e-6,
        }
    }

    /// The energy the engine measures after a force call is the one the call
    /// reported, also when the normal force is exactly 0 (kc = 0, undamped,
    /// unloaded below δ0) and the loaded friction spring does not count.
    #[test]
    fn measured_energy_is_the_force_calls_energy() {
        let normal = HystereticNormal::new(HystereticParams {
            k1: 1e3,
            k2_max: 5e3,
            kc: 0.0,
            penetration_depth_max: 0.1,
            damping: Damping::NONE,
            constant_unloading_stiffness: false,
        })
        .unwrap();
        let law = ContactLaw::new(normal)
            .with_sliding(SlidingFriction::new(500.0, Damping::NONE, 0.5).unwrap());
        let mut hist = ContactHistory::default();
        let dt = 1e-3;
        // Loaded: δ = 1e-4 < δ* = 2.5e-4, so δmax = 1e-4 and δ0 ≈ 6.2e-5.
        let loaded = law.force(&kinematics(1e-4), &mut hist, dt);
        assert!(loaded.normal_force > 0.0);
        assert!(hist.sliding_spring.norm() > 0.0, "the spring was loaded");
        let measured = law.elastic_energy(1e-4, 5e-4, loaded.normal_force, &hist);
        assert_eq!(measured.to_bits(), loaded.elastic_energy.to_bits());
        assert!(measured > 0.5 * 1e3 * 1e-8, "the spring's energy counts");
        // Unloaded below δ0: the adhesive branch gives exactly −kc δ = 0.
        let spring = hist.sliding_spring;
        let unloaded = law.force(&kinematics(3e-5), &mut hist, dt);
        assert_eq!(unloaded.normal_force, 0.0);
        assert_eq!(
            hist.sliding_spring, spring,
            "no friction without a normal force"
        );
        let measured = law.elastic_energy(3e-5, 5e-4, unloaded.normal_force, &hist);
        assert_eq!(measured.to_bits(), unloaded.elastic_energy.to_bits());
        assert_eq!(measured, 0.5 * 1e3 * 3e-5 * 3e-5, "only the normal spring");
    }
}
