//! The analytic test-bed: a cheap compression-curve simulator with a seed-dependent
//! stochastic part, and effects that each nest the base model at their null value.
//!
//! Base (model kind `analytic`): `e(σ) = e0 − λ ln(1 + σ / p_c)`, `e0 = 1.2`, σ in kPa, free
//! `lambda` ∈ [0.05, 0.25] and `p_c` ∈ [5, 200] kPa (log). Each seed draws the sample's
//! own `λ·(1 + 0.002 g₁)` and `p_c·(1 + 0.01 g₂)` and adds `0.0005 g_i` at every point
//! (g standard normal), as a DEM sample scatters from one packing to the next.
//!
//! Effects ([`crate::candidate::analytic_catalogue`]), with `L = ln(1 + σ / p_c)`:
//! - `hardening`: `+ h L²` — the curve flattens at high stress; re-tuning λ and p_c
//!   cannot bend it, so it is discriminative;
//! - `second_porosity`: `− m ln(1 + σ / 1000 kPa)` — an extra collapse above 1 MPa;
//!   discriminative;
//! - `bond_stress`: `p_c → p_c + b` — exactly a larger p_c, so the re-tuned base
//!   absorbs it whenever `p_c + b` stays inside p_c's prior.
//!
//! Two more effects are known to the simulator but not to the catalogue: `creep`,
//! `− c σ / 1000 kPa`, close in shape to `second_porosity` (a rival candidate for the
//! specificity test, [`creep_candidate`]), and `bump`, `+ a exp(−ln²(σ / 50 kPa) / 0.5)`,
//! a local swelling no candidate describes (the suite's unexplained case).

use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use rand_pcg::Pcg64;
use smectite_calib::{Parameter, SimCurve, Target};

use crate::{NoiseModel, Point, Simulator, Variant};

/// `e0` of the test-bed.
pub const E0: f64 = 1.2;
/// The onset stress of `second_porosity`, kPa.
pub const SIGMA_M_KPA: f64 = 1000.0;

/// The analytic simulator.
#[derive(Debug, Clone, Copy, Default)]
pub struct AnalyticBed;

/// The base model's free parameters and priors.
pub fn base_parameters() -> Vec<Parameter> {
    vec![
        Parameter::linear("lambda", 0.05, 0.25),
        Parameter::log("p_c", 5.0, 200.0),
    ]
}

/// The base parameters the suite's data are made at: λ = 0.12, p_c = 20 kPa.
pub const TRUTH: [f64; 2] = [0.12, 20.0];

/// The 12 stresses of a target, geometric from 10 to 3000 kPa.
pub fn stresses() -> Vec<f64> {
    let n = 12;
    (0..n)
        .map(|i| 10.0 * 300f64.powf(i as f64 / (n - 1) as f64))
        .collect()
}

/// The noise model of the suite: 0.3 % measurement noise; the simulator's scatter,
/// measured as the RMS over the 12 points of the relative std across seeds at
/// [`TRUTH`], is 0.17 % (test `simulator_noise_matches_the_stated_model`).
pub fn noise() -> NoiseModel {
    NoiseModel::independent(0.003, 0.0017)
}

impl Simulator for AnalyticBed {
    fn simulate(&self, variant: Variant<'_>, point: Point<'_>, seed: u64) -> Option<SimCurve> {
        if variant.kind != crate::candidate::ANALYTIC {
            return None;
        }
        let mut rng = Pcg64::seed_from_u64(seed);
        let mut g = || rng.sample::<f64, _>(StandardNormal);
        let lambda = point.get("lambda")? * (1.0 + 0.002 * g());
        let mut p_c = point.get("p_c")?;
        let (mut h, mut m, mut c, mut a) = (0.0, 0.0, 0.0, 0.0);
        if let Some(effect) = variant.effect {
            let v = point.get(effect_parameter(effect)?)?;
            match effect {
                "hardening" => h = v,
                "second_porosity" => m = v,
                "bond_stress" => p_c += v,
                "creep" => c = v,
                _ => a = v,
            }
        }
        let p_c = p_c * (1.0 + 0.01 * g());
        let x = stresses();
        let y = x
            .iter()
            .map(|&s| {
                let l = (1.0 + s / p_c).ln();
                let bump = a * (-(s / 50.0).ln().powi(2) / 0.5).exp();
                E0 - lambda * l + h * l * l - m * (1.0 + s / SIGMA_M_KPA).ln() - c * s / 1000.0
                    + bump
                    + 0.0005 * g()
            })
            .collect();
        Some(SimCurve { x, y })
    }
}

