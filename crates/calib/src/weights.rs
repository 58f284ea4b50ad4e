//! Posterior weights in log space, their effective sample size, and the σ that makes the
//! effective sample size reach a target.

/// One weighed sample: its misfit `S` (sum of squared relative residuals; `None` = failed
/// run) and the log of its importance correction (`ln prior − ln proposal`, 0 for none).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weighed {
    /// Misfit S, or `None` for a failed run (weight 0).
    pub misfit: Option<f64>,
    /// Log importance correction.
    pub log_correction: f64,
}

/// Normalised weights `w_i ∝ exp(−S_i / (2σ) + c_i)` for the Gaussian likelihood with
/// covariance `σ·diag(y_obs²)` (its normalising constant is common to all samples). Failed
/// samples get 0. All zeros if no sample succeeded.
pub fn weights(samples: &[Weighed], sigma: f64) -> Vec<f64> {
    normalise(samples, |m| -0.5 * m / sigma)
}

/// Normalised weights with the noise level integrated out under Jeffreys' prior
/// `p(σ) ∝ 1/σ`: `∫ σ^(−m/2) exp(−S/(2σ)) dσ/σ ∝ S^(−m/2)`, so `w_i ∝ S_i^(−m/2) e^(c_i)`
/// for `m` observed points.
pub fn marginal_weights(samples: &[Weighed], m: usize) -> Vec<f64> {
    normalise(samples, |s| -0.5 * m as f64 * s.max(f64::MIN_POSITIVE).ln())
}

/// `w_i ∝ exp(log_lik(S_i) + c_i)`, normalised; failed samples 0; all zeros if none succeeded.
fn normalise(samples: &[Weighed], log_lik: impl Fn(f64) -> f64) -> Vec<f64> {
    let logw: Vec<f64> = samples
        .iter()
        .map(|s| {
            s.misfit
                .map_or(f64::NEG_INFINITY, |m| log_lik(m) + s.log_correction)
        })
        .collect();
    // Shift by the largest log-weight (exact) rather than the log-sum (rounded at its magnitude).
    let top = logw.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if top == f64::NEG_INFINITY {
        return vec![0.0; samples.len()];
    }
    let rel: Vec<f64> = logw.iter().map(|l| (l - top).exp()).collect();
    let total: f64 = rel.iter().sum();
    rel.iter().map(|r| r / total).collect()
}

/// The importance estimate of the evidence `Z = ∫ L(θ) prior(θ) dθ` from every sample drawn,
/// `Ẑ = (1/n) Σ_i exp(ln L_i + c_i)` (failed runs contribute 0 but count in `n`), as `ln Ẑ`
/// with its Monte Carlo standard error (delta method: `se(Ẑ)/Ẑ`, the terms treated as
/// independent). `log_lik` is the full log-likelihood of a misfit, normalising constants
/// included. `None` if no sample succeeded.
pub fn log_evidence(samples: &[Weighed], log_lik: impl Fn(f64) -> f64) -> Option<(f64, f64)> {
    let terms: Vec<f64> = samples
        .iter()
        .map(|s| {
            s.misfit
                .map_or(f64::NEG_INFINITY, |m| log_lik(m) + s.log_correction)
        })
        .collect();
    let top = terms.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if top == f64::NEG_INFINITY || !top.is_finite() {
        return None;
    }
    let n = terms.len() as f64;
    let rel: Vec<f64> = terms.iter().map(|t| (t - top).exp()).collect();
    let mean = rel.iter().sum::<f64>() / n;
    let var = rel.iter().map(|r| (r - mean) * (r - mean)).sum::<f64>() / (n - 1.0).max(1.0);
    Some((top + mean.ln(), (var / n).sqrt() / mean))
}

/// Kish's effective sample size `1 / Σ w²` of normalised weights (0 if all are 0).
pub fn effective_sample_size(w: &[f64]) -> f64 {
    let s: f64 = w.iter().map(|v| v * v).sum();
    if s > 0.0 { 1.0 / s } else { 0.0 }
}

