//! Proposals: the distributions batches are drawn from, their densities on the unit cube
//! (where the prior is uniform), and the fit of the next one: a Gaussian mixture on the
//! tempered weights plus a Gauss–Newton component and the emulator's, fitted in the
//! settings' fit space (the logit of the cube by default; truncated to the cube in the others).

use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use crate::emulator::{Emulator, n_terms};
use crate::linearise::{linearised_posterior, prior_stand_in};
use crate::mixture::{GaussianMixture, Prepared, fit_selected, log_sum_exp};
use crate::params::{Parameter, fit_space_log_jacobian, from_fit_space, to_fit_space};
use crate::qmc::scrambled_halton;
use crate::samples::{Pending, Sample};
use crate::settings::{FilterSettings, MixtureSpace};
use crate::weights::{Weighed, effective_sample_size, sigma_for_ess, weights};

/// Particles of the emulated posterior (its mixture is fitted to them).
pub const EMULATOR_PARTICLES: usize = 2048;

/// A distribution new samples were drawn from, with the number drawn.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Proposal {
    /// Samples drawn from it.
    pub count: usize,
    /// Which distribution.
    pub kind: ProposalKind,
}

/// The distributions a batch can be drawn from (densities on the unit cube).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum ProposalKind {
    /// Uniform on the cube (the quasi-random first design, or defensive draws).
    Uniform,
    /// A Gaussian mixture in a fit space, truncated to the box.
    Mixture {
        /// The mixture, in the coordinates of `space`.
        mixture: GaussianMixture,
        /// Its mass inside the box (the truncation's normaliser; 1 in the logit space).
        mass_in_cube: f64,
        /// The coordinates the mixture lives in.
        #[serde(default)]
        space: MixtureSpace,
    },
}

/// Diagnostics of a proposal step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProposalInfo {
    /// σ of the weights the mixture was fitted to (≥ the posterior σ when tempering).
    pub sigma: f64,
    /// Effective sample size of those weights.
    pub ess: f64,
    /// Mixture components (0 when the fit failed and the batch fell back to uniform).
    pub components: usize,
}

/// Every proposal of a state, ready for density evaluation.
pub(crate) struct Densities<'a> {
    params: &'a [Parameter],
    prepared: Vec<Option<(Prepared, f64, MixtureSpace)>>,
    /// Each proposal's share of all draws, as a log.
    log_shares: Vec<f64>,
}

impl<'a> Densities<'a> {
    /// Factorises each mixture once.
    pub(crate) fn new(params: &'a [Parameter], proposals: &[Proposal]) -> Self {
        let total: usize = proposals.iter().map(|p| p.count).sum();
        let log_shares = proposals
            .iter()
            .map(|p| (p.count as f64 / total as f64).ln())
            .collect();
        let prepared = proposals
            .iter()
            .map(|p| match &p.kind {
                ProposalKind::Uniform => None,
                ProposalKind::Mixture {
                    mixture,
                    mass_in_cube,
                    space,
                } => mixture.prepare().map(|m| (m, mass_in_cube.ln(), *space)),
            })
            .collect();
        Self {
            params,
            prepared,
            log_shares,
        }
    }

    /// Log-density at `u` of the pooled proposal `Σ_k (n_k/n) q_k`, the deterministic
    /// mixture every sample so far was drawn from.
    pub(crate) fn log_pooled(&self, u: &[f64]) -> f64 {
        let terms: Vec<f64> = self
            .log_shares
            .iter()
            .enumerate()
            .map(|(k, s)| s + self.log_density(k, u))
            .collect();
        log_sum_exp(&terms)
    }

    /// Log-density of proposal `k` at the unit-cube point `u` (the Jacobian of the fit
    /// space included, so that every density is on the prior's unit cube).
    pub(crate) fn log_density(&self, k: usize, u: &[f64]) -> f64 {
        match &self.prepared[k] {
            None => 0.0,
            Some((m, ln_mass, space)) => {
                let v = to_fit_space(self.params, *space, u);
                m.log_density(&v) - ln_mass + fit_space_log_jacobian(self.params, *space, u)
            }
        }
    }
}

