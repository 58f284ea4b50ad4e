//! Rolling resistance as a constant directional torque, as LIGGGHTS
//! `rolling_friction cdt`: a torque of magnitude μ_r f_e R_eff against the
//! relative angular velocity ω_P − ω_I, its twisting part along the normal
//! removed; f_e is the elastic part of the normal force (LIGGGHTS uses
//! k_n δ, neither damping nor cohesion).

use super::PairKinematics;
use super::error::{LawError, positive};
use crate::Vec3;
use serde::{Deserialize, Serialize};

/// Parameters of the constant directional torque, as written in campaign files.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstantTorqueParams {
    /// Rolling friction coefficient μ_r > 0 (LIGGGHTS `coefficientRollingFriction`).
    pub friction: f64,
}

/// The constant directional torque with validated parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ConstantTorqueParams", into = "ConstantTorqueParams")]
pub struct ConstantTorqueRolling {
    params: ConstantTorqueParams,
}

impl ConstantTorqueRolling {
    /// Rolling resistance with coefficient μ_r > 0.
    pub fn new(friction: f64) -> Result<Self, LawError> {
        Self::try_from(ConstantTorqueParams { friction })
    }

    /// The parameters.
    pub fn params(&self) -> ConstantTorqueParams {
        self.params
    }

    /// Torque on P (−torque on I) given the elastic normal force `elastic`;
    /// zero while the spheres do not turn relative to each other.
    #[inline]
    pub(crate) fn torque(&self, kin: &PairKinematics, elastic: f64) -> Vec3 {
        let spin = kin.w_rel.norm();
        if spin <= 0.0 {
            return Vec3::zeros();
        }
        let torque = kin.w_rel * (-self.params.friction * elastic * kin.r_eff / spin);
        torque - kin.normal * torque.dot(&kin.normal)
    }
}

impl TryFrom<ConstantTorqueParams> for ConstantTorqueRolling {
    type Error = LawError;

    fn try_from(params: ConstantTorqueParams) -> Result<Self, LawError> {
        positive("rolling_torque.friction", params.friction)?;
        Ok(Self { params })
    }
}

impl From<ConstantTorqueRolling> for ConstantTorqueParams {
    fn from(law: ConstantTorqueRolling) -> Self {
        law.params
    }
}
