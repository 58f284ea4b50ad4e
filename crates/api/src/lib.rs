//! Request and response types shared by the coordinator, the worker and the
//! command line: the JSON contract of `/api/v1`. Serde types only, no I/O.
//!
//! Timestamps are Unix seconds (`f64`, UTC). Identifiers are `i64`, as SQLite
//! stores them. Every error response has the body [`ErrorBody`].

mod campaigns;
mod discoveries;
pub mod limits;
mod model;
mod monitor;
mod reads;
mod spheres;
mod targets;
mod template;
mod whole;
mod workers;

pub use campaigns::*;
pub use discoveries::*;
pub use model::*;
pub use monitor::*;
pub use reads::*;
pub use spheres::*;
pub use targets::*;
pub use template::*;
pub use whole::whole_number;
pub use workers::*;

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// The body of every 4xx/5xx response.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ErrorBody {
    /// What was wrong, naming the field and what was expected.
    pub error: String,
}

/// `GET /healthz`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Health {
    /// `"ok"` when the database answers.
    pub status: String,
}

/// The path prefix of every versioned endpoint.
pub const API_PREFIX: &str = "/api/v1";
