//! Step 3 of the criterion: before any run is spent on a candidate, how well can the base
//! model, re-tuned, mimic it? The extension is simulated at the base's reference point
//! with the candidate's extra parameters at the centre of their prior (its scale); the
//! base parameters alone are then re-fitted to that curve by a budgeted Nelder–Mead.
//! When the extension's runs fail there (a structural candidate far from the data, say),
//! the workflow estimates it again at the calibrated extension's posterior mean.
//! Both curves are averaged over the same seeds (common random numbers), so the re-fit
//! sees the effect rather than seed-to-seed noise.
//!
//! The remaining mismatch, `Δχ² = rᵀ Σ⁻¹ r` with `r_i = (y_base,i − y_ext,i) / |y_ext,i|`
//! and `Σ` the noise model's relative covariance (`Σ_i (r_i / s)²` for independent noise of
//! relative std `s`), bounds what data could ever show: with the effect truly present, the best
//! base fit is worse by about Δχ² in `−2 ln L`, and `2 ln B` is at most that minus the
//! extension's Occam factor. A candidate with `Δχ²` below the evidence threshold cannot
//! reach it, so it is *absorbable* and cannot be named.

use serde::{Deserialize, Serialize};
use smectite_calib::{Parameter, Target};

use crate::noise::at_target;
use crate::optimise::nelder_mead;
use crate::simulator::Run;
use crate::{Candidate, NoiseModel, Simulator, Variant};

/// Where the candidate was simulated for the estimate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EstimatedAt {
    /// The base's posterior mean, the extra parameters at their prior's centre.
    PriorCentre,
    /// The calibrated extension's posterior mean (the estimate at the prior's centre
    /// failed).
    PosteriorMean,
}

/// The point the candidate is simulated at: base parameters, then extra ones.
#[derive(Debug, Clone, Copy)]
pub struct Reference<'a> {
    /// Which point this is.
    pub at: EstimatedAt,
    /// The base parameters, physical units.
    pub base: &'a [f64],
    /// The extra parameters, physical units.
    pub effect: &'a [f64],
}

/// The centre of each extra parameter's prior (in its scaled space).
pub fn prior_centre(candidate: &Candidate) -> Vec<f64> {
    candidate
        .extra
        .iter()
        .map(|e| e.prior.from_unit(0.5))
        .collect()
}

/// How far the re-tuned base stays from the candidate at its prior's scale.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Absorbability {
    /// Where the candidate was simulated (absent in reports from before the field: the
    /// prior's centre).
    #[serde(default = "prior_centre_at")]
    pub at: EstimatedAt,
    /// The extra parameters' values the candidate was simulated at.
    pub effect_at: Vec<f64>,
    /// The re-fitted base parameters, physical units.
    pub refit: Vec<f64>,
    /// The mismatch left after the re-fit, in units of the noise.
    pub delta_chi2: f64,
    /// RMS of the mismatch over the noise std, `√(Δχ² / m)`.
    pub rms_over_noise: f64,
    /// `delta_chi2` below the threshold: the base can mimic the candidate.
    pub absorbable: bool,
    /// Simulator runs spent.
    pub runs: usize,
}

/// Settings of the absorbability estimate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AbsorbSettings {
    /// Seeds each curve is averaged over.
    pub seeds: usize,
    /// Objective evaluations of the re-fit (each costs `seeds` runs).
    pub budget: usize,
}

impl Default for AbsorbSettings {
    fn default() -> Self {
        Self {
            seeds: 2,
            budget: 80,
        }
    }
}

fn prior_centre_at() -> EstimatedAt {
    EstimatedAt::PriorCentre
}

/// The estimate for one candidate, simulated at `reference` (the re-fit starts from its
/// base values) averaged over `seeds`; `threshold` is the Δχ² below which it counts as
/// absorbable. `None` when the extended model's runs failed.
#[allow(clippy::too_many_arguments)]
pub fn absorbability(
    sim: &dyn Simulator,
    kind: &str,
    base: &[Parameter],
    reference: Reference<'_>,
    candidate: &Candidate,
    target: &Target,
    noise: &NoiseModel,
    seeds: &[u64],
    budget: usize,
    threshold: f64,
) -> Option<Absorbability> {
    let mut runs = 0;
    let mut mean_curve = |variant: Variant<'_>, names: &[String], values: &[f64]| {
        let batch: Vec<Run> = seeds
            .iter()
            .map(|&seed| Run {
                values: values.to_vec(),
                seed,
            })
            .collect();
        runs += batch.len();
        let mut sum = vec![0.0; target.x.len()];
        for c in sim.simulate_batch(variant, names, &batch) {
            let c = at_target(target, &c?)?;
            sum.iter_mut().zip(&c).for_each(|(a, v)| *a += v);
        }
        Some(
            sum.into_iter()
                .map(|v| v / seeds.len() as f64)
                .collect::<Vec<_>>(),
        )
    };
    let (base_at, effect_at) = (reference.base, reference.effect.to_vec());
    let mut names: Vec<String> = base.iter().map(|p| p.name.clone()).collect();
    let base_names = names.clone();
    names.extend(candidate.extra.iter().map(|e| e.prior.name.clone()));
    let values: Vec<f64> = base_at.iter().chain(&effect_at).copied().collect();
    let extended = Variant {
        kind,
        effect: Some(&candidate.name),
    };
    let y_ext = mean_curve(extended, &names, &values)?;
    let sigma = noise.covariance(y_ext.len());
    let base_variant = Variant { kind, effect: None };
    let chi2 = |u: &[f64], curve: &mut dyn FnMut(&[f64]) -> Option<Vec<f64>>| {
        let values: Vec<f64> = base.iter().zip(u).map(|(p, &v)| p.from_unit(v)).collect();
        curve(&values).map_or(f64::INFINITY, |y| {
            let r: Vec<f64> = y
                .iter()
                .zip(&y_ext)
                .map(|(a, b)| (a - b) / b.abs())
                .collect();
            sigma.quadratic(&r)
        })
    };
    let mut curve = |values: &[f64]| mean_curve(base_variant, &base_names, values);
    let start: Vec<f64> = base
        .iter()
        .zip(base_at)
        .map(|(p, &v)| p.to_unit(v))
        .collect();
    let best = nelder_mead(|u| chi2(u, &mut curve), &start, 0.1, budget);
    let refit = base
        .iter()
        .zip(&best.x)
        .map(|(p, &v)| p.from_unit(v))
        .collect();
    Some(Absorbability {
        at: reference.at,
        effect_at,
        refit,
        delta_chi2: best.value,
        rms_over_noise: (best.value / target.x.len() as f64).sqrt(),
        absorbable: best.value < threshold,
        runs,
    })
}
