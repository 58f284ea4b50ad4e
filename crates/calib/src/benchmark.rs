//! Calibration problems with exactly known posteriors and evidence, each a small simulator
//! behind the same interface as a DEM run (physical parameters + run seed → curve), and the
//! score of a posterior against the exact one.
//!
//! Every problem observes a curve at 12 points, `x_j = 10^(2 t_j)`, `t_j = j/11`, generated
//! from a known truth with 1 % multiplicative noise (a fixed seed per problem), and is
//! calibrated with the known noise: the relative variance `σ = 1e-4` of the filter's
//! likelihood `N(y_obs, σ·diag(y_obs²))`. The prior is uniform on each box. The exact
//! posterior and `ln Z` come from midpoint quadrature on a grid over the box (two- and
//! three-parameter problems), or, for the five-parameter `synthetic` problem of
//! `data/synthetic`, the moments of its `reference.json` (2²² Sobol points) and `ln Z` from
//! 2¹⁹ scrambled Halton points over the prior (its standard error is reported).

use rand::RngExt;
use rand_distr::StandardNormal;
use rand_pcg::Pcg64;

use crate::curve::{SimCurve, Target};
use crate::params::{Parameter, unit_to_physical, unit_to_scaled};
use crate::posterior::PosteriorSummary;
use crate::qmc::scrambled_halton;
use crate::synthetic;

/// The known observation noise: 1 % relative standard deviation.
pub const SIGMA: f64 = 1e-4;
/// The relative noise of the stochastic problem's simulator (per point, per run).
pub const SIMULATOR_NOISE: f64 = 0.01;

/// One benchmark problem.
#[derive(Debug, Clone)]
pub struct Problem {
    /// Short name (one line of the benchmark each).
    pub name: &'static str,
    /// Free parameters and their boxes (the prior).
    pub params: Vec<Parameter>,
    /// The observed curve.
    pub target: Target,
    /// The likelihood's known relative variance.
    pub sigma: f64,
    /// The exact posterior.
    pub exact: Exact,
    model: Model,
}

/// An exact posterior, in scaled space (log10 for log-scale parameters).
#[derive(Debug, Clone, PartialEq)]
pub struct Exact {
    /// Mean per parameter.
    pub mean: Vec<f64>,
    /// Standard deviation per parameter.
    pub std: Vec<f64>,
    /// The separated modes of one parameter, if the posterior has them.
    pub modes: Option<ExactModes>,
    /// Natural log of the evidence.
    pub log_evidence: f64,
    /// Standard error of `log_evidence` (0 for quadrature, whose error is far smaller).
    pub log_evidence_se: f64,
}

/// The modes of one parameter, split at a known point.
#[derive(Debug, Clone, PartialEq)]
pub struct ExactModes {
    /// Index of the parameter.
    pub param: usize,
    /// Its modes by increasing mean: (mass, mean, std), scaled space.
    pub modes: Vec<(f64, f64, f64)>,
}

/// The simulators.
#[derive(Debug, Clone, Copy)]
enum Model {
    /// `y_j = f(θ, t_j)`.
    Analytic(fn(&[f64], f64) -> f64),
    /// `y_j = f(θ, t_j)·(1 + SIMULATOR_NOISE·ε_j)`, ε drawn from the run seed.
    Stochastic(fn(&[f64], f64) -> f64),
    /// The synthetic oedometric curve of [`synthetic`].
    Synthetic,
}

/// `t_j` of the analytic problems' 12 observed points.
fn grid_t() -> Vec<f64> {
    (0..12).map(|j| j as f64 / 11.0).collect()
}

/// `t = log10(x) / 2` (the analytic problems observe x in [1, 100]).
fn t_of(x: f64) -> f64 {
    x.log10() / 2.0
}

/// A curved ridge: the data fix `b − a²` tightly and `a` loosely.
fn banana(p: &[f64], x: f64) -> f64 {
    let t = t_of(x);
    1.0 + 0.05 * (p[1] - p[0] * p[0]) * t + 0.01 * p[0] * (1.0 - t)
}

/// Mirror modes in `a` (the curve depends on `a²`, and weakly on `a`).
fn mirror(p: &[f64], x: f64) -> f64 {
    let t = t_of(x);
    1.0 + 0.02 * (p[0] * p[0] - 1.0) * t
        + 0.002 * p[0] * (1.0 - t)
        + 0.05 * (p[1] - 0.5) * (1.0 - t).powi(2)
}

