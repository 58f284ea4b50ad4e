//! Clusters of glued spheres, the clay aggregates of thesis chapter 3.

pub mod compression;
pub mod generate;
pub mod geometry;
pub mod relations;