/// The σ at which the effective sample size reaches `target` (a count), by bisection on
/// ln σ (ESS grows with σ). When even σ → ∞ cannot reach the target (the corrections alone
/// are too uneven) the largest σ searched is returned.
pub fn sigma_for_ess(samples: &[Weighed], target: f64) -> Option<f64> {
    let misfits: Vec<f64> = samples.iter().filter_map(|s| s.misfit).collect();
    let lo_m = misfits.iter().copied().fold(f64::INFINITY, f64::min);
    let hi_m = misfits.iter().copied().fold(0.0, f64::max);
    if misfits.is_empty() {
        return None;
    }
    // The bracket spans from where only the best sample counts to where all misfits are
    // negligible against σ; a misfit of 0 (a perfect fit) needs an absolute floor.
    let mut a = (lo_m.max(1e-300) * 1e-6).ln();
    let mut b = (hi_m.max(1e-300) * 1e6).ln();
    let ess = |ln_sigma: f64| effective_sample_size(&weights(samples, ln_sigma.exp()));
    if ess(b) <= target {
        return Some(b.exp());
    }
    if ess(a) >= target {
        return Some(a.exp());
    }
    // 200 halvings of a bracket < 1000 wide reach machine precision on ln σ.
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if ess(m) < target { a = m } else { b = m }
    }
    Some((0.5 * (a + b)).exp())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plain(misfits: &[f64]) -> Vec<Weighed> {
        misfits
            .iter()
            .map(|&m| Weighed {
                misfit: Some(m),
                log_correction: 0.0,
            })
            .collect()
    }

    #[test]
    fn weights_by_hand_in_log_space() {
        // S = 0 and S = 2 at σ = 1: w ∝ 1 and e^-1, i.e. 1/(1+e^-1) and e^-1/(1+e^-1).
        let w = weights(&plain(&[0.0, 2.0]), 1.0);
        let e = (-1f64).exp();
        assert!((w[0] - 1.0 / (1.0 + e)).abs() < 1e-15 && (w[1] - e / (1.0 + e)).abs() < 1e-15);
        // Misfits of 1e5 at σ = 1 underflow in linear space (e^-50000) but not here.
        let w = weights(&plain(&[1e5, 1e5 + 2.0]), 1.0);
        assert!((w[0] - 1.0 / (1.0 + e)).abs() < 1e-15);
        // A correction of ln 2 doubles a sample's weight; a failure gets 0.
        let s = [
            Weighed {
                misfit: Some(1.0),
                log_correction: 2f64.ln(),
            },
            Weighed {
                misfit: Some(1.0),
                log_correction: 0.0,
            },
            Weighed {
                misfit: None,
                log_correction: 0.0,
            },
        ];
        let w = weights(&s, 1.0);
        assert!((w[0] - 2.0 / 3.0).abs() < 1e-15 && w[2] == 0.0);
    }

    #[test]
    fn marginal_weights_by_hand() {
        // m = 2 points: w ∝ 1/S, so S = 1 and S = 3 weigh 3/4 and 1/4.
        let w = marginal_weights(&plain(&[1.0, 3.0]), 2);
        assert!((w[0] - 0.75).abs() < 1e-15 && (w[1] - 0.25).abs() < 1e-15);
    }

    #[test]
    fn evidence_by_hand() {
        // Two samples with ln L + c = 0 and ln 3: Ẑ = (1 + 3)/2 = 2; terms 1 and 3 have sample
        // variance 2, so se(Ẑ) = sqrt(2/2) = 1 and the log's error is 1/2.
        let s = [
            Weighed {
                misfit: Some(0.0),
                log_correction: 0.0,
            },
            Weighed {
                misfit: Some(0.0),
                log_correction: 3f64.ln(),
            },
        ];
        let (lz, se) = log_evidence(&s, |_| 0.0).unwrap();
        assert!((lz - 2f64.ln()).abs() < 1e-14 && (se - 0.5).abs() < 1e-14);
        // A failed run counts in n: Ẑ halves.
        let s = [
            s[0],
            Weighed {
                misfit: None,
                log_correction: 0.0,
            },
        ];
        let (lz, _) = log_evidence(&s, |_| -1e4).unwrap();
        assert!((lz - (-1e4 - 2f64.ln())).abs() < 1e-10);
    }

    #[test]
    fn ess_by_hand() {
        assert!((effective_sample_size(&[0.25; 4]) - 4.0).abs() < 1e-12);
        // (0.5, 0.5, 0): 1 / 0.5 = 2.
        assert!((effective_sample_size(&[0.5, 0.5, 0.0]) - 2.0).abs() < 1e-12);
    }

    #[test]
    fn sigma_search_hits_a_hand_computed_root() {
        // Two samples, S = 0 and S = 2: w1/w0 = r = e^(-1/σ), ESS fraction = (1+r)² / (2(1+r²)).
        // Target fraction 0.9 (ESS 1.8) ⇒ r = 0.5 (the root of 0.8 r² − 2r + 0.8 = 0 below 1), σ = −1/ln r.
        let r = (2.0 - (4.0f64 - 4.0 * 0.8 * 0.8).sqrt()) / 1.6;
        assert!((r - 0.5).abs() < 1e-15);
        let sigma = sigma_for_ess(&plain(&[0.0, 2.0]), 1.8).unwrap();
        assert!((sigma - (-1.0 / r.ln())).abs() < 1e-9 * sigma, "{sigma}");
        let w = weights(&plain(&[0.0, 2.0]), sigma);
        assert!((effective_sample_size(&w) / 2.0 - 0.9).abs() < 1e-9);
        assert!(
            sigma_for_ess(
                &[Weighed {
                    misfit: None,
                    log_correction: 0.0
                }],
                0.3
            )
            .is_none()
        );
    }
}
