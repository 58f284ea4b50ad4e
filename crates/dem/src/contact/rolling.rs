//! Rolling resistance: a spring on the rolling displacement with a
//! Coulomb-like limit on the rolling torque (`mercurydpm-algorithms.md` §2.4).

use super::PairKinematics;
use super::coulomb::limited_spring_force;
use super::damping::Damping;
use super::error::{LawError, check, positive};
use super::spring::SpringRotation;
use crate::Vec3;
use serde::{Deserialize, Serialize};

/// Parameters of rolling resistance, as written in campaign files.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RollingParams {
    /// Rolling stiffness k_r > 0 [N/m].
    pub stiffness: f64,
    /// Rolling dissipation γ_r (none if absent).
    #[serde(default)]
    pub damping: Damping,
    /// Rolling friction coefficient μ_r > 0: |torque| ≤ 2 R_eff μ_r |f_n|.
    pub friction: f64,
    /// Static rolling coefficient μ_r,s ≥ μ_r (μ_r if absent).
    #[serde(default)]
    pub static_friction: Option<f64>,
}

/// Rolling resistance with validated parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RollingParams", into = "RollingParams")]
pub struct RollingResistance {
    params: RollingParams,
    static_friction: f64,
}

impl RollingResistance {
    /// Rolling resistance with stiffness k_r, dissipation γ_r and coefficient μ_r (= μ_r,s).
    pub fn new(stiffness: f64, damping: Damping, friction: f64) -> Result<Self, LawError> {
        Self::try_from(RollingParams {
            stiffness,
            damping,
            friction,
            static_friction: None,
        })
    }

    /// The parameters.
    pub fn params(&self) -> RollingParams {
        self.params
    }

    /// Torque on P, given the magnitude of the normal force; advances and, at
    /// the limit, truncates the rolling spring.
    #[inline(always)]
    pub(crate) fn torque(
        &self,
        kin: &PairKinematics,
        normal_force: f64,
        spring: &mut Vec3,
        rotation: SpringRotation,
        dt: f64,
    ) -> Vec3 {
        let p = &self.params;
        let diameter = 2.0 * kin.r_eff;
        let rolling_velocity = kin.normal.cross(&kin.w_rel) * (-diameter);
        rotation.advance(spring, rolling_velocity, kin, dt);
        let force = limited_spring_force(
            spring,
            rolling_velocity,
            p.stiffness,
            p.damping.coefficient(kin.m_eff),
            self.static_friction * normal_force,
            p.friction * normal_force,
        );
        kin.normal.cross(&force) * diameter
    }

    /// Energy ½ k_r |ξ_r|² of the rolling spring.
    #[inline]
    pub(crate) fn elastic_energy(&self, spring: &Vec3) -> f64 {
        0.5 * self.params.stiffness * spring.norm_squared()
    }
}

impl TryFrom<RollingParams> for RollingResistance {
    type Error = LawError;

    fn try_from(p: RollingParams) -> Result<Self, LawError> {
        positive("rolling.stiffness", p.stiffness)?;
        p.damping.validate("rolling.damping")?;
        check("rolling.friction", p.friction, "a number > 0", |mu| {
            mu > 0.0 && !mu.is_nan()
        })?;
        let static_friction = p.static_friction.unwrap_or(p.friction);
        check(
            "rolling.static_friction",
            static_friction,
            "a number >= friction",
            |mu| mu >= p.friction,
        )?;
        Ok(Self {
            params: p,
            static_friction,
        })
    }
}

impl From<RollingResistance> for RollingParams {
    fn from(law: RollingResistance) -> Self {
        law.params
    }
}
