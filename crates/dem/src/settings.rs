//! Run settings: time step, gravity, neighbour skin, threads, damping.

use crate::Vec3;
use crate::error::{DemError, require};
use serde::{Deserialize, Serialize};

/// How a simulation steps.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    /// Time step [s]; take it from the laws' collision time (t_c/50).
    pub dt: f64,
    /// Gravitational acceleration [m/s²], applied to non-fixed particles.
    pub gravity: Vec3,
    /// Verlet skin [m]: pairs closer than r_P + r_I + skin are listed.
    pub skin: f64,
    /// Worker threads for the force computation (1 = no pool). Results do not depend on it.
    pub threads: usize,
    /// Factor applied to every non-fixed particle's translational velocity
    /// each step after the forces (MercuryDPM's cluster damping α_v); 1 = none.
    pub velocity_damping: f64,
}

impl Settings {
    /// Settings with time step `dt` and skin `skin`, no gravity, one thread, no damping.
    pub fn new(dt: f64, skin: f64) -> Self {
        Self {
            dt,
            gravity: Vec3::zeros(),
            skin,
            threads: 1,
            velocity_damping: 1.0,
        }
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<(), DemError> {
        require(
            || "settings.dt".into(),
            self.dt,
            "a finite number > 0",
            |v| v.is_finite() && *v > 0.0,
        )?;
        require(
            || "settings.skin".into(),
            self.skin,
            "a finite number > 0",
            |v| v.is_finite() && *v > 0.0,
        )?;
        require(
            || "settings.gravity".into(),
            self.gravity,
            "finite",
            |g| g.iter().all(|c| c.is_finite()),
        )?;
        require(
            || "settings.threads".into(),
            self.threads,
            "at least 1",
            |t| *t >= 1,
        )?;
        require(
            || "settings.velocity_damping".into(),
            self.velocity_damping,
            "a number in [0, 1]",
            |a| (0.0..=1.0).contains(a),
        )?;
        Ok(())
    }
}