/// `c` moves the curve by at most 0.3 % (a third of the noise): weakly identified.
fn weak(p: &[f64], x: f64) -> f64 {
    let t = t_of(x);
    1.0 + 0.1 * p[0] * t + 0.08 * p[1] * (1.0 - t) + 0.003 * p[2] * t * t
}

/// Linear in both; the truth of `a` sits on its lower bound.
fn bound(p: &[f64], x: f64) -> f64 {
    let t = t_of(x);
    1.0 + 0.05 * p[0] * t + 0.05 * p[1] * (1.0 - t)
}

/// `e` alone, moving the curve by at most 0.3 %.
fn faint(p: &[f64], x: f64) -> f64 {
    1.0 + 0.003 * p[0] * t_of(x) * t_of(x)
}

/// Points of the five-parameter problem: block `k` of 12 at x = 12k + 1 … 12k + 12.
const BLOCK: usize = 12;

/// The five-parameter problem's curve: a banana in (a, b) on points 1–12, mirror modes in
/// (c, d) on 13–24 and a faint e on 25–36, each block the two-parameter curve at
/// `t = (x − 1 mod 12)/11`. The likelihood factorises by block, so its exact posterior is the
/// product of three low-dimensional quadratures.
fn five(p: &[f64], x: f64) -> f64 {
    let i = x.round() as usize - 1;
    let at = 10f64.powf(2.0 * (i % BLOCK) as f64 / (BLOCK - 1) as f64);
    match i / BLOCK {
        0 => banana(&p[0..2], at),
        1 => mirror(&p[2..4], at),
        _ => faint(&p[4..5], at),
    }
}

/// Linear in both (the stochastic problem's mean curve).
fn plane(p: &[f64], x: f64) -> f64 {
    let t = t_of(x);
    1.0 + 0.1 * p[0] * t + 0.08 * p[1] * (1.0 - t)
}

impl Problem {
    /// Runs the simulator at physical parameters `p` with run seed `seed`.
    pub fn simulate(&self, p: &[f64], seed: u64) -> Option<SimCurve> {
        let mut y = self.mean_curve(p);
        if let Model::Stochastic(_) = self.model {
            let mut rng = Pcg64::new(u128::from(seed), 0x5157_6f63_6861_7374);
            for v in &mut y {
                let e: f64 = rng.sample(StandardNormal);
                *v *= 1.0 + SIMULATOR_NOISE * e;
            }
        }
        Some(SimCurve {
            x: self.target.x.clone(),
            y,
        })
    }

    /// The noise-free curve at the target's abscissae.
    fn mean_curve(&self, p: &[f64]) -> Vec<f64> {
        match self.model {
            Model::Analytic(f) | Model::Stochastic(f) => {
                self.target.x.iter().map(|&x| f(p, x)).collect()
            }
            Model::Synthetic => {
                synthetic::void_ratio_ordered(&self.target.x, &[p[0], p[1], p[2], p[3], p[4]])
            }
        }
    }

    /// The exact log-likelihood at physical parameters `p` (for the stochastic problem, of
    /// the simulator's noise convolved with the observation noise: point j has relative
    /// variance `σ + τ²(f_j/y_j)²`, the expectation over runs of the filter's likelihood).
    fn log_likelihood(&self, p: &[f64]) -> f64 {
        let tau = 2.0 * std::f64::consts::PI;
        self.mean_curve(p)
            .iter()
            .zip(&self.target.y)
            .map(|(f, y)| {
                let r = (f - y) / y.abs();
                let v = match self.model {
                    Model::Stochastic(_) => self.sigma + (SIMULATOR_NOISE * f / y).powi(2),
                    _ => self.sigma,
                };
                -0.5 * (tau * v).ln() - y.abs().ln() - 0.5 * r * r / v
            })
            .sum()
    }
}

