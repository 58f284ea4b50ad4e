//! Shared set-ups of the engine tests.

use smectite_dem::contact::{
    ContactForce, ContactHistory, ContactLaw, ContactLaws, Damping, LinearNormal, PairKinematics,
};
use smectite_dem::{ContactModel, PairClass, Particles, Vec3};

/// A law that never pushes: particles fly through each other, which lets a
/// test move them freely while the engine still tracks their contacts.
pub struct NoForce;

impl ContactModel for NoForce {
    fn contact_force(
        &self,
        _: PairClass,
        _: &PairKinematics,
        _: &mut ContactHistory,
        _: f64,
    ) -> ContactForce {
        ContactForce::default()
    }

    fn elastic_energy(&self, _: PairClass, _: f64, _: f64, _: f64, _: &ContactHistory) -> f64 {
        0.0
    }
}

/// An undamped, frictionless linear spring of stiffness `k` for every contact.
pub fn linear_spring(k: f64) -> ContactLaws {
    ContactLaws::uniform(ContactLaw::new(
        LinearNormal::new(k, Damping::NONE).expect("k > 0"),
    ))
}

/// Spheres of `density` at `positions` with `radii`, at rest.
pub fn spheres(positions: &[Vec3], radii: &[f64], density: f64) -> Particles {
    let mut p = Particles::new();
    for (x, r) in positions.iter().zip(radii) {
        p.push_sphere(*x, *r, density, 0);
    }
    p
}
