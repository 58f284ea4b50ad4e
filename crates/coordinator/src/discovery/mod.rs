//! Discovery on the coordinator (`/api/v1/discoveries`). [`plan`] checks a request and
//! runs the workflow over any simulator, [`variants`] maps each model variant to the
//! job a worker runs, [`joint`] joins a run's jobs over several targets; all three are
//! shared with the in-process `smectite discover`. [`task`] runs a discovery's workflow
//! on a blocking thread whose simulator turns each batch of runs into jobs and waits for
//! their results.

pub mod joint;
pub mod plan;
mod task;
pub mod variants;

pub(crate) use task::{carriers, resume_all, spawn};
