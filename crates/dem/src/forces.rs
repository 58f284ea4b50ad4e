//! Contact forces. On one thread a loop over the pairs adds each force to
//! its two particles; on several, each pair's force goes into its own slot and
//! every particle then sums its pairs' slots. Both add the same terms in the
//! same order and grouping, so any thread count gives the same bits.

use crate::Vec3;
use crate::contact::{ContactHistory, PairKinematics};
use crate::law::{ContactModel, PairClass};
use crate::neighbour::Pair;
use crate::particles::NO_CLUSTER;
use serde::{Deserialize, Serialize};

/// What one pair contributed at the last force evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub(crate) struct PairOutput {
    /// Force on P (−force on I) [N].
    pub force: Vec3,
    /// Signed normal force the law returned, positive when repulsive [N]:
    /// with the history it gives the contact's elastic energy when measured.
    /// Restart files written before it existed read as 0, so a measure taken
    /// before their first step counts only the normal springs' energy.
    #[serde(default)]
    pub normal_force: f64,
    /// The pair overlapped (δ > 0).
    pub in_contact: bool,
}

/// Torques of one contact on P and on I [N m].
pub(crate) type PairTorques = [Vec3; 2];

/// Per-pair quantities that only change with the list or the particles.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PairConstants {
    /// Radii of P and I [m].
    pub radius: [f64; 2],
    /// Effective radius r_P r_I/(r_P + r_I) [m].
    pub r_eff: f64,
    /// Effective mass [kg], or 0 if both particles are fixed.
    pub m_eff: f64,
    /// Which law applies.
    pub class: PairClass,
    /// Index of the pair's periodic image in [`PairInputs::offsets`].
    pub image: u8,
}

/// The constants of every pair into `out`, from particle data and inverse masses (0 = fixed).
pub(crate) fn pair_constants(
    pairs: &[Pair],
    radius: &[f64],
    inv_mass: &[f64],
    species: &[u16],
    cluster: &[u32],
    out: &mut Vec<PairConstants>,
) {
    out.clear();
    out.extend(pairs.iter().map(|pair| {
        let (p, i) = (pair.p as usize, pair.i as usize);
        let (rp, ri) = (radius[p], radius[i]);
        let inv = inv_mass[p] + inv_mass[i];
        PairConstants {
            radius: [rp, ri],
            r_eff: rp * ri / (rp + ri),
            m_eff: if inv == 0.0 { 0.0 } else { 1.0 / inv },
            class: PairClass {
                species_p: species[p],
                species_i: species[i],
                same_cluster: cluster[p] == cluster[i] && cluster[p] != NO_CLUSTER,
            },
            image: image_index(pair.image) as u8,
        }
    }));
}

/// Read-only particle data the pair kernel needs.
pub(crate) struct PairInputs<'a> {
    pub position: &'a [Vec3],
    pub velocity: &'a [Vec3],
    pub angular_velocity: &'a [Vec3],
    pub radius: &'a [f64],
    /// The 27 periodic image offsets image ∘ L (zero in open space).
    pub offsets: [Vec3; 27],
    pub dt: f64,
}

impl PairInputs<'_> {
    /// Separation x_P − x_I of a listed pair (through its periodic image).
    #[inline]
    pub(crate) fn branch(&self, pair: &Pair) -> Vec3 {
        self.branch_through(pair, image_index(pair.image))
    }

    #[inline(always)]
    fn branch_through(&self, pair: &Pair, image: usize) -> Vec3 {
        self.position[pair.p as usize] - self.position[pair.i as usize] + self.offsets[image]
    }

    /// Separation x_P − x_I, its squared length and r_P + r_I: the contact
    /// test of [`pair_force`], shared so that a measured overlap has its bits.
    #[inline(always)]
    fn separation(&self, pair: &Pair, constants: &PairConstants) -> (Vec3, f64, f64) {
        let d = self.branch_through(pair, constants.image as usize);
        let [rp, ri] = constants.radius;
        (d, d.norm_squared(), rp + ri)
    }

    /// Overlap δ = r_P + r_I − |x_P − x_I| of a listed pair, as [`pair_force`] computes it.
    #[inline]
    pub(crate) fn overlap(&self, pair: &Pair, constants: &PairConstants) -> f64 {
        let (_, dist_sq, sum) = self.separation(pair, constants);
        sum - dist_sq.sqrt()
    }
}

/// The offsets image ∘ L of the 27 images, indexed by [`image_index`].
pub(crate) fn image_offsets(lengths: Vec3) -> [Vec3; 27] {
    let mut out = [Vec3::zeros(); 27];
    for (k, o) in out.iter_mut().enumerate() {
        let image = Vec3::new(
            (k % 3) as f64 - 1.0,
            (k / 3 % 3) as f64 - 1.0,
            (k / 9) as f64 - 1.0,
        );
        *o = image.component_mul(&lengths);
    }
    out
}

/// Index 0..27 of an image with components in {−1, 0, 1}.
#[inline]
fn image_index(image: [i8; 3]) -> usize {
    ((image[0] + 1) + 3 * (image[1] + 1) + 9 * (image[2] + 1)) as usize
}

