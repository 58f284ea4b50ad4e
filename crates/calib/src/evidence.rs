//! The evidence `Z = ∫ L(θ) prior(θ) dθ` under the settings' noise model, estimated from
//! the runs by importance sampling, with the residual emulator as a control variate.
//!
//! The plain estimate `(1/n) Σ L_i/q(θ_i)` over the runs is unbiased, but in several
//! dimensions its weights are heavy-tailed: a few hundred runs rarely reach the tails of a
//! curved ridge or the far side of a lesser mode, so a typical estimate falls below Z and
//! its sample variance does not show it. The emulated likelihood `L̃` (the quadratic
//! residual emulator of [`crate::emulator`]) costs no run, so its integral `Z̃` is estimated
//! from many draws of the same pooled proposal; the runs then only estimate the correction
//! `(1/n) Σ (L_i − L̃_i)/q(θ_i)`, which is small wherever the emulator is right. The sum is
//! unbiased whatever the emulator; of the two estimates the one with the smaller standard
//! error is reported. The draws come from the runs' proposals broadened (covariances ×2,
//! untruncated), so that they reach the tails the runs rarely do.

use rand::RngExt;
use rand_pcg::Pcg64;

use crate::curve::Target;
use crate::emulator::{Emulator, n_terms};
use crate::mixture::{Prepared, log_sum_exp};
use crate::params::{Parameter, fit_space_log_jacobian, from_fit_space, to_fit_space};
use crate::proposal::{Proposal, ProposalKind};
use crate::samples::Sample;
use crate::settings::MixtureSpace;
use crate::settings::{FilterSettings, SigmaRule, Weighting};
use crate::weights::{Weighed, log_evidence};

/// Emulator draws per run for `Z̃`.
const DRAWS_PER_RUN: usize = 128;
/// Covariance factor of the proposals `Z̃`'s draws come from: broader than the runs', so
/// that the cheap draws reach the tails the runs rarely do.
const DRAW_INFLATION: f64 = 2.0;

/// The full log-likelihood of a misfit `S` under the settings' noise model: the Gaussian
/// `N(y_obs, σ·diag(scale²))` (scale `|y_obs|`, or `y_err`: [`Target::scale`]) with σ
/// fixed, or with σ integrated out under Jeffreys' prior `dσ/σ` (improper: `ln Z` is then
/// defined up to a constant shared by every model fitted to the same target, which is what
/// a comparison needs). `None` for a σ chosen from the data or the ESS (it would differ
/// between models) and for weights without an importance correction (`last_batch`).
pub(crate) fn log_likelihood(
    settings: &FilterSettings,
    target: &Target,
) -> Option<Box<dyn Fn(f64) -> f64>> {
    if settings.weighting == Weighting::LastBatch {
        return None;
    }
    let m = target.x.len() as f64;
    let log_scale = target.log_scale_sum();
    let tau = 2.0 * std::f64::consts::PI;
    match settings.sigma_rule {
        SigmaRule::Fixed { sigma } => Some(Box::new(move |s| {
            -0.5 * m * (tau * sigma).ln() - log_scale - 0.5 * s / sigma
        })),
        // ∫ (2πσ)^(−m/2) e^(−S/2σ) dσ/σ = Γ(m/2) (πS)^(−m/2).
        SigmaRule::Marginal => Some(Box::new(move |s| {
            ln_gamma(0.5 * m)
                - 0.5 * m * (std::f64::consts::PI * s.max(f64::MIN_POSITIVE)).ln()
                - log_scale
        })),
        SigmaRule::ResidualVariance | SigmaRule::EssTarget => None,
    }
}

/// The runs an evidence estimate is computed from.
pub(crate) struct Runs<'a> {
    pub params: &'a [Parameter],
    pub proposals: &'a [Proposal],
    pub samples: &'a [Sample],
    /// Each sample's misfit and importance correction (`−ln q`).
    pub weighed: &'a [Weighed],
}

/// `ln Ẑ` and its standard error: the plain importance estimate, or the control-variate
/// one (see the module documentation) when its standard error is smaller. `sigma` localises
/// the emulator's fit as the proposal's does; `rng` draws the emulator's sample.
pub(crate) fn best_log_evidence(
    runs: &Runs,
    log_lik: &dyn Fn(f64) -> f64,
    sigma: f64,
    rng: &mut Pcg64,
) -> Option<(f64, f64)> {
    let plain = log_evidence(runs.weighed, log_lik)?;
    match control_variate(runs, log_lik, sigma, rng) {
        Some(cv) if cv.1 < plain.1 => Some(cv),
        _ => Some(plain),
    }
}