/// Fits the proposal mixture for `iteration` to the weighed `samples`, appends the
/// distributions it draws from to `proposals` and returns the batch drawn.
pub(crate) fn propose(
    params: &[Parameter],
    s: &FilterSettings,
    iteration: usize,
    samples: &[Sample],
    proposals: &mut Vec<Proposal>,
    weighed: &[Weighed],
    sigma: f64,
) -> (Vec<Pending>, ProposalInfo) {
    let sigma_p = if s.temper_proposal {
        let floor = s.ess_target * s.samples_per_iteration as f64;
        sigma.max(sigma_for_ess(weighed, floor).unwrap_or(sigma))
    } else {
        sigma
    };
    let w = weights(weighed, sigma_p);
    let ess = effective_sample_size(&w);
    let mut rng = iteration_rng(s.seed, iteration);
    let n = s.samples_per_iteration;
    let n_uniform = ((s.defensive_fraction * n as f64).round() as usize).min(n);
    let (pts, w_fit): (Vec<Vec<f64>>, Vec<f64>) = samples
        .iter()
        .zip(&w)
        .filter(|(_, w)| **w > 0.0)
        .map(|(smp, w)| (to_fit_space(params, s.mixture_space, &smp.unit), *w))
        .unzip();
    let fitted = fit_selected(
        &pts,
        &w_fit,
        s.max_components,
        s.select_components_by_bic,
        ess,
        &mut rng,
    )
    .map(|m| with_linearised(m, params, s, samples, &w, sigma));
    let emulated = emulated_posterior(params, s, samples, weighed, sigma, &mut rng);
    let fitted = blend(fitted, emulated, s.emulator_weight)
        .map(|m| m.inflated(s.proposal_inflation))
        .and_then(|m| {
            let p = m.prepare()?;
            let mass = p.mass_in_box(s.mixture_space, &mut rng);
            let draws = p.sample_in_box(n - n_uniform, s.mixture_space, &mut rng)?;
            let draws = draws
                .iter()
                .map(|v| from_fit_space(params, s.mixture_space, v))
                .collect::<Vec<_>>();
            Some((m, mass, draws))
        })
        .filter(|(_, _, draws)| !draws.is_empty());
    let components = fitted.as_ref().map_or(0, |f| f.0.weights.len());
    let mut units = Vec::with_capacity(n);
    // A degenerate fit (e.g. one surviving sample) leaves the whole batch to uniform draws.
    if let Some((mixture, mass_in_cube, draws)) = fitted {
        proposals.push(Proposal {
            count: draws.len(),
            kind: ProposalKind::Mixture {
                mixture,
                mass_in_cube,
                space: s.mixture_space,
            },
        });
        let k = proposals.len() - 1;
        units.extend(draws.into_iter().map(|u| (k, u)));
    }
    let n_rest = n - units.len();
    if n_rest > 0 {
        proposals.push(Proposal {
            count: n_rest,
            kind: ProposalKind::Uniform,
        });
        let k = proposals.len() - 1;
        units.extend(
            scrambled_halton(n_rest, params.len(), &mut rng)
                .into_iter()
                .map(|u| (k, u)),
        );
    }
    let pending = units
        .into_iter()
        .map(|(proposal, unit)| Pending { proposal, unit })
        .collect();
    (
        pending,
        ProposalInfo {
            sigma: sigma_p,
            ess,
            components,
        },
    )
}

/// Adds the Gauss–Newton (Laplace) component at the posterior σ, weighted
/// `settings.linearised_weight`, fitted on the samples carrying tempered weight `w`.
fn with_linearised(
    mut m: GaussianMixture,
    params: &[Parameter],
    settings: &FilterSettings,
    samples: &[Sample],
    w: &[f64],
    sigma: f64,
) -> GaussianMixture {
    let lambda = settings.linearised_weight;
    if lambda <= 0.0 {
        return m;
    }
    let (mut pts, mut res, mut ww) = (vec![], vec![], vec![]);
    for (s, &wi) in samples.iter().zip(w) {
        if let (true, Some(r)) = (wi > 0.0, &s.residuals) {
            pts.push(to_fit_space(params, settings.mixture_space, &s.unit));
            res.push(r.clone());
            ww.push(wi);
        }
    }
    if let Some((mean, mut cov)) = linearised_posterior(
        &pts,
        &res,
        &ww,
        sigma,
        prior_stand_in(settings.mixture_space),
    ) {
        // A noiseless target drives σ → 0; this jitter (std 1e-7 of the range, far below any
        // posterior width the data can support) keeps the component non-singular.
        (0..cov.len()).for_each(|a| cov[a][a] += 1e-14);
        m.weights.iter_mut().for_each(|v| *v *= 1.0 - lambda);
        m.push(lambda, mean, cov);
    }
    m
}

