//! The integration tests of the engine, contact laws, samples and protocols: one test binary, so that the
//! dependencies are linked once rather than once per file (`cargo test --test
//! dem NAME` runs one module's tests).

mod contact_support;
mod engine_support;
mod protocol_support;

mod analysis_chemical;
mod cluster_compression;
mod cluster_fluid_change;
mod cluster_generation;
mod contact_collision;
mod contact_effects;
mod contact_friction;
mod contact_hysteretic;
mod contact_inter_aggregate;
mod contact_linear;
mod contact_table;
mod engine_agreement;
mod engine_determinism;
mod engine_files;
mod engine_neighbours;
mod engine_particles;
mod engine_periodic;
mod engine_stress;
mod mercurydpm_reference;
mod protocol_adaptive;
mod protocol_chemical;
mod protocol_chemical_file;
mod protocol_cluster_recovery;
mod protocol_files;
mod protocol_oedometer;
mod spheres_model;
mod stiffness_scaling;
