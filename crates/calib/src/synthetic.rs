//! The analytic stand-in for the oedometric DEM run of `shared/data/synthetic/synthetic.py`:
//! the fast test model (model kind `synthetic`), with an exactly known posterior.
//!
//! With `x = ln(σ/500 kPa)`, `X = ln 4`, `lr = (log10 rk_c + 3)/3`:
//! `e = 0.60 + 0.12 μ − λ·expm1(a x)/a + 0.015 rk_t (x/X)³ − 0.002 (D_s − 1.2)/8.8 · (x/X)`,
//! `λ = 0.35 / sqrt(k1/100) · (1 + 0.5 μ)`, `a = 0.6 (lr − 0.5)` (the `a → 0` limit is `λ x`).

use std::collections::BTreeMap;

use crate::CalibError;

/// Parameter names, in the order of [`TRUTH`] and the search box.
pub const NAMES: [&str; 5] = ["k1", "rk_c", "rk_t", "mu", "D_s"];
/// The parameters that generated the synthetic target.
pub const TRUTH: [f64; 5] = [1500.0, 0.05, 0.4, 0.35, 4.0];
/// The search box's lower bounds (rk_c is searched on a log scale).
pub const LOWER: [f64; 5] = [100.0, 1e-3, 0.0, 0.0, 1.2];
/// The search box's upper bounds.
pub const UPPER: [f64; 5] = [5000.0, 1.0, 1.0, 1.0, 10.0];

/// The 20 stresses of the target, log-spaced from 500 to 2000 kPa.
pub fn target_stresses_kpa() -> Vec<f64> {
    (0..20)
        .map(|i| 500.0 * 4f64.powf(i as f64 / 19.0))
        .collect()
}

/// The search box as filter parameters (rk_c on a log scale, the others linear).
pub fn search_parameters() -> Vec<crate::Parameter> {
    NAMES
        .iter()
        .zip(LOWER.iter().zip(&UPPER))
        .map(|(&n, (&lo, &hi))| {
            if n == "rk_c" {
                crate::Parameter::log(n, lo, hi)
            } else {
                crate::Parameter::linear(n, lo, hi)
            }
        })
        .collect()
}

/// Void ratio at each stress (kPa). `params` must hold every name of [`NAMES`] (`Ds` is
/// accepted for `D_s`, as the Python source spells it); other keys are ignored.
pub fn void_ratio(
    stress_kpa: &[f64],
    params: &BTreeMap<String, f64>,
) -> Result<Vec<f64>, CalibError> {
    let get = |name: &str| {
        params
            .get(name)
            .or_else(|| {
                if name == "D_s" {
                    params.get("Ds")
                } else {
                    None
                }
            })
            .copied()
            .filter(|v| v.is_finite())
            .ok_or_else(|| CalibError::Model {
                field: name.into(),
                problem: format!("missing or not finite; expected all of {NAMES:?}"),
            })
    };
    let (k1, rk_c, rk_t, mu, ds) = (
        get("k1")?,
        get("rk_c")?,
        get("rk_t")?,
        get("mu")?,
        get("D_s")?,
    );
    for (name, v) in [("k1", k1), ("rk_c", rk_c)] {
        if v <= 0.0 {
            return Err(CalibError::Model {
                field: name.into(),
                problem: format!("{v}; expected > 0"),
            });
        }
    }
    if let Some(s) = stress_kpa.iter().find(|s| !(s.is_finite() && **s > 0.0)) {
        return Err(CalibError::Model {
            field: "stress_kpa".into(),
            problem: format!("{s}; expected > 0"),
        });
    }
    Ok(void_ratio_ordered(stress_kpa, &[k1, rk_c, rk_t, mu, ds]))
}

/// [`void_ratio`] for values in the order of [`NAMES`] (k1, rk_c and the stresses
/// positive: the search box guarantees it; [`void_ratio`] checks it).
pub fn void_ratio_ordered(stress_kpa: &[f64], values: &[f64; 5]) -> Vec<f64> {
    let [k1, rk_c, rk_t, mu, ds] = *values;
    let big_x = 4f64.ln();
    let lr = (rk_c.log10() + 3.0) / 3.0;
    let e0 = 0.60 + 0.12 * mu;
    let lam = 0.35 / (k1 / 100.0).sqrt() * (1.0 + 0.5 * mu);
    let a = 0.6 * (lr - 0.5);
    stress_kpa
        .iter()
        .map(|s| {
            let x = (s / 500.0).ln();
            let shape = if a.abs() < 1e-8 {
                x
            } else {
                (a * x).exp_m1() / a
            };
            let t = x / big_x;
            e0 - lam * shape + 0.015 * rk_t * t.powi(3) - 0.002 * (ds - 1.2) / 8.8 * t
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stress_grid_is_numpy_geomspace() {
        let s = target_stresses_kpa();
        assert_eq!(s.len(), 20);
        // synthetic_truth.json lists 537.8452931100912 as the second stress.
        assert!((s[1] - 537.8452931100912).abs() < 1e-9 && (s[19] - 2000.0).abs() < 1e-9);
    }

    #[test]
    fn hand_computed_point() {
        // At σ = 2000 kPa, x = X: e = 0.642 − λ expm1(aX)/a + 0.006 − 0.002·2.8/8.8 with
        // λ = 0.35/sqrt(15)·1.175, a = 0.6(lr − 0.5), lr = (log10 0.05 + 3)/3 (truth parameters).
        let e = void_ratio_ordered(&[500.0, 2000.0], &TRUTH);
        let lr = (0.05f64.log10() + 3.0) / 3.0;
        let a = 0.6 * (lr - 0.5);
        let lam = 0.35 / 15f64.sqrt() * 1.175;
        let want = 0.642 - lam * (a * 4f64.ln()).exp_m1() / a + 0.006 - 0.002 * 2.8 / 8.8;
        assert!((e[0] - 0.642).abs() < 1e-15 && (e[1] - want).abs() < 1e-15);
    }

    #[test]
    fn small_a_limit_is_continuous() {
        // rk_c = 10^-1.5 gives lr = 0.5 exactly, a = 0: the branch λx must meet expm1(ax)/a.
        let mut v = TRUTH;
        v[1] = 10f64.powf(-1.5);
        let at = void_ratio_ordered(&[1000.0], &v)[0];
        v[1] = 10f64.powf(-1.5 + 1e-6);
        let near = void_ratio_ordered(&[1000.0], &v)[0];
        assert!((at - near).abs() < 1e-7);
    }

    #[test]
    fn missing_or_invalid_inputs_are_named() {
        let mut m: BTreeMap<String, f64> = NAMES.iter().map(|n| n.to_string()).zip(TRUTH).collect();
        m.remove("mu");
        assert!(
            void_ratio(&[500.0], &m)
                .unwrap_err()
                .to_string()
                .contains("`mu`")
        );
        m.insert("mu".into(), 0.3);
        m.insert("k1".into(), -1.0);
        assert!(
            void_ratio(&[500.0], &m)
                .unwrap_err()
                .to_string()
                .contains("`k1`")
        );
    }
}
