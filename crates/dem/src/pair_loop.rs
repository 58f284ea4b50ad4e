//! The pair loops of a force evaluation, each compiled for the CPU's best
//! instruction set (`crate::cpu`).

use crate::Vec3;
use crate::contact::ContactHistory;
use crate::cpu::with_best_features;
use crate::forces::{PairConstants, PairInputs, PairOutput, PairTorques, pair_force};
use crate::law::ContactModel;
use crate::neighbour::Pair;

/// Per-pair data of the list, aligned with its pairs.
pub(crate) struct PairSlices<'a> {
    pub pairs: &'a [Pair],
    pub constants: &'a [PairConstants],
    pub history: &'a mut [ContactHistory],
    pub outputs: &'a mut [PairOutput],
}

/// Evaluates every pair and sums the contact forces and torques into `force`
/// and `torque` (set to zero first). Pairs are sorted by P: P's share of a
/// row is summed apart and added at the row's end, as `Incidence::gather` does.
pub(crate) fn summed<L: ContactModel>(
    laws: &L,
    input: &PairInputs<'_>,
    data: PairSlices<'_>,
    force: &mut [Vec3],
    torque: &mut [Vec3],
) {
    with_best_features!(summed_avx2, summed_body(laws, input, data, force, torque))
}

#[inline(always)]
fn summed_body<L: ContactModel>(
    laws: &L,
    input: &PairInputs<'_>,
    data: PairSlices<'_>,
    force: &mut [Vec3],
    torque: &mut [Vec3],
) {
    force.iter_mut().for_each(|f| *f = Vec3::zeros());
    torque.iter_mut().for_each(|t| *t = Vec3::zeros());
    let (mut row, mut row_force, mut row_torque) = (0, Vec3::zeros(), Vec3::zeros());
    let PairSlices {
        pairs,
        constants,
        history,
        outputs,
    } = data;
    let per_pair = pairs.iter().zip(constants).zip(history).zip(outputs);
    for (((pair, constants), history), output) in per_pair {
        let a = pair.p as usize;
        if a != row {
            force[row] += row_force;
            torque[row] += row_torque;
            (row, row_force, row_torque) = (a, Vec3::zeros(), Vec3::zeros());
        }
        if let Some([tp, ti]) = pair_force(laws, input, pair, constants, history, output) {
            let b = pair.i as usize;
            row_force += output.force;
            row_torque += tp;
            force[b] -= output.force;
            torque[b] += ti;
        }
    }
    if !pairs.is_empty() {
        force[row] += row_force;
        torque[row] += row_torque;
    }
}

/// Evaluates every pair, leaving each pair's torques in its slot of
/// `torques` (the force is in its output); particles sum them afterwards.
pub(crate) fn slotted<L: ContactModel>(
    laws: &L,
    input: &PairInputs<'_>,
    data: PairSlices<'_>,
    torques: &mut [PairTorques],
) {
    with_best_features!(slotted_avx2, slotted_body(laws, input, data, torques))
}

#[inline(always)]
fn slotted_body<L: ContactModel>(
    laws: &L,
    input: &PairInputs<'_>,
    data: PairSlices<'_>,
    torques: &mut [PairTorques],
) {
    let PairSlices {
        pairs,
        constants,
        history,
        outputs,
    } = data;
    let per_pair = pairs.iter().zip(constants).zip(history).zip(outputs);
    for ((((pair, constants), history), output), torque) in per_pair.zip(torques) {
        if let Some(t) = pair_force(laws, input, pair, constants, history, output) {
            *torque = t;
        }
    }
}
