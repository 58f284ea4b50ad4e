//! Quasi-static measures of a packing (thesis eqs. 3.5 and §3.2.2).

use crate::Vec3;
use crate::contact::ContactHistory;
use crate::forces::pair_elastic_energy;
use crate::law::ContactModel;
use crate::simulation::Simulation;
use nalgebra::Matrix3;
use serde::{Deserialize, Serialize};

/// Measures of the whole system at the last force evaluation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Measures {
    /// Contacts (pairs with overlap > 0).
    pub contacts: usize,
    /// Mean coordination number Z = 2·contacts/N.
    pub coordination_number: f64,
    /// Translational kinetic energy K = Σ ½ m v² [J].
    pub kinetic_energy: f64,
    /// Rotational kinetic energy Σ ½ I ω² [J].
    pub rotational_energy: f64,
    /// Elastic energy U stored in the contacts, as the laws report it [J].
    pub elastic_energy: f64,
    /// K/U (thesis §3.2.2: below 1e-5 for a quasi-static run); +∞ if U = 0.
    pub energy_ratio: f64,
    /// The box measures, in a periodic box.
    pub periodic: Option<BoxMeasures>,
}

/// Measures that need the box volume.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BoxMeasures {
    /// Box volume V [m³].
    pub volume: f64,
    /// Solids volume V_s = Σ 4/3 π r³ [m³].
    pub solids_volume: f64,
    /// Void ratio e = (V − V_s)/V_s.
    pub void_ratio: f64,
    /// Contact stress σ_ij = (1/V) Σ_c f_i l_j (eq. 3.5), f the force on P and
    /// l = x_P − x_I, so compression is positive [Pa].
    pub contact_stress: Matrix3<f64>,
    /// Kinetic stress (1/V)[Σ m v⊗v − (Σ m v)⊗(Σ m v)/Σ m], compression positive [Pa].
    pub kinetic_stress: Matrix3<f64>,
    /// Inertia number I = 2 r̄ |ε̇| / sqrt(σ_aa/ρ) for the side a strained
    /// fastest in the last step (ε̇ its strain per step over dt), r̄ the mean
    /// radius and ρ the mean particle density (§3.2.2); 0 without strain,
    /// +∞ if σ_aa ≤ 0 while straining.
    pub inertia_number: f64,
}

/// One contact of the last force evaluation.
#[derive(Clone, Copy, Debug)]
pub struct Contact<'a> {
    /// Index of P (the lower index).
    pub p: usize,
    /// Index of I.
    pub i: usize,
    /// Overlap δ = r_P + r_I − |l| [m].
    pub overlap: f64,
    /// Branch vector l = x_P − x_I through the periodic image [m].
    pub branch: Vec3,
    /// Force on P [N] (the force on I is its negative).
    pub force: Vec3,
    /// Elastic energy of the contact [J].
    pub elastic_energy: f64,
    /// The contact's history.
    pub history: &'a ContactHistory,
}

impl<L: ContactModel> Simulation<L> {
    /// The contacts of the last force evaluation, in pair order.
    pub fn contacts(&self) -> impl Iterator<Item = Contact<'_>> + '_ {
        let input = self.pair_inputs();
        let list = &self.state.neighbours;
        list.pairs()
            .iter()
            .zip(&self.constants)
            .zip(list.history())
            .zip(&self.state.outputs)
            .filter(|(_, out)| out.in_contact)
            .map(move |(((pair, constants), history), out)| {
                let branch = input.branch(pair);
                let (p, i) = (pair.p as usize, pair.i as usize);
                Contact {
                    p,
                    i,
                    overlap: input.radius[p] + input.radius[i] - branch.norm(),
                    branch,
                    force: out.force,
                    elastic_energy: pair_elastic_energy(
                        &self.laws, &input, pair, constants, history, out,
                    ),
                    history,
                }
            })
    }

    /// The measures at the last force evaluation.
    pub fn measures(&self) -> Measures {
        let p = &self.state.particles;
        let n = p.len();
        let (mut contacts, mut elastic_energy) = (0usize, 0.0);
        let input = self.pair_inputs();
        let list = &self.state.neighbours;
        let pairs = list.pairs().iter().zip(&self.constants).zip(list.history());
        for (((pair, constants), history), out) in pairs.zip(&self.state.outputs) {
            if out.in_contact {
                contacts += 1;
                elastic_energy +=
                    pair_elastic_energy(&self.laws, &input, pair, constants, history, out);
            }
        }
        let (mut kinetic_energy, mut rotational_energy) = (0.0, 0.0);
        for k in 0..n {
            kinetic_energy += 0.5 * p.mass[k] * p.velocity[k].norm_squared();
            rotational_energy += 0.5 * p.inertia[k] * p.angular_velocity[k].norm_squared();
        }
        let energy_ratio = if elastic_energy > 0.0 {
            kinetic_energy / elastic_energy
        } else {
            f64::INFINITY
        };
        let periodic = self.state.domain.periodic_box().map(|b| {
            let volume = b.volume();
            let solids_volume = p.solids_volume();
            let contact_stress = self.contact_stress_sum() / volume;
            BoxMeasures {
                volume,
                solids_volume,
                void_ratio: (volume - solids_volume) / solids_volume,
                contact_stress,
                kinetic_stress: self.kinetic_stress_sum() / volume,
                inertia_number: self.inertia_number(&contact_stress, solids_volume),
            }
        });
        Measures {
            contacts,
            coordination_number: if n > 0 {
                2.0 * contacts as f64 / n as f64
            } else {
                0.0
            },
            kinetic_energy,
            rotational_energy,
            elastic_energy,
            energy_ratio,
            periodic,
        }
    }

    /// I = 2 r̄ |ε̇| / sqrt(σ_aa/ρ) (thesis §3.2.2) for the fastest-strained side.
    fn inertia_number(&self, stress: &Matrix3<f64>, solids_volume: f64) -> f64 {
        let p = &self.state.particles;
        let strain = self.state.last_strain;
        let a = (0..3)
            .max_by(|&a, &b| strain[a].abs().total_cmp(&strain[b].abs()))
            .unwrap_or(2);
        let rate = strain[a].abs() / self.state.settings.dt;
        if rate == 0.0 {
            return 0.0;
        }
        if stress[(a, a)] <= 0.0 {
            return f64::INFINITY;
        }
        let mean_radius = p.radius.iter().sum::<f64>() / p.len() as f64;
        let density = p.mass.iter().sum::<f64>() / solids_volume;
        2.0 * mean_radius * rate / (stress[(a, a)] / density).sqrt()
    }
}