/// Evaluates one pair: the law if it overlaps (MercuryDPM contact point
/// c = x_P − (r_P − δ/2) n), writing `output` and returning the torques;
/// else clears the pair (a contact that opens is forgotten). A pair that
/// was not in contact already holds the cleared values, so it is not written.
/// Inlined into the pair loops: most pairs are out of contact and leave early.
#[inline(always)]
pub(crate) fn pair_force<L: ContactModel>(
    laws: &L,
    input: &PairInputs<'_>,
    pair: &Pair,
    constants: &PairConstants,
    history: &mut ContactHistory,
    output: &mut PairOutput,
) -> Option<PairTorques> {
    let (p, i) = (pair.p as usize, pair.i as usize);
    let (d, dist_sq, sum) = input.separation(pair, constants);
    if dist_sq >= sum * sum {
        if output.in_contact {
            *history = ContactHistory::default();
            *output = PairOutput::default();
        }
        return None;
    }
    if constants.m_eff == 0.0 {
        // Two fixed particles: nothing can move, no force is exerted.
        *output = PairOutput {
            in_contact: true,
            ..PairOutput::default()
        };
        return Some([Vec3::zeros(); 2]);
    }
    let distance = dist_sq.sqrt();
    let normal = d * (1.0 / distance);
    let overlap = sum - distance;
    let [rp, ri] = constants.radius;
    let arm_p = rp - 0.5 * overlap;
    let arm_i = ri - 0.5 * overlap;
    let (wp, wi) = (input.angular_velocity[p], input.angular_velocity[i]);
    let v_centres = input.velocity[p] - input.velocity[i];
    // c − x_P = −arm_p n and c − x_I = arm_i n.
    let v_rel = v_centres - wp.cross(&normal) * arm_p - wi.cross(&normal) * arm_i;
    let kin = PairKinematics {
        overlap,
        normal,
        distance,
        v_rel,
        v_centres,
        w_rel: wp - wi,
        r_eff: constants.r_eff,
        m_eff: constants.m_eff,
    };
    let out = laws.contact_force(constants.class, &kin, history, input.dt);
    *output = PairOutput {
        force: out.force,
        normal_force: out.normal_force,
        in_contact: true,
    };
    let moment = normal.cross(&out.force);
    Some([out.torque - moment * arm_p, -out.torque - moment * arm_i])
}

/// Elastic energy of a pair at the last evaluation: the law's, from the
/// overlap, normal force and history that [`pair_force`] left; 0 out of
/// contact and between two fixed particles (no law acts there).
pub(crate) fn pair_elastic_energy<L: ContactModel>(
    laws: &L,
    input: &PairInputs<'_>,
    pair: &Pair,
    constants: &PairConstants,
    history: &ContactHistory,
    output: &PairOutput,
) -> f64 {
    if !output.in_contact || constants.m_eff == 0.0 {
        return 0.0;
    }
    let overlap = input.overlap(pair, constants);
    laws.elastic_energy(
        constants.class,
        overlap,
        constants.r_eff,
        output.normal_force,
        history,
    )
}

/// For each particle, the pairs it belongs to, in increasing pair order:
/// entry `pair << 1 | role` with role 0 for P and 1 for I.
#[derive(Clone, Debug, Default)]
pub(crate) struct Incidence {
    start: Vec<u32>,
    entries: Vec<u32>,
}

impl Incidence {
    /// Becomes the incidence of `pairs` over `n` particles, reusing its buffers.
    pub(crate) fn rebuild(&mut self, pairs: &[Pair], n: usize) {
        let start = &mut self.start;
        start.clear();
        start.resize(n + 1, 0);
        for pair in pairs {
            start[pair.p as usize + 1] += 1;
            start[pair.i as usize + 1] += 1;
        }
        for k in 0..n {
            start[k + 1] += start[k];
        }
        self.entries.clear();
        self.entries.resize(start[n] as usize, 0);
        // Fill each particle's range from its end, walking the pairs backwards,
        // so that the entries end up in increasing pair order.
        let mut end: Vec<u32> = start[1..].to_vec();
        for (k, pair) in pairs.iter().enumerate().rev() {
            for (particle, role) in [(pair.i as usize, 1u32), (pair.p as usize, 0u32)] {
                end[particle] -= 1;
                self.entries[end[particle] as usize] = (k as u32) << 1 | role;
            }
        }
    }

    /// Sum of the contact forces and torques on `particle`, in the order of
    /// the sequential pair loop: its pairs as I one by one in pair order (all
    /// come before its own row), plus the sum of its row, where it is P.
    #[inline]
    pub(crate) fn gather(
        &self,
        particle: usize,
        outputs: &[PairOutput],
        torques: &[PairTorques],
    ) -> (Vec3, Vec3) {
        let (mut force_i, mut torque_i) = (Vec3::zeros(), Vec3::zeros());
        let (mut force_p, mut torque_p) = (Vec3::zeros(), Vec3::zeros());
        let range = self.start[particle] as usize..self.start[particle + 1] as usize;
        for &entry in &self.entries[range] {
            let k = (entry >> 1) as usize;
            if !outputs[k].in_contact {
                continue;
            }
            if entry & 1 == 0 {
                force_p += outputs[k].force;
                torque_p += torques[k][0];
            } else {
                force_i -= outputs[k].force;
                torque_i += torques[k][1];
            }
        }
        (force_i + force_p, torque_i + torque_p)
    }
}