/// The suite: banana, mirror modes, a weak parameter, a bound, a stochastic simulator, and
/// the shared synthetic problem.
pub fn suite() -> Vec<Problem> {
    let lin = |n: &str, lo: f64, hi: f64| Parameter::linear(n, lo, hi);
    let mut out = vec![
        analytic(
            "banana",
            vec![lin("a", -2.0, 2.0), lin("b", -1.0, 5.0)],
            Model::Analytic(banana),
            &[0.5, 0.75],
            1,
            None,
        ),
        analytic(
            "mirror_modes",
            vec![lin("a", -2.0, 2.0), lin("b", 0.0, 1.0)],
            Model::Analytic(mirror),
            &[1.0, 0.3],
            2,
            Some((0, 0.5)),
        ),
        analytic(
            "weak_parameter",
            vec![lin("a", 0.0, 1.0), lin("b", 0.0, 1.0), lin("c", 0.0, 1.0)],
            Model::Analytic(weak),
            &[0.4, 0.6, 0.5],
            3,
            None,
        ),
        analytic(
            "prior_bound",
            vec![lin("a", 0.0, 1.0), lin("b", 0.0, 1.0)],
            Model::Analytic(bound),
            &[0.0, 0.5],
            4,
            None,
        ),
        analytic(
            "stochastic",
            vec![lin("a", 0.0, 1.0), lin("b", 0.0, 1.0)],
            Model::Stochastic(plane),
            &[0.3, 0.7],
            5,
            None,
        ),
    ];
    let five = five_parameter(&out[0], &out[1]);
    out.push(five);
    out.push(synthetic_problem());
    out
}

/// The five-parameter problem from the banana's and the mirror modes' targets and exact
/// posteriors, and a faint parameter's block (truth 0.5) on its own quadrature.
fn five_parameter(banana_p: &Problem, mirror_p: &Problem) -> Problem {
    let lin = |n: &str, lo: f64, hi: f64| Parameter::linear(n, lo, hi);
    let faint_p = analytic(
        "faint",
        vec![lin("e", 0.0, 1.0)],
        Model::Analytic(faint),
        &[0.5],
        6,
        None,
    );
    let blocks = [banana_p, mirror_p, &faint_p];
    let names = ["a", "b", "c", "d", "e"];
    let params: Vec<Parameter> = blocks
        .iter()
        .flat_map(|b| b.params.iter())
        .zip(names)
        .map(|(p, n)| Parameter {
            name: n.into(),
            ..p.clone()
        })
        .collect();
    let cat = |f: &dyn Fn(&Problem) -> Vec<f64>| blocks.iter().flat_map(|b| f(b)).collect();
    let mirror_modes = mirror_p
        .exact
        .modes
        .clone()
        .expect("the mirror problem has modes");
    Problem {
        name: "five_parameter",
        params,
        target: Target {
            x: (1..=3 * BLOCK).map(|i| i as f64).collect(),
            y: cat(&|b| b.target.y.clone()),
            y_err: None,
        },
        sigma: SIGMA,
        exact: Exact {
            mean: cat(&|b| b.exact.mean.clone()),
            std: cat(&|b| b.exact.std.clone()),
            modes: Some(ExactModes {
                param: 2 + mirror_modes.param,
                modes: mirror_modes.modes,
            }),
            log_evidence: blocks.iter().map(|b| b.exact.log_evidence).sum(),
            log_evidence_se: 0.0,
        },
        model: Model::Analytic(five),
    }
}

/// An analytic problem: the target from the truth with 1 % noise (stream `noise_seed`), the
/// exact posterior by quadrature (split into two modes at unit coordinate `split.1` of
/// parameter `split.0` when given).
fn analytic(
    name: &'static str,
    params: Vec<Parameter>,
    model: Model,
    truth: &[f64],
    noise_seed: u64,
    split: Option<(usize, f64)>,
) -> Problem {
    let (Model::Analytic(f) | Model::Stochastic(f)) = model else {
        panic!("{name}: an analytic problem needs an analytic model");
    };
    let mut rng = Pcg64::new(u128::from(noise_seed), 0x7461_7267_6574);
    let t = grid_t();
    let target = Target {
        x: t.iter().map(|t| 10f64.powf(2.0 * t)).collect(),
        y: t.iter()
            .map(|&t| {
                let e: f64 = rng.sample(StandardNormal);
                f(truth, 10f64.powf(2.0 * t)) * (1.0 + 0.01 * e)
            })
            .collect(),
        y_err: None,
    };
    let mut p = Problem {
        name,
        params,
        target,
        sigma: SIGMA,
        exact: Exact {
            mean: vec![],
            std: vec![],
            modes: None,
            log_evidence: 0.0,
            log_evidence_se: 0.0,
        },
        model,
    };
    // 4000, 400² or 120³ midpoints: at least 10 cells per posterior standard deviation.
    let n = [4000, 400, 120][p.params.len() - 1];
    let cells = n_cells(n, p.params.len());
    p.exact = Exact {
        // The sampling formula does not apply to a grid; its error is far below 0.01.
        log_evidence_se: 0.0,
        ..weighted_reference(&p, cells, split)
    };
    p
}

