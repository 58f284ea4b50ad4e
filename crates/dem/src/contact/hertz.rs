//! Hertzian normal force with Mindlin's tangential scaling, as LAMMPS
//! `gran/hertz/history`: the linear spring-dashpot multiplied by
//! sqrt(δ R_eff), f = sqrt(δ R_eff) (k_n δ − c v_n), and the tangential
//! spring and dashpot multiplied by the same factor.

use super::damping::Damping;
use super::error::{LawError, positive};
use serde::{Deserialize, Serialize};

/// Parameters of the Hertzian law, as written in campaign files.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HertzParams {
    /// Normal stiffness k_n [N/m²]: f = k_n sqrt(R_eff) δ^{3/2} without damping.
    pub stiffness: f64,
    /// Normal viscous damping, scaled by sqrt(δ R_eff) (none if absent).
    #[serde(default)]
    pub damping: Damping,
}

/// The Hertzian normal law with validated parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "HertzParams", into = "HertzParams")]
pub struct HertzNormal {
    params: HertzParams,
}

impl HertzNormal {
    /// A law with stiffness k_n > 0 [N/m²] and damping ≥ 0.
    pub fn new(stiffness: f64, damping: Damping) -> Result<Self, LawError> {
        Self::try_from(HertzParams { stiffness, damping })
    }

    /// The parameters.
    pub fn params(&self) -> HertzParams {
        self.params
    }

    /// The factor sqrt(δ R_eff) [m] that scales the normal and the
    /// tangential springs and dashpots (LAMMPS's `polyhertz`).
    #[inline]
    pub(crate) fn scale(overlap: f64, r_eff: f64) -> f64 {
        (overlap * r_eff).sqrt()
    }

    /// Normal force (positive = repulsive) at overlap δ > 0 and normal
    /// velocity v_n, given the scale sqrt(δ R_eff); not clipped at 0, as in LAMMPS.
    #[inline]
    pub(crate) fn force(&self, overlap: f64, v_n: f64, m_eff: f64, scale: f64) -> f64 {
        scale * (self.params.stiffness * overlap - self.params.damping.coefficient(m_eff) * v_n)
    }

    /// The elastic part k_n sqrt(δ R_eff) δ of the normal force.
    #[inline]
    pub(crate) fn elastic_force(&self, overlap: f64, r_eff: f64) -> f64 {
        self.params.stiffness * Self::scale(overlap, r_eff) * overlap
    }

    /// Energy (2/5) k_n sqrt(R_eff) δ^{5/2} stored in the contact.
    #[inline]
    pub(crate) fn elastic_energy(&self, overlap: f64, r_eff: f64) -> f64 {
        0.4 * self.elastic_force(overlap, r_eff) * overlap
    }

    /// The largest normal stiffness df/dδ = (3/2) k_n sqrt(R_eff δ) up to the
    /// overlap `overlap` for radius `r_eff` [N/m]: it sets the collision time.
    pub fn stiffness_at(&self, overlap: f64, r_eff: f64) -> f64 {
        1.5 * self.params.stiffness * Self::scale(overlap, r_eff)
    }
}

impl TryFrom<HertzParams> for HertzNormal {
    type Error = LawError;

    fn try_from(params: HertzParams) -> Result<Self, LawError> {
        positive("normal.stiffness", params.stiffness)?;
        params.damping.validate("normal.damping")?;
        Ok(Self { params })
    }
}

impl From<HertzNormal> for HertzParams {
    fn from(law: HertzNormal) -> Self {
        law.params
    }
}
