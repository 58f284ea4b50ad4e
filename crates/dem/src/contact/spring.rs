//! How the tangential springs (sliding, rolling) follow the turning contact.

use super::PairKinematics;
use crate::Vec3;
use serde::{Deserialize, Serialize};

/// How a tangential spring ξ is advanced by its rate ξ̇ over one step, while
/// the contact normal turns.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpringRotation {
    /// MercuryDPM (§2.3): ξ += [ξ̇ − (ξ·(v_P − v_I)/d) n] dt, a first-order
    /// rotation with the normal and no explicit projection.
    #[default]
    FirstOrder,
    /// LAMMPS `gran/hooke/history` and LIGGGHTS: ξ += ξ̇ dt, then ξ is
    /// projected onto the tangent plane, ξ −= (ξ·n) n.
    Projection,
    /// Thesis §2.2.1 (MercuryDPM's superquadric variant): ξ is projected onto
    /// the tangent plane and rescaled to its old length, a rotation that
    /// keeps |ξ|, then ξ += ξ̇ dt.
    RotationKeepingLength,
}

impl SpringRotation {
    /// Advances `spring` by `rate` over `dt` for the contact `kin`.
    #[inline(always)]
    pub(crate) fn advance(self, spring: &mut Vec3, rate: Vec3, kin: &PairKinematics, dt: f64) {
        let n = kin.normal;
        match self {
            Self::FirstOrder => {
                *spring += (rate - n * (spring.dot(&kin.v_centres) / kin.distance)) * dt;
            }
            Self::Projection => {
                *spring += rate * dt;
                *spring -= n * spring.dot(&n);
            }
            Self::RotationKeepingLength => {
                let length_sq = spring.norm_squared();
                *spring -= n * spring.dot(&n);
                let projected_sq = spring.norm_squared();
                // A spring along n has no tangential direction to keep: it stays 0.
                if projected_sq > 0.0 {
                    *spring *= (length_sq / projected_sq).sqrt();
                }
                *spring += rate * dt;
            }
        }
    }
}