/// `Ẑ = Z̃ + (1/n) Σ_i (L_i − L̃_i)/q(θ_i)` as `ln Ẑ` with its standard error (the draws'
/// and the runs' variances added); `None` if the emulator cannot be fitted, the pooled
/// proposal cannot be sampled, or the estimate is not positive.
fn control_variate(
    runs: &Runs,
    log_lik: &dyn Fn(f64) -> f64,
    sigma: f64,
    rng: &mut Pcg64,
) -> Option<(f64, f64)> {
    let misfits: Vec<Option<f64>> = runs.weighed.iter().map(|w| w.misfit).collect();
    let ess = 2.0 * n_terms(runs.params.len()) as f64;
    let em = Emulator::fit_local(runs.samples, &misfits, sigma, ess)?;
    let mut scratch = vec![];
    let mut log_emulated = |u: &[f64]| log_lik(em.misfit(u, &mut scratch));
    // Log terms of the runs (L_i and L̃_i, both over q) and of the draws (L̃ over g).
    let run_terms: Vec<(f64, f64)> = runs
        .samples
        .iter()
        .zip(runs.weighed)
        .map(|(s, w)| {
            let l = w.misfit.map_or(f64::NEG_INFINITY, log_lik);
            (
                l + w.log_correction,
                log_emulated(&s.unit) + w.log_correction,
            )
        })
        .collect();
    let broad = Broadened::new(runs.params, runs.proposals)?;
    let draw_terms: Vec<f64> = broad
        .sample(DRAWS_PER_RUN, rng)
        .iter()
        .map(|u| {
            u.as_ref().map_or(f64::NEG_INFINITY, |u| {
                log_emulated(u) - broad.log_density(u)
            })
        })
        .collect();
    let top = run_terms
        .iter()
        .flat_map(|(a, b)| [*a, *b])
        .chain(draw_terms.iter().copied())
        .fold(f64::NEG_INFINITY, f64::max);
    if !top.is_finite() {
        return None;
    }
    let diffs: Vec<f64> = run_terms
        .iter()
        .map(|(a, b)| (a - top).exp() - (b - top).exp())
        .collect();
    let draws: Vec<f64> = draw_terms.iter().map(|t| (t - top).exp()).collect();
    let (md, vd) = mean_and_variance_of_mean(&diffs);
    let (mz, vz) = mean_and_variance_of_mean(&draws);
    let z = mz + md;
    (z > 0.0 && z.is_finite()).then(|| (top + z.ln(), (vz + vd).sqrt() / z))
}

/// The pooled proposal with every mixture's covariances scaled by [`DRAW_INFLATION`] and left
/// untruncated (a draw outside the cube has prior 0 and counts as a zero term), each
/// proposal's share that of its runs.
struct Broadened<'a> {
    params: &'a [Parameter],
    /// Per proposal: its runs, and its broadened mixture (`None`: uniform on the cube).
    parts: Vec<(usize, Option<(Prepared, MixtureSpace)>)>,
    log_shares: Vec<f64>,
}

impl<'a> Broadened<'a> {
    /// `None` if a broadened covariance cannot be factorised.
    fn new(params: &'a [Parameter], proposals: &[Proposal]) -> Option<Self> {
        let total: usize = proposals.iter().map(|p| p.count).sum();
        let parts = proposals
            .iter()
            .map(|p| {
                let m = match &p.kind {
                    ProposalKind::Uniform => None,
                    ProposalKind::Mixture { mixture, space, .. } => {
                        Some((mixture.clone().inflated(DRAW_INFLATION).prepare()?, *space))
                    }
                };
                Some((p.count, m))
            })
            .collect::<Option<Vec<_>>>()?;
        let log_shares = proposals
            .iter()
            .map(|p| (p.count as f64 / total as f64).ln())
            .collect();
        Some(Self {
            params,
            parts,
            log_shares,
        })
    }

    /// `per_run × n_k` draws from each part k, as unit-cube points (`None` outside the cube).
    fn sample(&self, per_run: usize, rng: &mut Pcg64) -> Vec<Option<Vec<f64>>> {
        let d = self.params.len();
        let mut out = vec![];
        for (count, part) in &self.parts {
            for _ in 0..per_run * count {
                out.push(match part {
                    None => Some((0..d).map(|_| rng.random::<f64>()).collect()),
                    Some((m, space)) => {
                        let v = m.sample(rng);
                        space
                            .contains(&v)
                            .then(|| from_fit_space(self.params, *space, &v))
                    }
                });
            }
        }
        out
    }

