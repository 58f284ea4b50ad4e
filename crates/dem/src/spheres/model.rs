//! The plain-sphere contact law with the peers' parameters: LAMMPS
//! `gran/hooke/history` and `gran/hertz/history`, LIGGGHTS `hooke/stiffness`
//! (`absolute_damping off`) with `rolling_friction cdt` and `cohesion sjkr`.

use crate::contact::error::{non_negative, positive};
use crate::contact::{
    AreaCohesion, ConstantTorqueRolling, ContactLaw, Damping, HertzNormal, LawError, LinearNormal,
    SlidingFriction, SpringRotation,
};
use serde::{Deserialize, Serialize};

/// The normal force of the law.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NormalKind {
    /// f = k_n δ − m_eff γ_n v_n (LAMMPS `gran/hooke/history`, LIGGGHTS `hooke/stiffness`).
    #[default]
    Hooke,
    /// f = sqrt(δ R_eff)(k_n δ − m_eff γ_n v_n), tangential k_t sqrt(δ R_eff)
    /// (LAMMPS `gran/hertz/history`; k_n, k_t in N/m²).
    Hertz,
}

/// LIGGGHTS `rolling_friction cdt`: a torque μ_r k_n δ R_eff against the relative spin.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RollingCdt {
    /// Rolling friction coefficient μ_r ≥ 0 (`coefficientRollingFriction`); 0 is no torque.
    pub mu_r: f64,
}

/// LIGGGHTS `cohesion sjkr`: an attraction k_coh A while the spheres overlap.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CohesionSjkr {
    /// Cohesion energy density k_coh ≥ 0 [J/m³] (`cohesionEnergyDensity`); 0 is no cohesion.
    pub energy_density: f64,
}

/// The optional effects; each one's null value (0) switches it off.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Effects {
    /// Constant directional rolling torque.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rolling_cdt: Option<RollingCdt>,
    /// Area cohesion.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cohesion_sjkr: Option<CohesionSjkr>,
}

/// A plain-sphere model: the contact law's parameters and the time step,
/// by their calibration names.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereModel {
    /// The normal force.
    #[serde(default)]
    pub normal: NormalKind,
    /// Normal stiffness k_n [N/m for Hooke, N/m² for Hertz].
    pub kn: f64,
    /// Tangential stiffness k_t [same units as k_n].
    pub kt: f64,
    /// Normal damping per effective mass γ_n [1/s] (LAMMPS γ_n, LIGGGHTS `gamman`).
    pub gamma_n: f64,
    /// Sliding friction coefficient μ (0: frictionless).
    pub mu: f64,
    /// Time step [s].
    pub dt: f64,
    /// Verlet skin [m] (0.2 of the mean radius if absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub skin: Option<f64>,
    /// The effects.
    #[serde(default)]
    pub effects: Effects,
}

/// A parameter name or value [`SphereModel::set`] cannot take.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SphereParameterError {
    /// The name is not a calibration name of the model.
    #[error("parameter `{0}` is not one of the plain-sphere model's: expected one of {NAMES}")]
    Unknown(String),
    /// The name belongs to an effect the model does not list.
    #[error(
        "parameter `{name}` belongs to the effect `effects.{effect}`, which the model does not list"
    )]
    EffectOff {
        /// The name given.
        name: String,
        /// The effect it belongs to.
        effect: &'static str,
    },
}

const NAMES: &str = "kn, kt, gamma_n, mu, dt, mu_r (effects.rolling_cdt), cohesion_energy_density (effects.cohesion_sjkr)";

impl SphereModel {
    /// Sets one parameter by its calibration name: `kn`, `kt`, `gamma_n`,
    /// `mu`, `dt`, and the listed effects' `mu_r` and `cohesion_energy_density`.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), SphereParameterError> {
        let slot = match name {
            "kn" => &mut self.kn,
            "kt" => &mut self.kt,
            "gamma_n" => &mut self.gamma_n,
            "mu" => &mut self.mu,
            "dt" => &mut self.dt,
            "mu_r" => match &mut self.effects.rolling_cdt {
                Some(e) => &mut e.mu_r,
                None => return Err(effect_off(name, "rolling_cdt")),
            },
            "cohesion_energy_density" => match &mut self.effects.cohesion_sjkr {
                Some(e) => &mut e.energy_density,
                None => return Err(effect_off(name, "cohesion_sjkr")),
            },
            _ => return Err(SphereParameterError::Unknown(name.into())),
        };
        *slot = value;
        Ok(())
    }

    /// The contact law; an effect at its null value is left out (it costs
    /// nothing per contact). The tangential spring is projected onto the
    /// tangent plane each step, as both peers do.
    pub fn contact_law(&self) -> Result<ContactLaw, LawError> {
        let damping = Damping::PerEffectiveMass(self.gamma_n);
        let mut law = match self.normal {
            NormalKind::Hooke => ContactLaw::new(LinearNormal::new(self.kn, damping)?),
            NormalKind::Hertz => ContactLaw::new(HertzNormal::new(self.kn, damping)?),
        }
        .with_spring_rotation(SpringRotation::Projection);
        non_negative("mu", self.mu)?;
        if self.mu > 0.0 {
            law = law.with_sliding(SlidingFriction::new(self.kt, Damping::NONE, self.mu)?);
        }
        if let Some(RollingCdt { mu_r }) = self.effects.rolling_cdt {
            non_negative("effects.rolling_cdt.mu_r", mu_r)?;
            if mu_r > 0.0 {
                law = law.with_rolling_torque(ConstantTorqueRolling::new(mu_r)?);
            }
        }
        if let Some(CohesionSjkr { energy_density }) = self.effects.cohesion_sjkr {
            non_negative("effects.cohesion_sjkr.energy_density", energy_density)?;
            if energy_density > 0.0 {
                law = law.with_cohesion(AreaCohesion::new(energy_density)?);
            }
        }
        positive("dt", self.dt)?;
        if let Some(skin) = self.skin {
            positive("skin", skin)?;
        }
        Ok(law)
    }
}

fn effect_off(name: &str, effect: &'static str) -> SphereParameterError {
    SphereParameterError::EffectOff {
        name: name.into(),
        effect,
    }
}
