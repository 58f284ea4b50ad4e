//! Step 2 of the criterion: the evidence for an extension over the base, with its Monte
//! Carlo error taken off, and whether the extra parameter's posterior leaves its null value.

use serde::{Deserialize, Serialize};
use smectite_calib::Parameter;

/// A log evidence (marginal likelihood) with its Monte Carlo standard error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LogEvidence {
    /// ln Z.
    pub value: f64,
    /// Monte Carlo standard error of ln Z.
    pub se: f64,
}

/// `2 ln B` of one model over another.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BayesFactor {
    /// `2 (ln Z_a − ln Z_b)`.
    pub two_ln_b: f64,
    /// Its Monte Carlo standard error, `2 √(se_a² + se_b²)` (independent estimates).
    pub se: f64,
    /// `two_ln_b − k·se`: the value the thresholds are applied to.
    pub lower: f64,
}

/// `2 ln B` of `a` over `b`, its error and its value with `se_factor` errors taken off.
pub fn bayes_factor(a: LogEvidence, b: LogEvidence, se_factor: f64) -> BayesFactor {
    let two_ln_b = 2.0 * (a.value - b.value);
    let se = 2.0 * a.se.hypot(b.se);
    BayesFactor {
        two_ln_b,
        se,
        lower: two_ln_b - se_factor * se,
    }
}

/// The posterior of one parameter from equally weighted draws.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Marginal {
    /// Mean.
    pub mean: f64,
    /// Standard deviation.
    pub std: f64,
    /// Central 95 % interval (2.5 % and 97.5 % quantiles).
    pub interval: (f64, f64),
}

/// Mean, std and the central 95 % interval of draws (at least one).
pub fn marginal(draws: &[f64]) -> Marginal {
    let n = draws.len() as f64;
    let mean = draws.iter().sum::<f64>() / n;
    let var = draws.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    let mut sorted = draws.to_vec();
    sorted.sort_by(f64::total_cmp);
    Marginal {
        mean,
        std: var.sqrt(),
        interval: (quantile(&sorted, 0.025), quantile(&sorted, 0.975)),
    }
}

/// The `q`-quantile of sorted values, interpolating between order statistics.
fn quantile(sorted: &[f64], q: f64) -> f64 {
    let t = q * (sorted.len() - 1) as f64;
    let (i, f) = (t.floor() as usize, t.fract());
    let j = (i + 1).min(sorted.len() - 1);
    sorted[i] + f * (sorted[j] - sorted[i])
}

/// Whether the 95 % interval excludes the null value by more than `margin` of the prior's
/// width (in the prior's unit coordinates, where it is uniform). A null on or beyond a
/// prior bound (cohesion 0 on a log prior, say) sits at that bound: an interval starting
/// just above the bound does not exclude it, one that leaves a margin does.
pub fn excludes_null(param: &Parameter, null: f64, interval: (f64, f64), margin: f64) -> bool {
    let unit = |v: f64| {
        if param.scale == smectite_calib::Scale::Log && v <= 0.0 {
            0.0
        } else {
            param.to_unit(v).clamp(0.0, 1.0)
        }
    };
    let (lo, hi, n) = (unit(interval.0), unit(interval.1), unit(null));
    lo - n > margin || n - hi > margin
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bayes_factor_takes_its_error_off() {
        let a = LogEvidence {
            value: 10.0,
            se: 0.3,
        };
        let b = LogEvidence {
            value: 5.0,
            se: 0.4,
        };
        let bf = bayes_factor(a, b, 2.0);
        assert!((bf.two_ln_b - 10.0).abs() < 1e-12);
        assert!((bf.se - 1.0).abs() < 1e-12);
        assert!((bf.lower - 8.0).abs() < 1e-12);
    }

    #[test]
    fn marginal_of_a_uniform_grid() {
        // 0, 1, ..., 1000: mean 500, the 2.5 % quantile at 25 and 97.5 % at 975 exactly.
        let d: Vec<f64> = (0..=1000).map(f64::from).collect();
        let m = marginal(&d);
        assert_eq!(m.mean, 500.0);
        assert_eq!(m.interval, (25.0, 975.0));
        assert!((m.std - (1001.0 * 1002.0 / 12.0f64).sqrt()).abs() < 1e-9);
    }

    #[test]
    fn null_exclusion_inside_and_at_the_bound() {
        let p = Parameter::linear("h", -1.0, 1.0);
        assert!(excludes_null(&p, 0.0, (0.1, 0.5), 0.02));
        assert!(!excludes_null(&p, 0.0, (-0.1, 0.5), 0.02));
        // 0.02 of a width of 2 is 0.04: an interval from 0.03 is too close to the null.
        assert!(!excludes_null(&p, 0.0, (0.03, 0.5), 0.02));
        let c = Parameter::log("cohesion", 1e-3, 1.0);
        assert!(!excludes_null(&c, 0.0, (1.1e-3, 0.5), 0.02));
        assert!(excludes_null(&c, 0.0, (1e-2, 0.5), 0.02));
    }
}