/// Midpoints of an `n^d` grid on the unit cube.
fn n_cells(n: usize, d: usize) -> Vec<Vec<f64>> {
    (0..n.pow(d as u32))
        .map(|mut k| {
            (0..d)
                .map(|_| {
                    let i = k % n;
                    k /= n;
                    (i as f64 + 0.5) / n as f64
                })
                .collect()
        })
        .collect()
}

/// Moments, modes and `ln Z` of the posterior from equally weighted prior points in the unit
/// cube (a quadrature grid or a quasi-random sequence): `Z` is the mean likelihood, the
/// posterior weights are proportional to the likelihood.
fn weighted_reference(p: &Problem, unit: Vec<Vec<f64>>, split: Option<(usize, f64)>) -> Exact {
    let ll: Vec<f64> = unit
        .iter()
        .map(|u| p.log_likelihood(&unit_to_physical(&p.params, u)))
        .collect();
    let top = ll.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let rel: Vec<f64> = ll.iter().map(|l| (l - top).exp()).collect();
    let n = rel.len() as f64;
    let mean_rel = rel.iter().sum::<f64>() / n;
    let var_rel = rel.iter().map(|r| (r - mean_rel).powi(2)).sum::<f64>() / (n - 1.0);
    let total: f64 = rel.iter().sum();
    let w: Vec<f64> = rel.iter().map(|r| r / total).collect();
    let scaled: Vec<Vec<f64>> = unit.iter().map(|u| unit_to_scaled(&p.params, u)).collect();
    let moments = |j: usize, keep: &dyn Fn(&[f64]) -> bool| {
        let (mut m0, mut m1, mut m2) = (0.0, 0.0, 0.0);
        for ((u, s), w) in unit.iter().zip(&scaled).zip(&w) {
            if keep(u) {
                m0 += w;
                m1 += w * s[j];
                m2 += w * s[j] * s[j];
            }
        }
        let mean = m1 / m0;
        (m0, mean, (m2 / m0 - mean * mean).max(0.0).sqrt())
    };
    let d = p.params.len();
    let all = (0..d).map(|j| moments(j, &|_| true)).collect::<Vec<_>>();
    Exact {
        mean: all.iter().map(|m| m.1).collect(),
        std: all.iter().map(|m| m.2).collect(),
        modes: split.map(|(j, at)| ExactModes {
            param: j,
            modes: vec![moments(j, &|u| u[j] < at), moments(j, &|u| u[j] >= at)],
        }),
        log_evidence: top + mean_rel.ln(),
        log_evidence_se: (var_rel / n).sqrt() / mean_rel,
    }
}

/// The shared synthetic problem (`data/synthetic`): its target, the moments of its
/// `reference.json`, and `ln Z` over 2¹⁹ prior points.
fn synthetic_problem() -> Problem {
    let csv = include_str!("../data/synthetic/synthetic_target.csv");
    let (x, y) = csv
        .lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let mut it = l
                .split(',')
                .map(|v| v.trim().parse::<f64>().expect("a number"));
            (it.next().expect("sigma_kPa"), it.next().expect("e"))
        })
        .unzip();
    let mut p = Problem {
        name: "synthetic",
        params: synthetic::search_parameters(),
        target: Target { x, y, y_err: None },
        sigma: SIGMA,
        exact: Exact {
            mean: vec![],
            std: vec![],
            modes: None,
            log_evidence: 0.0,
            log_evidence_se: 0.0,
        },
        model: Model::Synthetic,
    };
    let mut rng = Pcg64::new(0x5359_4e54, 0x0048_4554_4943);
    let own = weighted_reference(&p, scrambled_halton(1 << 19, 5, &mut rng), None);
    let reference: serde_json::Value =
        serde_json::from_str(include_str!("../data/synthetic/reference.json"))
            .expect("reference.json parses");
    let is = &reference["importance_sampling"];
    let keys = ["k1", "log10_rk_c", "rk_t", "mu", "Ds"];
    let get = |field: &str| -> Vec<f64> {
        keys.iter()
            .map(|k| {
                is[field][k]
                    .as_f64()
                    .expect("reference.json holds every moment")
            })
            .collect()
    };
    p.exact = Exact {
        mean: get("posterior_mean_search"),
        std: get("posterior_std_search"),
        ..own
    };
    p
}

