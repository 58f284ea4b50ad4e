//! A stage whose stress threshold cannot be reached within its step limit,
//! refused before the run from the data file and the protocol alone.
//!
//! A bound that is never wrong: spheres at rest (no velocities in the data
//! file) that do not touch feel no force, and the box's strain remaps their
//! positions affinely without moving them, so until two of them touch the
//! stress is exactly zero. Under per-axis length factors f_a a pair's
//! distance is at least min_a f_a times its distance in the file, so no
//! pair touches while min_a f_a exceeds the [`touching_factor`]. A stage
//! whose every stop condition asks a stress to rise above zero, and whose
//! step limit cannot bring the box that far, is refused. (A solid-fraction
//! bound, "the strain cannot bring the gas to jamming", is not used: under
//! fast compression a gas of these spheres carried 1e5 Pa at φ ≈ 0.5, below
//! random loose packing, by the dynamics alone.) Stages after one that can
//! bring spheres into contact, or after a servo, are left to the run.

use crate::Vec3;
use crate::io::lammps_data::DataFile;
use crate::protocol::spec::{AxisDrive, Protocol, SpecError, StopCondition};

/// Spheres above which the pair search (all pairs) is skipped.
pub const MAX_CHECKED_SPHERES: usize = 10_000;

/// The largest (r_i + r_j)/d_ij over pairs at minimum-image distance d_ij:
/// the length factor at which the first pair could touch (≥ 1 if some
/// already do). None for spheres in motion, too many to check, or fewer than two.
pub fn touching_factor(data: &DataFile) -> Option<f64> {
    let atoms = &data.atoms;
    let at_rest = atoms
        .iter()
        .all(|a| a.velocity == Vec3::zeros() && a.angular_velocity == Vec3::zeros());
    if !at_rest || atoms.len() < 2 || atoms.len() > MAX_CHECKED_SPHERES {
        return None;
    }
    let lengths = data.periodic_box.lengths;
    let mut factor = 0.0f64;
    for (i, a) in atoms.iter().enumerate() {
        for b in &atoms[i + 1..] {
            let mut d = b.position - a.position;
            for k in 0..3 {
                d[k] -= lengths[k] * (d[k] / lengths[k]).round();
            }
            factor = factor.max((a.radius + b.radius) / d.norm());
        }
    }
    Some(factor)
}

/// The smallest factor an axis's length takes over steps 1..=n of `drive`
/// (none for a servo, whose strain is not known).
fn smallest_length_factor(drive: &AxisDrive, n: u64) -> Option<f64> {
    let at = |k: f64| match *drive {
        AxisDrive::Fixed => Some(1.0),
        AxisDrive::StrainPerStep(r) => Some((1.0 + r).powf(k)),
        AxisDrive::EngineeringStrainPerStep(r) => Some(1.0 + r * k),
        AxisDrive::StressServo { .. } | AxisDrive::HoldStress { .. } => None,
    };
    Some(at(1.0)?.min(at(n as f64)?))
}

/// Refuses the first stage of `protocol` whose threshold cannot be reached
/// from `data` (see the module documentation), naming its `max_steps`.
pub fn check_reachable(data: &DataFile, protocol: &Protocol) -> Result<(), SpecError> {
    let Some(touch) = touching_factor(data) else {
        return Ok(());
    };
    // The smallest length factor each axis can have reached, from the file's box.
    let mut smallest = [1.0f64; 3];
    for (i, stage) in protocol.stages.iter().enumerate() {
        for (a, drive) in stage.axes.iter().enumerate() {
            let Some(f) = smallest_length_factor(drive, stage.max_steps) else {
                return Ok(());
            };
            smallest[a] *= f.min(1.0);
        }
        let reach = smallest.iter().copied().fold(f64::INFINITY, f64::min);
        if reach <= touch {
            return Ok(());
        }
        let unreachable = stage
            .until
            .iter()
            .all(|c| matches!(*c, StopCondition::StressAtLeast { pa, .. } if pa > 0.0));
        if unreachable {
            return Err(SpecError::Invalid {
                field: format!("stages[{i}].max_steps"),
                expected: "enough steps for the box's strain to let spheres touch before a stress threshold (spheres at rest that do not touch carry no stress)",
                got: format!(
                    "{} (the box's smallest length factor by then is {reach:.3}; the first spheres touch at {touch:.3})",
                    stage.max_steps
                ),
            });
        }
    }
    Ok(())
}