/// Draws from the posterior of a quadratic emulator of the residuals (fitted to the runs
/// near the posterior, `2 × terms` effective), at relative variance `sigma`, as a mixture
/// fitted in the fit space. `None` if the emulator cannot be fitted.
fn emulated_posterior(
    params: &[Parameter],
    s: &FilterSettings,
    samples: &[Sample],
    weighed: &[Weighed],
    sigma: f64,
    rng: &mut Pcg64,
) -> Option<GaussianMixture> {
    if s.emulator_weight <= 0.0 {
        return None;
    }
    let misfits: Vec<Option<f64>> = weighed.iter().map(|w| w.misfit).collect();
    let ess = 2.0 * n_terms(params.len()) as f64;
    let em = Emulator::fit_local(samples, &misfits, sigma, ess)?;
    // Where the quadratic is only an approximation its error adds to the noise, so that the
    // emulated posterior is not narrower than the emulator can tell.
    let draws: Vec<Vec<f64>> = em
        .sample_posterior(sigma + em.error_variance(), EMULATOR_PARTICLES, rng)
        .iter()
        .map(|u| to_fit_space(params, s.mixture_space, u))
        .collect();
    let n = draws.len();
    let fit = fit_selected(
        &draws,
        &vec![1.0 / n as f64; n],
        s.max_components,
        s.select_components_by_bic,
        n as f64,
        rng,
    )?;
    if s.emulator_kernels > 0 {
        return kernel_mixture(&draws, s.emulator_kernels, fit);
    }
    Some(fit)
}

/// A kernel density estimate of equally weighted `draws` as a mixture: one Gaussian on each
/// of `k` draws taken at an even stride (the draws of a resampled SMC come in no particular
/// order), each with the covariance of the component of `fit` (the mixture fitted to the
/// draws) it belongs to times Silverman's `h² = (4 / ((d + 2) k))^(2/(d+4))`: separated modes
/// keep their own widths, and no kernel spans the valley between them. The kernels share
/// their component's covariance, so the mixture stores `fit`'s few covariances, not `k`.
fn kernel_mixture(draws: &[Vec<f64>], k: usize, fit: GaussianMixture) -> Option<GaussianMixture> {
    let n = draws.len();
    let k = k.min(n);
    let d = draws[0].len() as f64;
    let h2 = (4.0 / ((d + 2.0) * k as f64)).powf(2.0 / (d + 4.0));
    let prepared = fit.prepare()?;
    let means: Vec<Vec<f64>> = (0..k).map(|i| draws[i * n / k].clone()).collect();
    let covariance_of = means
        .iter()
        .map(|m| fit.covariance_of[prepared.nearest_component(m)])
        .collect();
    Some(
        GaussianMixture {
            weights: vec![1.0 / k as f64; k],
            means,
            covariances: fit.covariances,
            covariance_of,
        }
        .inflated(h2),
    )
}

/// `(1 − λ)·a + λ·b` as one mixture (whichever exists when only one does).
fn blend(
    a: Option<GaussianMixture>,
    b: Option<GaussianMixture>,
    lambda: f64,
) -> Option<GaussianMixture> {
    match (a, b) {
        (Some(mut a), Some(b)) => {
            a.weights.iter_mut().for_each(|v| *v *= 1.0 - lambda);
            a.extend(b, lambda);
            Some(a)
        }
        (a, b) => a.or(b),
    }
}

