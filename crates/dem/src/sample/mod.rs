//! Samples of thesis chapter 4: model parameters, contact-law tables and
//! the assembly of a periodic gas of aggregates.

pub mod assemble;
pub mod laws;
pub mod layout;
pub mod parameters;
mod spec;

pub use spec::SampleSpec;
