//! Luding's adhesive elasto-plastic hysteretic normal force (thesis eq. 2.7),
//! in the form MercuryDPM implements it (`mercurydpm-algorithms.md` §1.4).

use super::damping::Damping;
use super::error::{LawError, check, non_negative, positive};
use serde::{Deserialize, Serialize};

/// Parameters of the hysteretic law, as written in campaign files.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HystereticParams {
    /// Loading stiffness k1 [N/m].
    pub k1: f64,
    /// Maximum un/reloading stiffness k2* ≥ k1 [N/m].
    pub k2_max: f64,
    /// Adhesion stiffness kc ≥ 0 [N/m].
    pub kc: f64,
    /// Penetration depth max φ ∈ [0, 1]: the largest plastic overlap over 2 R_eff.
    pub penetration_depth_max: f64,
    /// Normal viscous damping (none if absent).
    #[serde(default)]
    pub damping: Damping,
    /// Unload with k2 = k2* whatever the maximum overlap (MercuryDPM's
    /// `doConstantUnloadingStiffness`).
    #[serde(default)]
    pub constant_unloading_stiffness: bool,
}

/// The hysteretic normal law with validated parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "HystereticParams", into = "HystereticParams")]
pub struct HystereticNormal {
    params: HystereticParams,
    /// δ*/(2 R_eff) = k2*/(k2* − k1)·φ: +∞ when k2* = k1, 0 when φ = 0.
    plastic_scale: f64,
}

impl HystereticNormal {
    /// A law from validated parameters (see [`HystereticParams`] for the ranges).
    pub fn new(params: HystereticParams) -> Result<Self, LawError> {
        Self::try_from(params)
    }

    /// The parameters.
    pub fn params(&self) -> HystereticParams {
        self.params
    }

    /// Changes φ at run time (chemical loading). Every contact keeps its
    /// history in units of δ* (see [`HystereticNormal::force`]), so its
    /// maximum and plastic overlaps move with φ: a contact that had reached
    /// the fluid limit stays there, with rest overlap φ·2R_eff.
    pub fn set_penetration_depth_max(&mut self, phi: f64) -> Result<(), LawError> {
        *self = Self::try_from(HystereticParams {
            penetration_depth_max: phi,
            ..self.params
        })?;
        Ok(())
    }

    /// Overlap δ* at which the unloading stiffness reaches k2*, for effective radius `r_eff`.
    #[inline]
    pub fn fluid_overlap(&self, r_eff: f64) -> f64 {
        self.plastic_scale * (2.0 * r_eff)
    }

    /// The length unit of a contact's stored maximum overlap: δ*, so that a
    /// change of φ (a change of pore fluid) moves every bond's maximum and
    /// plastic overlaps with it, each bond keeping its place on the law
    /// relative to the fluid limit; 2 R_eff for a law with no finite,
    /// non-zero δ* (k2* = k1, or φ = 0), whose force does not depend on it.
    #[inline]
    fn history_unit(&self, r_eff: f64) -> f64 {
        let dstar = self.fluid_overlap(r_eff);
        if dstar.is_finite() && dstar > 0.0 {
            dstar
        } else {
            2.0 * r_eff
        }
    }

    /// The maximum overlap δmax [m] a contact's stored history stands for.
    pub fn max_overlap(&self, stored: f64, r_eff: f64) -> f64 {
        stored * self.history_unit(r_eff)
    }

