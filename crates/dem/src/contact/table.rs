//! The table of contact laws by species pair and cluster membership.

use super::error::LawError;
use super::law::ContactLaw;
use serde::{Deserialize, Serialize};

/// The laws of one unordered species pair, as written in campaign files.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PairLaw {
    /// The two species, in either order.
    pub species: [u16; 2],
    /// The law between particles of different clusters (or not in a cluster).
    pub inter_cluster: ContactLaw,
    /// The law between particles of the same cluster (`inter_cluster` if absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub intra_cluster: Option<ContactLaw>,
}

/// Contact laws for every unordered pair of species `0..species_count`,
/// each with an intra-cluster and an inter-cluster law.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "Vec<PairLaw>", into = "Vec<PairLaw>")]
pub struct ContactLaws {
    species_count: u16,
    /// Two laws (inter, intra) per pair lo ≤ hi, at 2·(hi(hi+1)/2 + lo).
    laws: Vec<ContactLaw>,
}

impl ContactLaws {
    /// One species and one law for every contact.
    pub fn uniform(law: ContactLaw) -> Self {
        Self {
            species_count: 1,
            laws: vec![law, law],
        }
    }

    /// One species, with different laws inside and between clusters.
    pub fn clustered(inter_cluster: ContactLaw, intra_cluster: ContactLaw) -> Self {
        Self {
            species_count: 1,
            laws: vec![inter_cluster, intra_cluster],
        }
    }

    /// A table from the laws of species pairs: the species are `0..=max`
    /// and every unordered pair must appear exactly once.
    pub fn from_pairs(pairs: Vec<PairLaw>) -> Result<Self, LawError> {
        let max = pairs
            .iter()
            .flat_map(|p| p.species)
            .max()
            .ok_or(LawError::MissingPair { species: [0, 0] })?;
        let species_count = max.checked_add(1).ok_or(LawError::Parameter {
            name: "species",
            expected: "a species id < 65535",
            value: f64::from(max),
        })?;
        let mut slots: Vec<Option<(ContactLaw, ContactLaw)>> =
            vec![None; pair_count(species_count)];
        for pair in pairs {
            let [a, b] = pair.species;
            let slot = &mut slots[pair_index(a, b)];
            if slot.is_some() {
                return Err(LawError::DuplicatePair {
                    species: [a.min(b), a.max(b)],
                });
            }
            *slot = Some((
                pair.inter_cluster,
                pair.intra_cluster.unwrap_or(pair.inter_cluster),
            ));
        }
        let mut laws = Vec::with_capacity(2 * slots.len());
        for hi in 0..species_count {
            for lo in 0..=hi {
                let (inter, intra) =
                    slots[pair_index(lo, hi)].ok_or(LawError::MissingPair { species: [lo, hi] })?;
                laws.extend([inter, intra]);
            }
        }
        Ok(Self {
            species_count,
            laws,
        })
    }

    /// The number of species.
    pub fn species_count(&self) -> u16 {
        self.species_count
    }

    /// The law between a particle of species `species_p` and one of species
    /// `species_i`, in the same cluster or not. Panics on an unknown species.
    #[inline]
    pub fn law(&self, species_p: u16, species_i: u16, same_cluster: bool) -> &ContactLaw {
        let index = 2 * pair_index(species_p, species_i) + usize::from(same_cluster);
        self.laws
            .get(index)
            .unwrap_or_else(|| unknown_species(species_p, species_i, self.species_count))
    }

    /// Mutable access to one law, e.g. to ramp a parameter at run time.
    /// Panics on an unknown species.
    pub fn law_mut(
        &mut self,
        species_p: u16,
        species_i: u16,
        same_cluster: bool,
    ) -> &mut ContactLaw {
        let index = 2 * pair_index(species_p, species_i) + usize::from(same_cluster);
        let count = self.species_count;
        self.laws
            .get_mut(index)
            .unwrap_or_else(|| unknown_species(species_p, species_i, count))
    }

    /// Every law with its species pair (lo ≤ hi) and whether it is the intra-cluster one.
    pub fn iter_mut(&mut self) -> impl Iterator<Item = ([u16; 2], bool, &mut ContactLaw)> {
        let keys = (0..self.species_count)
            .flat_map(|hi| (0..=hi).flat_map(move |lo| [([lo, hi], false), ([lo, hi], true)]));
        keys.zip(self.laws.iter_mut())
            .map(|((pair, intra), law)| (pair, intra, law))
    }

    /// Sets the penetration depth max φ of every intra-cluster law (chemical
    /// loading). All of them must be hysteretic; nothing changes on an error.
    pub fn set_intra_cluster_penetration_depth_max(&mut self, phi: f64) -> Result<(), LawError> {
        let mut updated = self.clone();
        for (_, intra, law) in updated.iter_mut() {
            if intra {
                law.set_penetration_depth_max(phi)?;
            }
        }
        *self = updated;
        Ok(())
    }
}

impl TryFrom<Vec<PairLaw>> for ContactLaws {
    type Error = LawError;

    fn try_from(pairs: Vec<PairLaw>) -> Result<Self, LawError> {
        Self::from_pairs(pairs)
    }
}

impl From<ContactLaws> for Vec<PairLaw> {
    fn from(table: ContactLaws) -> Self {
        let mut laws = table.laws.chunks_exact(2);
        (0..table.species_count)
            .flat_map(|hi| (0..=hi).map(move |lo| [lo, hi]))
            .zip(laws.by_ref())
            .map(|(species, pair)| PairLaw {
                species,
                inter_cluster: pair[0],
                intra_cluster: (pair[1] != pair[0]).then_some(pair[1]),
            })
            .collect()
    }
}

/// Position of the unordered pair {a, b} in the triangular layout.
#[inline]
fn pair_index(a: u16, b: u16) -> usize {
    let (lo, hi) = (usize::from(a.min(b)), usize::from(a.max(b)));
    hi * (hi + 1) / 2 + lo
}

/// Number of unordered pairs of `n` species.
fn pair_count(n: u16) -> usize {
    usize::from(n) * (usize::from(n) + 1) / 2
}

#[cold]
fn unknown_species(a: u16, b: u16, count: u16) -> ! {
    panic!("contact law table: species pair ({a}, {b}) is unknown, species must be < {count}")
}
