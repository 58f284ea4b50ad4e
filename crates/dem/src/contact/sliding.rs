//! Tangential sliding friction: a spring with Coulomb limit (thesis eq. 2.6,
//! `mercurydpm-algorithms.md` §2.3).

use super::PairKinematics;
use super::coulomb::limited_spring_force;
use super::damping::Damping;
use super::error::{LawError, check, non_negative};
use super::spring::SpringRotation;
use crate::Vec3;
use serde::{Deserialize, Serialize};

/// Parameters of sliding friction, as written in campaign files.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlidingParams {
    /// Tangential stiffness k_t ≥ 0 [N/m]; 0 gives purely viscous friction.
    pub stiffness: f64,
    /// Tangential dissipation γ_t (none if absent).
    #[serde(default)]
    pub damping: Damping,
    /// Dynamic friction coefficient μ > 0.
    pub friction: f64,
    /// Static friction coefficient μ_s ≥ μ (μ if absent).
    #[serde(default)]
    pub static_friction: Option<f64>,
}

/// Sliding friction with validated parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "SlidingParams", into = "SlidingParams")]
pub struct SlidingFriction {
    params: SlidingParams,
    static_friction: f64,
}

impl SlidingFriction {
    /// Friction with stiffness k_t, dissipation γ_t and coefficient μ (= μ_s).
    pub fn new(stiffness: f64, damping: Damping, friction: f64) -> Result<Self, LawError> {
        Self::try_from(SlidingParams {
            stiffness,
            damping,
            friction,
            static_friction: None,
        })
    }

    /// The parameters.
    pub fn params(&self) -> SlidingParams {
        self.params
    }

    /// Tangential force on P for tangential velocity `v_t`, given the
    /// magnitude of the normal force; advances and, on sliding, truncates the
    /// spring.
    #[inline(always)]
    pub(crate) fn force(
        &self,
        kin: &PairKinematics,
        v_t: Vec3,
        normal_force: f64,
        spring: &mut Vec3,
        rotation: SpringRotation,
        dt: f64,
    ) -> Vec3 {
        let p = &self.params;
        let c = p.damping.coefficient(kin.m_eff);
        let static_limit = self.static_friction * normal_force;
        let dynamic_limit = p.friction * normal_force;
        if p.stiffness > 0.0 {
            rotation.advance(spring, v_t, kin, dt);
            limited_spring_force(spring, v_t, p.stiffness, c, static_limit, dynamic_limit)
        } else {
            let speed_sq = v_t.norm_squared();
            if speed_sq * c * c <= static_limit * static_limit {
                -v_t * c
            } else {
                // speed_sq > 0 here, so the division is safe.
                -v_t * (dynamic_limit / speed_sq.sqrt())
            }
        }
    }

    /// Energy ½ k_t |ξ|² of the spring (0 for purely viscous friction, whose spring stays 0).
    #[inline]
    pub(crate) fn elastic_energy(&self, spring: &Vec3) -> f64 {
        0.5 * self.params.stiffness * spring.norm_squared()
    }
}

impl TryFrom<SlidingParams> for SlidingFriction {
    type Error = LawError;

    fn try_from(p: SlidingParams) -> Result<Self, LawError> {
        non_negative("sliding.stiffness", p.stiffness)?;
        let damping = p.damping.validate("sliding.damping")?;
        if p.stiffness == 0.0 {
            check(
                "sliding.damping",
                damping.coefficient(1.0),
                "> 0 when the stiffness is 0",
                |c| c > 0.0,
            )?;
        }
        check("sliding.friction", p.friction, "a number > 0", |mu| {
            mu > 0.0 && !mu.is_nan()
        })?;
        let static_friction = p.static_friction.unwrap_or(p.friction);
        check(
            "sliding.static_friction",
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

impl From<SlidingFriction> for SlidingParams {
    fn from(law: SlidingFriction) -> Self {
        law.params
    }
}