    /// Log-density at the unit-cube point `u`.
    fn log_density(&self, u: &[f64]) -> f64 {
        let terms: Vec<f64> = self
            .parts
            .iter()
            .zip(&self.log_shares)
            .map(|((_, part), share)| {
                share
                    + part.as_ref().map_or(0.0, |(m, space)| {
                        m.log_density(&to_fit_space(self.params, *space, u))
                            + fit_space_log_jacobian(self.params, *space, u)
                    })
            })
            .collect();
        log_sum_exp(&terms)
    }
}

/// The generator of the emulator's draws after `iteration`: a stream of its own, so the
/// summary stays a pure function of the state.
pub(crate) fn evidence_rng(seed: u64, iteration: usize) -> Pcg64 {
    Pcg64::new(
        u128::from(seed) ^ 0x6576_6964_656e_6365,
        0x5a17_e3c4_9b0d_2f61_8e3a_c5d7_1b49_f02d + iteration as u128,
    )
}

/// The mean of `v` and the variance of that mean (sample variance over n).
fn mean_and_variance_of_mean(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (mean, var / n)
}

/// ln Γ(x) for x > 0 (Lanczos, g = 7, 9 terms: relative error below 1e-13).
fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.9999999999998099,
        676.5203681218851,
        -1259.1392167224028,
        771.3234287776531,
        -176.6150291621406,
        12.507343278686905,
        -0.13857109526572012,
        9.984369578019572e-6,
        1.5056327351493116e-7,
    ];
    if x < 0.5 {
        // Reflection: Γ(x) Γ(1 − x) = π / sin(πx).
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let t = x + G + 0.5;
    let a = C[1..]
        .iter()
        .enumerate()
        .fold(C[0], |acc, (i, c)| acc + c / (x + i as f64 + 1.0));
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::qmc::scrambled_halton;

    #[test]
    fn an_exact_emulator_leaves_only_the_cheap_draws_error() {
        // r(u) = (u − 0.5)/0.05 on [0, 1] with L = e^(−r²/2): Z = 0.05·√(2π)·erf(10/√2) ≈
        // 0.05·√(2π) (the erf is 1 − 2e-23). 40 uniform runs: the plain estimate's relative
        // error is sqrt((1/p − 1)/40) ≈ 0.42 (p = Z, the fraction of the cube under the peak);
        // the linear residual is in the emulator's basis, so the correction terms vanish and
        // only the 128 × 40 uniform draws' error, sqrt((1/p − 1)/5120) ≈ 0.037, is left.
        let mut rng = Pcg64::new(7, 8);
        let params = [Parameter::linear("a", 0.0, 1.0)];
        let samples: Vec<Sample> = scrambled_halton(40, 1, &mut rng)
            .into_iter()
            .map(|u| {
                let r = vec![(u[0] - 0.5) / 0.05];
                Sample {
                    iteration: 0,
                    proposal: 0,
                    physical: u.clone(),
                    unit: u,
                    misfit: Some(r[0] * r[0]),
                    residuals: Some(r),
                    covers_target: true,
                }
            })
            .collect();
        let weighed: Vec<Weighed> = samples
            .iter()
            .map(|s| Weighed {
                misfit: s.misfit,
                log_correction: 0.0,
            })
            .collect();
        let proposals = [Proposal {
            count: 40,
            kind: ProposalKind::Uniform,
        }];
        let runs = Runs {
            params: &params,
            proposals: &proposals,
            samples: &samples,
            weighed: &weighed,
        };
        let log_lik = |s: f64| -0.5 * s;
        let exact = (0.05 * (2.0 * std::f64::consts::PI).sqrt()).ln();
        let plain = log_evidence(&weighed, log_lik).unwrap();
        let (lz, se) = control_variate(&runs, &log_lik, 1.0, &mut rng).unwrap();
        assert!((0.3..0.6).contains(&plain.1), "plain se {}", plain.1);
        assert!((0.025..0.05).contains(&se), "control-variate se {se}");
        assert!((lz - exact).abs() < 3.0 * se, "{lz} against {exact} ± {se}");
        assert!(best_log_evidence(&runs, &log_lik, 1.0, &mut rng).unwrap().1 < plain.1);
    }

    #[test]
    fn ln_gamma_matches_factorials_and_the_half_integer_value() {
        // Γ(5) = 24, Γ(1) = 1, Γ(1/2) = √π, Γ(10.5) = 9.5·8.5·…·0.5·√π.
        assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-13);
        assert!(ln_gamma(1.0).abs() < 1e-13);
        let sqrt_pi = std::f64::consts::PI.sqrt();
        assert!((ln_gamma(0.5) - sqrt_pi.ln()).abs() < 1e-13);
        let g = (0..10).map(|k| 0.5 + k as f64).product::<f64>() * sqrt_pi;
        assert!((ln_gamma(10.5) - g.ln()).abs() < 1e-12);
    }
}