/// The parameter name of each of the bed's effects.
pub fn effect_parameter(effect: &str) -> Option<&'static str> {
    Some(match effect {
        "hardening" => "h",
        "second_porosity" => "m",
        "bond_stress" => "b",
        "creep" => "c",
        "bump" => "a",
        _ => return None,
    })
}

/// `creep` as a candidate (not in the catalogue: it mimics `second_porosity`).
pub fn creep_candidate() -> crate::Candidate {
    crate::Candidate {
        name: "creep".into(),
        description: "e loses c·σ/1000 kPa".into(),
        extra: vec![crate::ExtraParameter {
            prior: Parameter::linear("c", 0.0, 0.05),
            null: Some(0.0),
        }],
        kinds: vec![crate::candidate::ANALYTIC.into()],
    }
}

/// A target made by the bed: the base model at [`TRUTH`], with `effect` (name, value of
/// its parameter) switched on, one run with its own seed, plus the measurement noise of
/// [`noise`]. Deterministic in `seed`.
pub fn target(effect: Option<(&str, f64)>, seed: u64) -> Target {
    target_at(TRUTH, effect, seed)
}

/// [`target`] with the base at `base` (λ, p_c in kPa) instead of [`TRUTH`]: another
/// sample of the same material.
pub fn target_at(base: [f64; 2], effect: Option<(&str, f64)>, seed: u64) -> Target {
    let mut names = vec!["lambda".to_string(), "p_c".to_string()];
    let mut values = base.to_vec();
    if let Some((name, v)) = effect {
        names.push(
            effect_parameter(name)
                .expect("one of the bed's effects")
                .into(),
        );
        values.push(v);
    }
    let variant = Variant {
        kind: crate::candidate::ANALYTIC,
        effect: effect.map(|e| e.0),
    };
    let run_seed = crate::seeds::derive(seed, 100, 0);
    let curve = AnalyticBed
        .simulate(
            variant,
            Point {
                names: &names,
                values: &values,
            },
            run_seed,
        )
        .expect("the bed's own effects always run");
    let mut rng = Pcg64::seed_from_u64(crate::seeds::derive(seed, 101, 0));
    let y = curve
        .y
        .iter()
        .map(|v| v * (1.0 + noise().observation * rng.sample::<f64, _>(StandardNormal)))
        .collect();
    Target {
        x: curve.x,
        y,
        y_err: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_effect_at_its_null_is_the_base_model_seed_for_seed() {
        let names: Vec<String> = ["lambda", "p_c", "h", "m", "b", "c", "a"]
            .map(String::from)
            .to_vec();
        let values = [0.12, 20.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let point = Point {
            names: &names,
            values: &values,
        };
        let run = |effect| {
            AnalyticBed
                .simulate(
                    Variant {
                        kind: "analytic",
                        effect,
                    },
                    point,
                    42,
                )
                .unwrap()
        };
        let base = run(None);
        for e in [
            "hardening",
            "second_porosity",
            "bond_stress",
            "creep",
            "bump",
        ] {
            assert_eq!(run(Some(e)), base, "{e}");
        }
        assert!(
            AnalyticBed
                .simulate(
                    Variant {
                        kind: "analytic",
                        effect: Some("x")
                    },
                    point,
                    1
                )
                .is_none()
        );
    }

    /// The seed-to-seed relative std over 200 seeds is the stated one within 25 % (an
    /// estimate of a std from 199 degrees of freedom has a 5 % relative error; 25 % is 5
    /// of them).
    #[test]
    fn simulator_noise_matches_the_stated_model() {
        let names: Vec<String> = ["lambda", "p_c"].map(String::from).to_vec();
        let point = Point {
            names: &names,
            values: &TRUTH,
        };
        let variant = Variant {
            kind: "analytic",
            effect: None,
        };
        let rel =
            crate::noise::simulator_scatter(&AnalyticBed, variant, point, &target(None, 0), 0..200)
                .unwrap()
                .total;
        assert!((rel / noise().simulator - 1.0).abs() < 0.25, "{rel}");
    }
}
