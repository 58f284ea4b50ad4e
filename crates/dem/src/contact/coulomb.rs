//! The Coulomb cone shared by the sliding and rolling springs.

use crate::Vec3;

/// Spring-dashpot force `-k ξ - c v` limited by a Coulomb cone: above the
/// static limit it is scaled to the dynamic limit and the spring is reset to
/// match it, ξ = −(F + c v)/k (MercuryDPM §2.3/2.4, LAMMPS for c = 0).
/// `stiffness` must be > 0.
#[inline(always)]
pub(crate) fn limited_spring_force(
    spring: &mut Vec3,
    rate: Vec3,
    stiffness: f64,
    damping: f64,
    static_limit: f64,
    dynamic_limit: f64,
) -> Vec3 {
    let force = *spring * (-stiffness) - rate * damping;
    let magnitude_sq = force.norm_squared();
    // Whether a contact slides changes from contact to contact, so a branch
    // is often mispredicted: both outcomes are computed and one is selected.
    // A sticking force is scaled by exactly 1, which keeps its bits.
    let sliding = magnitude_sq > static_limit * static_limit;
    let scale = if sliding {
        dynamic_limit / magnitude_sq.sqrt()
    } else {
        1.0
    };
    let force = force * scale;
    let reset = -(force + rate * damping) / stiffness;
    *spring = if sliding { reset } else { *spring };
    force
}
