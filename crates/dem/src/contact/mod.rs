//! Contact laws (thesis §2.2; `mercurydpm-algorithms.md` §0–2).
//!
//! A contact is between P (the lower particle index) and I (the higher); the
//! unit normal points from I towards P and the overlap is `r_P + r_I - d`.
//! A law turns the pair's kinematics and its history into the force on P; the
//! engine applies the opposite force to I and the torques from the contact
//! point `c = x_P - (r_P - δ/2) n`.
//!
//! A [`ContactLaw`] is a normal force ([`LinearNormal`], Luding's
//! [`HystereticNormal`] or [`HertzNormal`]) plus optional [`SlidingFriction`],
//! rolling resistance ([`RollingResistance`], a spring, or
//! [`ConstantTorqueRolling`]) and [`AreaCohesion`]; [`ContactLaws`] picks one per species pair and
//! cluster membership. Every part validates its parameters when built or
//! deserialised. In campaign files a law reads, e.g.
//!
//! ```json
//! {"normal": {"type": "hysteretic", "k1": 1e3, "k2_max": 5e3, "kc": 1e3,
//!             "penetration_depth_max": 0.1, "damping": {"absolute": 0.02}},
//!  "sliding": {"stiffness": 286.0, "friction": 0.5},
//!  "rolling": {"stiffness": 286.0, "friction": 0.3},
//!  "spring_rotation": "first_order"}
//! ```
//!
//! and a plain-sphere law as LIGGGHTS writes it (`hooke/stiffness`,
//! `rolling_friction cdt`, `cohesion sjkr`)
//!
//! ```json
//! {"normal": {"type": "linear", "stiffness": 1e3,
//!             "damping": {"per_effective_mass": 3.7e6}},
//!  "sliding": {"stiffness": 500.0, "friction": 0.3},
//!  "rolling_torque": {"friction": 0.1}, "cohesion": {"energy_density": 1e5},
//!  "spring_rotation": "projection"}
//! ```
//!
//! and a table is a list of `{"species": [0, 0], "inter_cluster": law,
//! "intra_cluster": law}` entries (intra defaults to inter).

mod cohesion;
mod collision;
mod constant_torque;
mod coulomb;
mod damping;
pub(crate) mod error;
mod hertz;
mod hysteretic;
mod law;
mod linear;
mod rolling;
mod sliding;
mod spring;
mod table;

pub use cohesion::{AreaCohesion, CohesionParams};
pub use collision::{
    STEPS_PER_COLLISION, collision_time, damping_for_restitution, recommended_time_step,
    restitution, stiffness_and_damping,
};
pub use constant_torque::{ConstantTorqueParams, ConstantTorqueRolling};
pub use damping::Damping;
pub use error::LawError;
pub use hertz::{HertzNormal, HertzParams};
pub use hysteretic::{HystereticNormal, HystereticParams};
pub use law::{ContactLaw, NormalLaw};
pub use linear::{LinearNormal, LinearParams};
pub use rolling::{RollingParams, RollingResistance};
pub use sliding::{SlidingFriction, SlidingParams};
pub use spring::SpringRotation;
pub use table::{ContactLaws, PairLaw};

use crate::Vec3;
use serde::{Deserialize, Serialize};

/// Kinematics of one contact at the current step.
#[derive(Clone, Copy, Debug)]
pub struct PairKinematics {
    /// Overlap δ = r_P + r_I − d (> 0 for a contact).
    pub overlap: f64,
    /// Unit normal from I towards P.
    pub normal: Vec3,
    /// Centre distance d.
    pub distance: f64,
    /// Relative velocity of P with respect to I at the contact point.
    pub v_rel: Vec3,
    /// Relative velocity of the centres, v_P − v_I (rotates the tangential spring).
    pub v_centres: Vec3,
    /// Relative angular velocity ω_P − ω_I.
    pub w_rel: Vec3,
    /// Effective radius r_P r_I / (r_P + r_I).
    pub r_eff: f64,
    /// Effective mass m_P m_I / (m_P + m_I).
    pub m_eff: f64,
}

/// History a contact carries from step to step; forgotten when it opens.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ContactHistory {
    /// Maximum overlap reached (Luding's δ_max) over the law's fluid-limit
    /// overlap δ* (`HystereticNormal::max_overlap` gives it in metres), so a
    /// change of the penetration depth max carries every bond with it; 0
    /// for laws without plasticity.
    pub max_overlap: f64,
    /// Tangential (sliding) spring ξ.
    pub sliding_spring: Vec3,
    /// Rolling spring ξ_r.
    pub rolling_spring: Vec3,
}

/// What a law returns for one contact.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactForce {
    /// Force on P at the contact point (the force on I is its negative).
    pub force: Vec3,
    /// Torque on P besides that of `force` about P's centre (rolling resistance); −torque on I.
    pub torque: Vec3,
    /// Signed normal force, positive when repulsive.
    pub normal_force: f64,
    /// Elastic energy stored in the contact's springs.
    pub elastic_energy: f64,
}