    /// Normal force at overlap δ > 0 (positive = repulsive), updating the
    /// contact's history `stored_max_overlap` (δmax over δ*, see
    /// [`HystereticNormal::max_overlap`]). The operations and their order
    /// are MercuryDPM's; keeping δmax in units of δ* rounds it once more per
    /// call, so its reference collisions are reproduced to a few ulps.
    #[inline]
    pub(crate) fn force(
        &self,
        overlap: f64,
        v_n: f64,
        r_eff: f64,
        m_eff: f64,
        stored_max_overlap: &mut f64,
    ) -> f64 {
        let p = &self.params;
        let dstar = self.fluid_overlap(r_eff);
        let unit = self.history_unit(r_eff);
        let mut dmax = *stored_max_overlap * unit;
        if overlap > dmax {
            dmax = dstar.min(overlap);
        }
        // A stored δmax/δ* is at most 1 but for its rounding: cap it.
        dmax = dmax.min(dstar);
        let k2 = self.unloading_stiffness(dmax, dstar);
        let plastic_overlap = (k2 - p.k1) / k2 * dmax;
        let mut f = k2 * (overlap - plastic_overlap);
        let adhesive = -p.kc * overlap;
        if f < adhesive {
            // Reached only if δ < δ0, hence δ0 > 0 and k2 > k1: no division by 0.
            // QUIRK kept (MercuryDPM, and the §6.1 reference numbers depend on
            // it): k2 here comes from the old δmax; the next call uses the new one.
            dmax = (k2 + p.kc) / (k2 - p.k1) * overlap;
            f = adhesive;
        }
        *stored_max_overlap = dmax / unit;
        f - p.damping.coefficient(m_eff) * v_n
    }

    /// The plastic overlap δ0 = (1 − k1/k2)·δmax [m], where the un/reloading
    /// line of a contact with stored history `stored_max_overlap` gives zero force.
    pub fn plastic_overlap(&self, stored_max_overlap: f64, r_eff: f64) -> f64 {
        let dstar = self.fluid_overlap(r_eff);
        let dmax = self.max_overlap(stored_max_overlap, r_eff).min(dstar);
        let k2 = self.unloading_stiffness(dmax, dstar);
        (k2 - self.params.k1) / k2 * dmax
    }

    /// k2 = k1 + (k2* − k1)·δmax/δ*, or k2* with constant unloading stiffness.
    #[inline]
    fn unloading_stiffness(&self, max_overlap: f64, fluid_overlap: f64) -> f64 {
        let p = &self.params;
        if p.constant_unloading_stiffness || fluid_overlap == 0.0 {
            // φ = 0 is the limit φ → 0 of the law: δ* → 0, so k2 → k2*
            // and δ0 → 0 (elastic with k2*), continuous for a φ ramp.
            p.k2_max
        } else {
            // With k2* = k1, δ* = +∞ and this is k1: plain elasticity.
            p.k1 + (p.k2_max - p.k1) * max_overlap / fluid_overlap
        }
    }

    /// MercuryDPM's contact energy ½ k1 δ²: it ignores plasticity, but keeps
    /// the kinetic/elastic energy ratio of a settled cluster (δ ≈ δ0, true
    /// elastic energy ≈ 0) finite, which the thesis's K/U < 1e-8 stop relies on.
    #[inline]
    pub(crate) fn elastic_energy(&self, overlap: f64) -> f64 {
        0.5 * self.params.k1 * overlap * overlap
    }

    /// The largest stiffness the contact can show, k2*.
    pub fn max_stiffness(&self) -> f64 {
        self.params.k2_max
    }
}

impl TryFrom<HystereticParams> for HystereticNormal {
    type Error = LawError;

    fn try_from(p: HystereticParams) -> Result<Self, LawError> {
        positive("normal.k1", p.k1)?;
        check("normal.k2_max", p.k2_max, "a finite number >= k1", |k| {
            k.is_finite() && k >= p.k1
        })?;
        non_negative("normal.kc", p.kc)?;
        check(
            "normal.penetration_depth_max",
            p.penetration_depth_max,
            "a number in [0, 1]",
            |phi| (0.0..=1.0).contains(&phi),
        )?;
        p.damping.validate("normal.damping")?;
        let plastic_scale = if p.k2_max == p.k1 {
            f64::INFINITY
        } else {
            p.k2_max / (p.k2_max - p.k1) * p.penetration_depth_max
        };
        Ok(Self {
            params: p,
            plastic_scale,
        })
    }
}

impl From<HystereticNormal> for HystereticParams {
    fn from(law: HystereticNormal) -> Self {
        law.params
    }
}
