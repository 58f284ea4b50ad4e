//! Linear spring-dashpot normal force f = k δ − c v_n (thesis eq. 2.3).

use super::collision;
use super::damping::Damping;
use super::error::{LawError, positive};
use serde::{Deserialize, Serialize};

/// Parameters of the linear spring-dashpot, as written in campaign files.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinearParams {
    /// Normal stiffness k [N/m].
    pub stiffness: f64,
    /// Normal viscous damping (none if absent).
    #[serde(default)]
    pub damping: Damping,
}

/// The linear spring-dashpot normal law with validated parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "LinearParams", into = "LinearParams")]
pub struct LinearNormal {
    params: LinearParams,
}

impl LinearNormal {
    /// A law with stiffness k > 0 [N/m] and damping ≥ 0.
    pub fn new(stiffness: f64, damping: Damping) -> Result<Self, LawError> {
        Self::try_from(LinearParams { stiffness, damping })
    }

    /// The parameters.
    pub fn params(&self) -> LinearParams {
        self.params
    }

    /// Contact duration for effective mass `m_eff` (eq. 2.4).
    pub fn collision_time(&self, m_eff: f64) -> Result<f64, LawError> {
        collision::collision_time(self.params.stiffness, self.params.damping, m_eff)
    }

    /// Coefficient of restitution for effective mass `m_eff` (eq. 2.5).
    pub fn restitution(&self, m_eff: f64) -> Result<f64, LawError> {
        collision::restitution(self.params.stiffness, self.params.damping, m_eff)
    }

    /// Normal force (positive = repulsive) at overlap δ > 0 and normal
    /// velocity v_n (negative while approaching); not clipped at 0, as in
    /// MercuryDPM and LAMMPS.
    #[inline]
    pub(crate) fn force(&self, overlap: f64, v_n: f64, m_eff: f64) -> f64 {
        self.params.stiffness * overlap - self.params.damping.coefficient(m_eff) * v_n
    }

    /// Energy ½ k δ² stored in the spring.
    #[inline]
    pub(crate) fn elastic_energy(&self, overlap: f64) -> f64 {
        0.5 * self.params.stiffness * overlap * overlap
    }
}

impl TryFrom<LinearParams> for LinearNormal {
    type Error = LawError;

    fn try_from(params: LinearParams) -> Result<Self, LawError> {
        positive("normal.stiffness", params.stiffness)?;
        params.damping.validate("normal.damping")?;
        Ok(Self { params })
    }
}

impl From<LinearNormal> for LinearParams {
    fn from(law: LinearNormal) -> Self {
        law.params
    }
}
