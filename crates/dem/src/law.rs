//! What the engine asks of a contact-law table: the force of one contact.

use crate::contact::{ContactForce, ContactHistory, ContactLaws, PairKinematics};

/// Which law applies to a contact: the two species and whether both
/// particles belong to the same cluster (intra- and inter-cluster contacts
/// may use different laws, thesis §4.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PairClass {
    /// Species of P.
    pub species_p: u16,
    /// Species of I.
    pub species_i: u16,
    /// Both particles carry the same cluster id (other than `NO_CLUSTER`).
    pub same_cluster: bool,
}

/// A table of contact laws the engine can evaluate (`Send`, as a run executes
/// on a worker of its thread pool). Laws act only while the
/// overlap is positive: the engine calls them only then and forgets the
/// history when the contact opens.
pub trait ContactModel: Sync + Send {
    /// The force on P of one contact, updating its history; `dt` is the time
    /// step. The engine does not keep the result's `elastic_energy`: it asks
    /// [`ContactModel::elastic_energy`] when measures are taken.
    fn contact_force(
        &self,
        class: PairClass,
        kin: &PairKinematics,
        history: &mut ContactHistory,
        dt: f64,
    ) -> ContactForce;

    /// The elastic energy of a contact right after the `contact_force` call
    /// that left `history` and returned `normal_force` at `overlap` (effective
    /// radius `r_eff`): equal to that call's `elastic_energy`.
    fn elastic_energy(
        &self,
        class: PairClass,
        overlap: f64,
        r_eff: f64,
        normal_force: f64,
        history: &ContactHistory,
    ) -> f64;
}

impl ContactModel for ContactLaws {
    #[inline(always)]
    fn contact_force(
        &self,
        class: PairClass,
        kin: &PairKinematics,
        history: &mut ContactHistory,
        dt: f64,
    ) -> ContactForce {
        self.law(class.species_p, class.species_i, class.same_cluster)
            .force(kin, history, dt)
    }

    fn elastic_energy(
        &self,
        class: PairClass,
        overlap: f64,
        r_eff: f64,
        normal_force: f64,
        history: &ContactHistory,
    ) -> f64 {
        self.law(class.species_p, class.species_i, class.same_cluster)
            .elastic_energy(overlap, r_eff, normal_force, history)
    }
}
