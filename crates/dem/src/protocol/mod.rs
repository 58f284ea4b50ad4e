//! The oedometric protocol of thesis §4.2–4.3: stages as data, presets, and
//! the recorded curve.

pub mod chemical;
pub mod curve;
pub mod presets;
pub mod record;
pub mod run;
pub mod spec;

pub use run::{
    Diagnostics, Flow, Progress, ProtocolError, ProtocolJob, RunOptions, RunOutput, run,
};
