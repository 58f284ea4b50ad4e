//! The soft-sphere DEM engine: particles, contact laws, a deforming periodic
//! box, neighbour search, integration and measures. SI units throughout.

pub mod analysis;
pub mod cluster;
pub mod contact;
mod cpu;
pub mod domain;
pub mod error;
mod forces;
pub mod io;
pub mod law;
pub mod measures;
pub mod neighbour;
mod pair_loop;
mod parallel;
pub mod particles;
pub mod peers;
pub mod protocol;
pub mod sample;
pub mod settings;
pub mod simulation;
pub mod spheres;

pub use domain::{AxisControl, Domain, PeriodicBox};
pub use error::DemError;
pub use law::{ContactModel, PairClass};
pub use measures::{BoxMeasures, Contact, Measures};
pub use particles::{NO_CLUSTER, Particles};
pub use settings::Settings;
pub use simulation::{Simulation, State};

/// The vector type of the engine.
pub type Vec3 = nalgebra::Vector3<f64>;
