//! Cohesion proportional to the contact area, as LIGGGHTS `cohesion sjkr`:
//! while two spheres overlap they attract with f = k_coh A, A the area of
//! the circle where their surfaces intersect and k_coh the
//! `cohesionEnergyDensity` [J/m³ = N/m²].

use super::PairKinematics;
use super::error::{LawError, positive};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Parameters of the area cohesion, as written in campaign files.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CohesionParams {
    /// Cohesion energy density k_coh > 0 [J/m³].
    pub energy_density: f64,
}

/// Area cohesion with validated parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "CohesionParams", into = "CohesionParams")]
pub struct AreaCohesion {
    params: CohesionParams,
}

impl AreaCohesion {
    /// Cohesion with energy density k_coh > 0 [J/m³].
    pub fn new(energy_density: f64) -> Result<Self, LawError> {
        Self::try_from(CohesionParams { energy_density })
    }

    /// The parameters.
    pub fn params(&self) -> CohesionParams {
        self.params
    }

    /// The area [m²] of the intersection circle of spheres of radii `r_p`,
    /// `r_i` at centre distance `d` < r_p + r_i: π a² with
    /// a² = (r_p+r_i−d)(d+r_p−r_i)(d−r_p+r_i)(d+r_p+r_i)/(4 d²), LIGGGHTS's
    /// expression.
    pub fn contact_area(r_p: f64, r_i: f64, d: f64) -> f64 {
        area(r_p + r_i - d, r_p * r_i, d)
    }

    /// The attractive normal force k_coh A (> 0; it is subtracted from the
    /// repulsive normal force).
    #[inline]
    pub(crate) fn force(&self, kin: &PairKinematics) -> f64 {
        let product = (kin.distance + kin.overlap) * kin.r_eff;
        self.params.energy_density * area(kin.overlap, product, kin.distance)
    }
}

/// The intersection area from the overlap δ, the radii's product p and d:
/// with s = r_p + r_i, (d+r_p−r_i)(d−r_p+r_i) = d² − s² + 4p and
/// s² − d² = δ(2d + δ), so the kinematics' d, δ and R_eff = p/s give it
/// without recovering the radii.
#[inline]
fn area(overlap: f64, product: f64, d: f64) -> f64 {
    let gap = overlap * (2.0 * d + overlap);
    PI / 4.0 * gap * (4.0 * product - gap) / (d * d)
}

impl TryFrom<CohesionParams> for AreaCohesion {
    type Error = LawError;

    fn try_from(params: CohesionParams) -> Result<Self, LawError> {
        positive("cohesion.energy_density", params.energy_density)?;
        Ok(Self { params })
    }
}

impl From<AreaCohesion> for CohesionParams {
    fn from(law: AreaCohesion) -> Self {
        law.params
    }
}