/// How a posterior compares with the exact one. For the parameter with modes, one entry per
/// exact mode replaces the parameter's entry in `abs_z` and `std_ratio`.
#[derive(Debug, Clone, PartialEq)]
pub struct Score {
    /// `|mean − exact mean| / exact std` per parameter (per mode), scaled space.
    pub abs_z: Vec<f64>,
    /// `std / exact std` per parameter (per mode).
    pub std_ratio: Vec<f64>,
    /// Largest `|mass − exact mass|` over the exact modes (0 without modes).
    pub mode_mass_err: f64,
    /// `ln Ẑ − ln Z` (`None` if the posterior has no evidence).
    pub log_evidence_err: Option<f64>,
    /// That error in units of the combined standard error.
    pub log_evidence_z: Option<f64>,
}

/// Scores a posterior of `problem`. Each exact mode is matched to the reported mode of that
/// parameter with the nearest mean (a posterior that reports no modes is one mode: its
/// overall moments); an exact mode no reported mode is nearest to gets mass 0.
pub fn score(problem: &Problem, post: &PosteriorSummary) -> Score {
    let ex = &problem.exact;
    let mut abs_z = vec![];
    let mut std_ratio = vec![];
    let mut mode_mass_err: f64 = 0.0;
    for j in 0..problem.params.len() {
        match ex.modes.as_ref().filter(|m| m.param == j) {
            None => {
                abs_z.push(((post.scaled_mean[j] - ex.mean[j]) / ex.std[j]).abs());
                std_ratio.push(post.scaled_std[j] / ex.std[j]);
            }
            Some(em) => {
                let reported: Vec<(f64, f64, f64)> = post
                    .modes
                    .iter()
                    .find(|m| m.name == problem.params[j].name)
                    .map_or_else(
                        || vec![(1.0, post.scaled_mean[j], post.scaled_std[j])],
                        |m| {
                            m.modes
                                .iter()
                                .map(|m| (m.mass, m.scaled_mean, m.scaled_std))
                                .collect()
                        },
                    );
                // Each reported mode belongs to the exact mode nearest its mean.
                let nearest = |mean: f64| {
                    (0..em.modes.len())
                        .min_by(|&a, &b| {
                            (em.modes[a].1 - mean)
                                .abs()
                                .total_cmp(&(em.modes[b].1 - mean).abs())
                        })
                        .expect("exact modes")
                };
                for (k, &(mass, mean, std)) in em.modes.iter().enumerate() {
                    let mine: Vec<&(f64, f64, f64)> =
                        reported.iter().filter(|r| nearest(r.1) == k).collect();
                    let got_mass: f64 = mine.iter().map(|r| r.0).sum();
                    mode_mass_err = mode_mass_err.max((got_mass - mass).abs());
                    match mine.iter().max_by(|a, b| a.0.total_cmp(&b.0)) {
                        Some(r) => {
                            abs_z.push(((r.1 - mean) / std).abs());
                            std_ratio.push(r.2 / std);
                        }
                        None => {
                            abs_z.push(f64::INFINITY);
                            std_ratio.push(0.0);
                        }
                    }
                }
            }
        }
    }
    let err = post.log_evidence.map(|l| l - ex.log_evidence);
    let se = post
        .log_evidence_se
        .map(|s| (s * s + ex.log_evidence_se * ex.log_evidence_se).sqrt());
    Score {
        abs_z,
        std_ratio,
        mode_mass_err,
        log_evidence_err: err,
        log_evidence_z: err.zip(se).map(|(e, s)| e / s),
    }
}

/// The median of `v` (the mean of the middle two for an even count), as the
/// benchmark examples report their per-seed figures.
pub fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}
