//! Viscous damping coefficients in either of the two usual conventions.

use super::error::{LawError, non_negative};
use serde::{Deserialize, Serialize};

/// A viscous damping coefficient: the dashpot force is `-c v` with `c` from here.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Damping {
    /// Absolute coefficient γ [kg/s] (thesis eq. 2.3, MercuryDPM).
    Absolute(f64),
    /// Coefficient per effective mass γ [1/s], so c = m_eff·γ (LAMMPS
    /// `gran/hooke`, LIGGGHTS without `absolute_damping`).
    PerEffectiveMass(f64),
}

impl Damping {
    /// No damping.
    pub const NONE: Self = Self::Absolute(0.0);

    /// Checks that the coefficient is finite and ≥ 0; `name` labels the error.
    pub(crate) fn validate(self, name: &'static str) -> Result<Self, LawError> {
        let value = match self {
            Self::Absolute(v) | Self::PerEffectiveMass(v) => v,
        };
        non_negative(name, value).map(|()| self)
    }

    /// The dashpot coefficient c [kg/s] for a contact of effective mass `m_eff`.
    #[inline]
    pub fn coefficient(self, m_eff: f64) -> f64 {
        match self {
            Self::Absolute(c) => c,
            Self::PerEffectiveMass(g) => m_eff * g,
        }
    }
}

impl Default for Damping {
    fn default() -> Self {
        Self::NONE
    }
}
