//! The oedometric protocol of thesis §4.2–4.3: stages as data, presets, and
//! the recorded curve.

pub mod curve;
pub mod presets;
pub mod spec;
