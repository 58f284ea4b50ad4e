//! The soft-sphere DEM engine: particles, contact laws, a deforming periodic
//! box, neighbour search, integration and measures. SI units throughout.

pub mod cluster;
pub mod contact;
pub mod protocol;
pub mod sample;

/// The vector type of the engine.
pub type Vec3 = nalgebra::Vector3<f64>;
