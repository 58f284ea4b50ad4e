//! Plain spheres as LAMMPS and LIGGGHTS decks run them: the sample read
//! from a LAMMPS data file (radii and densities from the file), one contact
//! law written with the peers' parameters and effects ([`SphereModel`]),
//! and a protocol of strain-controlled stages switched by stress thresholds.

mod job;
mod model;
pub mod reach;

pub use job::{SphereJob, run, run_data};
pub use model::{CohesionSjkr, Effects, NormalKind, RollingCdt, SphereModel, SphereParameterError};