/// The generator of one iteration: the campaign seed selects the state, the iteration the
/// stream, so iterations never share random numbers and each replays on its own.
pub(crate) fn iteration_rng(seed: u64, iteration: usize) -> Pcg64 {
    Pcg64::new(
        u128::from(seed) ^ 0xcafe_f00d_d15e_a5e5,
        0x0a02_bdbf_7bb3_c0a7_ac28_fa16_a64a_bf96 + iteration as u128,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_distr::StandardNormal;

    /// The density on the cube, at `u`, of one Gaussian fitted in `space` to uniform draws on
    /// [0, 1] and inflated as the filter inflates it (1.5).
    fn fitted_density(space: MixtureSpace, u: f64) -> f64 {
        let params = [Parameter::linear("a", 0.0, 1.0)];
        let mut rng = Pcg64::seed_from_u64(7);
        let pts: Vec<Vec<f64>> = (0..4000)
            .map(|_| to_fit_space(&params, space, &[rng.random::<f64>()]))
            .collect();
        let w = vec![1.0 / 4000.0; 4000];
        let m = fit_selected(&pts, &w, 1, false, 4000.0, &mut rng)
            .unwrap()
            .inflated(1.5);
        let mass = m.prepare().unwrap().mass_in_box(space, &mut rng);
        let proposal = Proposal {
            count: 1,
            kind: ProposalKind::Mixture {
                mixture: m,
                mass_in_cube: mass,
                space,
            },
        };
        Densities::new(&params, &[proposal])
            .log_density(0, &[u])
            .exp()
    }

    /// The log-density at `x` of `m`.
    fn log_density_of(m: &GaussianMixture, x: &[f64]) -> f64 {
        m.prepare().unwrap().log_density(x)
    }

    /// Kernels on 512 of `draws` over a mixture of at most 3 components fitted to them.
    fn kernels_on(draws: &[Vec<f64>], rng: &mut Pcg64) -> (GaussianMixture, GaussianMixture) {
        let n = draws.len();
        let w = vec![1.0 / n as f64; n];
        let fit = fit_selected(draws, &w, 3, true, n as f64, rng).unwrap();
        (kernel_mixture(draws, 512, fit.clone()).unwrap(), fit)
    }

    #[test]
    fn kernels_store_their_components_covariances_once() {
        // 512 kernels on two separated clusters: the mixture stores the fit's covariances (one
        // per component), each scaled by h², and every kernel points at its cluster's.
        let mut rng = Pcg64::seed_from_u64(13);
        let draws: Vec<Vec<f64>> = (0..2048)
            .map(|i| {
                let c = if i % 2 == 0 { -1.0 } else { 1.0 };
                let e: f64 = rng.sample(StandardNormal);
                vec![c + 0.1 * e]
            })
            .collect();
        let (kernels, fit) = kernels_on(&draws, &mut rng);
        assert_eq!((kernels.weights.len(), fit.covariances.len()), (512, 2));
        assert_eq!(kernels.covariances.len(), fit.covariances.len());
        let h2 = (4.0 / (3.0 * 512.0_f64)).powf(2.0 / 5.0);
        let prepared = fit.prepare().unwrap();
        for (k, mean) in kernels.means.iter().enumerate() {
            let own = fit.covariance(prepared.nearest_component(mean))[0][0];
            assert_eq!(kernels.covariance(k)[0][0], h2 * own);
        }
    }

    #[test]
    fn kernels_follow_a_curved_ridge_that_gaussians_cut_across() {
        // 2048 draws along y = x² (x ~ N(0, 1), 0.1 of scatter in y). A point on the arm,
        // (1.5, 2.25), and one inside the parabola where no draw lies, (0, 3): the kernels
        // (bandwidth h ≈ 0.35 of a component's std) give the arm e^2.3 = 10 times the density
        // of the empty point at least, where one to three Gaussians give it about as much or less.
        let mut rng = Pcg64::seed_from_u64(11);
        let draws: Vec<Vec<f64>> = (0..2048)
            .map(|_| {
                let x: f64 = rng.sample(StandardNormal);
                let e: f64 = rng.sample(StandardNormal);
                vec![x, x * x + 0.1 * e]
            })
            .collect();
        let (kernels, fit) = kernels_on(&draws, &mut rng);
        let (arm, empty) = ([1.5, 2.25], [0.0, 3.0]);
        assert!(log_density_of(&kernels, &arm) - log_density_of(&kernels, &empty) > 2.3);
        assert!(log_density_of(&fit, &arm) - log_density_of(&fit, &empty) < 2.3);
    }

    #[test]
    fn kernels_keep_the_valley_between_separated_modes_empty() {
        // Two clusters of 1024 draws, std 0.1, at x = ±1: a kernel with the draws' overall
        // covariance (std ≈ 1 in x) would fill the valley at 0; with its own cluster's
        // covariance the valley, 10 cluster stds from either mode, keeps under e^-20 of a
        // mode's density (a kernel of std 0.035 there is 28 of its stds away).
        let mut rng = Pcg64::seed_from_u64(12);
        let draws: Vec<Vec<f64>> = (0..2048)
            .map(|i| {
                let c = if i < 1024 { -1.0 } else { 1.0 };
                vec![
                    c + 0.1 * rng.sample::<f64, _>(StandardNormal),
                    0.1 * rng.sample::<f64, _>(StandardNormal),
                ]
            })
            .collect();
        let (kernels, _) = kernels_on(&draws, &mut rng);
        let mode = log_density_of(&kernels, &[1.0, 0.0]);
        assert!(log_density_of(&kernels, &[0.0, 0.0]) < mode - 20.0);
    }

    #[test]
    fn a_logit_fit_to_a_uniform_marginal_keeps_its_density_at_the_faces() {
        // Fitted in the cube, N(1/2, 1.5/12) truncated to [0, 1] has 1.34 at the centre and
        // 0.55 at u = 0.025 (the face band's middle). In the logit space the uniform is the
        // logistic (std π/√3 = 1.81, ×1.22 inflated): 0.72 at the centre and about 1.9 at
        // u = 0.025. 4000 draws fix the fitted std to about 1 %, so 0.7 and 1.0 are safe
        // margins on either side of the faces' 0.55 and 1.9.
        for u in [0.025, 0.975] {
            assert!(fitted_density(MixtureSpace::Scaled, u) < 0.7);
            assert!(fitted_density(MixtureSpace::Logit, u) > 1.0);
        }
        assert!((fitted_density(MixtureSpace::Scaled, 0.5) - 1.34).abs() < 0.05);
        assert!((fitted_density(MixtureSpace::Logit, 0.5) - 0.72).abs() < 0.05);
    }
}
