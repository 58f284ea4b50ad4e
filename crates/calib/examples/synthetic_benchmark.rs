//! Runs the filter on the synthetic problem of `data/synthetic` over several seeds and
//! compares each posterior with the exact one (`reference.json`), as
//! `shared/bench/grainlearning/RESULTS.md` does for GrainLearning.
//!
//! `cargo run --release -p smectite-calib --example synthetic_benchmark -- --seeds 10 --budget 140`
//!
//! `--seeds N` runs seeds 0..N−1, `--seeds A..B` seeds A to B inclusive. Besides the moments,
//! it prints per parameter and face how the runs cover the box's faces (the bands within 5 %
//! of a bound): the exact posterior's mass there, the final weights' share (median and mean
//! over seeds), the share of the runs that lie there and the Kish ESS of the weights there;
//! and a bootstrap over the seeds of each median std ratio and of `std_ratio_min`.
//!
//! Options (defaults are `FilterSettings::default()`): `--iterations K` (the budget is split
//! into K equal batches), `--sigma residual|marginal|ess|fixed:<σ>`, `--weighting dm|batch|last`,
//! `--components K`, `--ess F`, `--linearised F`, `--space scaled|physical|logit`, `--no-bic`, `--inflation F`, `--no-temper`, `--defensive F`, `--emulator F`, `--kernels K`, `--replicates F`, `--gl`
//! (GrainLearning-like preset), `--fail F` / `--short F` (fractions of runs that fail or
//! stop at 70 % of the load steps), `--data DIR` (default the crate's `data/synthetic`).
//! An unknown value of `--weighting`, `--space` or `--sigma` is refused.

use std::path::PathBuf;

use smectite_calib::benchmark::median;
use smectite_calib::{
    FilterSettings, MixtureSpace, Next, SigmaRule, SimCurve, Target, Weighting, next_iteration,
    start, synthetic,
};

struct Reference {
    mean: Vec<f64>,
    std: Vec<f64>,
}

/// Simulated infrastructure trouble: the fraction of runs that fail, and of runs that stop
/// short of the last load step.
struct Faults {
    fail: f64,
    short: f64,
}

/// A uniform number in [0, 1) from (seed, call index) (splitmix64), so faults replay.
fn unit_hash(seed: u64, call: u64) -> f64 {
    let mut z = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ call.wrapping_add(0x6a09_e667_f3bc_c909);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    (z ^ (z >> 31)) as f64 / 2f64.powi(64)
}

struct RunResult {
    abs_z: Vec<f64>,
    std_ratio: Vec<f64>,
    best_rmse: f64,
    calls: usize,
    ess: f64,
    sigma: f64,
    /// Per parameter and face (lower, upper): the final weights' share, the share of
    /// successful runs, and the Kish effective size of the weights, in the face band.
    face_weight: Vec<[f64; 2]>,
    face_runs: Vec<[f64; 2]>,
    face_ess: Vec<[f64; 2]>,
}

/// Half-width of a face band, as a fraction of the box (unit cube).
const FACE_BAND: f64 = 0.05;

/// The face band `u` lies in: `Some(0)` near the lower bound, `Some(1)` near the upper one.
fn face_band(u: f64) -> Option<usize> {
    if u < FACE_BAND {
        Some(0)
    } else if u > 1.0 - FACE_BAND {
        Some(1)
    } else {
        None
    }
}

/// Bootstrap resamples of the seeds for the spread of a median over seeds.
const BOOTSTRAP: usize = 4000;

/// The bootstrap over seeds of the per-parameter medians (`values[seed][param]`): for each
/// parameter the standard error of its median and the 5 % and 95 % quantiles, and the same
/// for the smallest median over the parameters (the line's `std_ratio_min`).
fn bootstrap_medians(values: &[Vec<f64>]) -> (Vec<[f64; 3]>, [f64; 3]) {
    let (n, d) = (values.len(), values[0].len());
    let mut per: Vec<Vec<f64>> = vec![Vec::with_capacity(BOOTSTRAP); d];
    let mut lowest = Vec::with_capacity(BOOTSTRAP);
    for b in 0..BOOTSTRAP {
        let pick: Vec<usize> = (0..n)
            .map(|i| {
                let u = unit_hash(0xb007 + b as u64, i as u64);
                ((u * n as f64) as usize).min(n - 1)
            })
            .collect();
        let medians: Vec<f64> = (0..d)
            .map(|j| median(&pick.iter().map(|&i| values[i][j]).collect::<Vec<_>>()))
            .collect();
        lowest.push(min(&medians));
        medians.iter().zip(&mut per).for_each(|(m, p)| p.push(*m));
    }
    let spread = |v: &[f64]| {
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt();
        [sd, quantile(v, 0.05), quantile(v, 0.95)]
    };
    (per.iter().map(|v| spread(v)).collect(), spread(&lowest))
}

/// The `q`-quantile of `v` (the nearest rank).
fn quantile(v: &[f64], q: f64) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s[((q * (s.len() - 1) as f64).round() as usize).min(s.len() - 1)]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let opt = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let flag = |name: &str| args.iter().any(|a| a == name);
    let seeds = parse_seeds(&opt("--seeds").unwrap_or_else(|| "10".into()))?;
    let budget: usize = opt("--budget").map_or(Ok(140), |v| v.parse())?;
    let mut settings = if flag("--gl") {
        FilterSettings::grainlearning_like()
    } else {
        FilterSettings::default()
    };
    if let Some(v) = opt("--iterations") {
        settings.max_iterations = v.parse()?;
    }
    settings.samples_per_iteration = budget / settings.max_iterations;
    if let Some(v) = opt("--sigma") {
        settings.sigma_rule = match v.as_str() {
            "residual" => SigmaRule::ResidualVariance,
            "ess" => SigmaRule::EssTarget,
            "marginal" => SigmaRule::Marginal,
            s => SigmaRule::Fixed {
                sigma: s
                    .strip_prefix("fixed:")
                    .ok_or_else(|| {
                        format!("--sigma {s}: expected residual, marginal, ess or fixed:<σ>")
                    })?
                    .parse()?,
            },
        };
    }
    if let Some(v) = opt("--weighting") {
        settings.weighting = match v.as_str() {
            "last" => Weighting::LastBatch,
            "batch" => Weighting::PerBatchImportance,
            "dm" => Weighting::DeterministicMixture,
            other => return Err(format!("--weighting {other}: expected dm, batch or last").into()),
        };
    }
    if let Some(v) = opt("--components") {
        settings.max_components = v.parse()?;
    }
    if let Some(v) = opt("--inflation") {
        settings.proposal_inflation = v.parse()?;
    }
    if let Some(v) = opt("--linearised") {
        settings.linearised_weight = v.parse()?;
    }
    if let Some(v) = opt("--space") {
        settings.mixture_space = match v.as_str() {
            "physical" => MixtureSpace::Physical,
            "scaled" => MixtureSpace::Scaled,
            "logit" => MixtureSpace::Logit,
            other => {
                return Err(format!("--space {other}: expected scaled, physical or logit").into());
            }
        };
    }
    if let Some(v) = opt("--ess") {
        settings.ess_target = v.parse()?;
    }
    if let Some(v) = opt("--emulator") {
        settings.emulator_weight = v.parse()?;
    }
    if let Some(v) = opt("--kernels") {
        settings.emulator_kernels = v.parse()?;
    }
    if let Some(v) = opt("--replicates") {
        settings.replicate_fraction = v.parse()?;
    }
    if let Some(v) = opt("--defensive") {
        settings.defensive_fraction = v.parse()?;
    }
    settings.select_components_by_bic &= !flag("--no-bic");
    settings.temper_proposal &= !flag("--no-temper");

    let dir = opt("--data")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/synthetic"));
    let target = read_target(&dir.join("synthetic_target.csv"))?;
    let reference = read_reference(&dir.join("reference.json"))?;

    println!(
        "settings: {} x {} samples, sigma {:?}, weighting {:?}, components <= {} (bic {}), inflation {}, temper {}, defensive {}, space {:?}, emulator kernels {}",
        settings.max_iterations,
        settings.samples_per_iteration,
        settings.sigma_rule,
        settings.weighting,
        settings.max_components,
        settings.select_components_by_bic,
        settings.proposal_inflation,
        settings.temper_proposal,
        settings.defensive_fraction,
        settings.mixture_space,
        settings.emulator_kernels
    );
    let faults = Faults {
        fail: opt("--fail").map_or(Ok(0.0), |v| v.parse())?,
        short: opt("--short").map_or(Ok(0.0), |v| v.parse())?,
    };
    let runs: Vec<RunResult> = seeds
        .iter()
        .map(|&seed| {
            run(
                &FilterSettings {
                    seed,
                    ..settings.clone()
                },
                &target,
                &reference,
                &faults,
                flag("--verbose"),
            )
        })
        .collect::<Result<_, _>>()?;

    let names = ["k1", "log10_rk_c", "rk_t", "mu", "D_s"];
    println!(
        "| param | exact mean | exact std | median abs(z) | median std ratio | abs(z) range | std ratio range |"
    );
    println!("|---|---|---|---|---|---|---|");
    let mut med_z = vec![];
    let mut med_r = vec![];
    for (j, name) in names.iter().enumerate() {
        let z: Vec<f64> = runs.iter().map(|r| r.abs_z[j]).collect();
        let r: Vec<f64> = runs.iter().map(|r| r.std_ratio[j]).collect();
        med_z.push(median(&z));
        med_r.push(median(&r));
        println!(
            "| {name} | {:.4} | {:.4} | {:.2} | {:.2} | [{:.2}, {:.2}] | [{:.2}, {:.2}] |",
            reference.mean[j],
            reference.std[j],
            med_z[j],
            med_r[j],
            min(&z),
            max(&z),
            min(&r),
            max(&r)
        );
    }
    let exact_faces = exact_face_mass(&target);
    println!(
        "| param | face | exact mass in band | weight share there: median (mean) | share of runs there | median Kish ESS there |"
    );
    println!("|---|---|---|---|---|---|");
    for (j, name) in names.iter().enumerate() {
        for (f, face) in ["lower", "upper"].iter().enumerate() {
            let w: Vec<f64> = runs.iter().map(|r| r.face_weight[j][f]).collect();
            let n: Vec<f64> = runs.iter().map(|r| r.face_runs[j][f]).collect();
            let e: Vec<f64> = runs.iter().map(|r| r.face_ess[j][f]).collect();
            println!(
                "| {name} | {face} | {:.3} | {:.3} ({:.3}) | {:.3} | {:.1} |",
                exact_faces[j][f],
                median(&w),
                w.iter().sum::<f64>() / w.len() as f64,
                median(&n),
                median(&e)
            );
        }
    }
    let ratios: Vec<Vec<f64>> = runs.iter().map(|r| r.std_ratio.clone()).collect();
    let (per, lowest) = bootstrap_medians(&ratios);
    println!(
        "bootstrap over the {} seeds ({BOOTSTRAP} resamples) of the median std ratio: se [5 %, 95 %]",
        runs.len()
    );
    for (name, [se, lo, hi]) in names.iter().zip(&per) {
        println!("  {name}: {se:.3} [{lo:.3}, {hi:.3}]");
    }
    println!(
        "  std_ratio_min: {:.3} [{:.3}, {:.3}]",
        lowest[0], lowest[1], lowest[2]
    );
    let ess: Vec<f64> = runs.iter().map(|r| r.ess).collect();
    let sig: Vec<f64> = runs.iter().map(|r| r.sigma).collect();
    let rmse: Vec<f64> = runs.iter().map(|r| r.best_rmse).collect();
    println!(
        "median final ESS {:.1}, median sigma {:.3e} (1 % noise is 1e-4), best RMSE median {:.5} [{:.5}, {:.5}]",
        median(&ess),
        median(&sig),
        median(&rmse),
        min(&rmse),
        max(&rmse)
    );
    let calls = runs.iter().map(|r| r.calls).max().unwrap_or(0);
    println!(
        "calls={calls} max_median_abs_z={:.3} std_ratio_min={:.3} std_ratio_max={:.3} best_rmse={:.5}",
        max(&med_z),
        min(&med_r),
        max(&med_r),
        median(&rmse)
    );
    Ok(())
}

/// One calibration on the synthetic model; the result is compared in the search space
/// (log10 rk_c), where the reference posterior is given.
fn run(
    settings: &FilterSettings,
    target: &Target,
    reference: &Reference,
    faults: &Faults,
    verbose: bool,
) -> Result<RunResult, Box<dyn std::error::Error>> {
    let params = synthetic::search_parameters();
    let (mut state, mut batch) = start(&params, settings, target)?;
    let mut calls = 0;
    let mut best_rmse = f64::INFINITY;
    loop {
        let results: Vec<Option<SimCurve>> = batch
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let y = synthetic::void_ratio_ordered(&target.x, &[p[0], p[1], p[2], p[3], p[4]]);
                let mse = y
                    .iter()
                    .zip(&target.y)
                    .map(|(a, b)| (a - b) * (a - b))
                    .sum::<f64>()
                    / y.len() as f64;
                let draw = unit_hash(settings.seed, calls as u64 + i as u64);
                if draw < faults.fail {
                    return None;
                }
                if draw < faults.fail + faults.short {
                    // The run stopped at 70 % of the load steps: the filter scores the rest.
                    let k = target.x.len() * 7 / 10;
                    return Some(SimCurve {
                        x: target.x[..k].to_vec(),
                        y: y[..k].to_vec(),
                    });
                }
                best_rmse = best_rmse.min(mse.sqrt());
                Some(SimCurve {
                    x: target.x.clone(),
                    y,
                })
            })
            .collect();
        calls += results.len();
        let out = next_iteration(&state, &results)?;
        state = out.state;
        if verbose {
            let z: Vec<String> = (0..5)
                .map(|j| {
                    format!(
                        "{:+.2}",
                        (out.posterior.scaled_mean[j] - reference.mean[j]) / reference.std[j]
                    )
                })
                .collect();
            let r: Vec<String> = (0..5)
                .map(|j| format!("{:.2}", out.posterior.scaled_std[j] / reference.std[j]))
                .collect();
            println!(
                "  seed {} iter {}: sigma {:.3e} ess {:.1} best rel rmse {:.5} z [{}] ratio [{}] next {:?}",
                settings.seed,
                state.iteration,
                out.posterior.sigma,
                out.posterior.ess,
                out.posterior.most_probable_rel_rmse,
                z.join(" "),
                r.join(" "),
                out.proposal
                    .as_ref()
                    .map(|p| (p.sigma, p.ess, p.components))
            );
        }
        match out.next {
            Next::Proposals(p) => batch = p,
            Next::Stop(_) => {
                let post = out.posterior;
                let n_ok = state.samples.iter().filter(|s| s.misfit.is_some()).count();
                let mut face_weight = vec![[0.0; 2]; 5];
                let mut face_runs = vec![[0.0; 2]; 5];
                let mut face_w2 = vec![[0.0; 2]; 5];
                let ok_weights = state.samples.iter().zip(&post.weights);
                for (s, w) in ok_weights.filter(|(s, _)| s.misfit.is_some()) {
                    for j in 0..5 {
                        if let Some(f) = face_band(s.unit[j]) {
                            face_weight[j][f] += w;
                            face_w2[j][f] += w * w;
                            face_runs[j][f] += 1.0 / n_ok as f64;
                        }
                    }
                }
                let face_ess = face_weight
                    .iter()
                    .zip(&face_w2)
                    .map(|(w, w2)| {
                        std::array::from_fn(|f| {
                            if w2[f] > 0.0 {
                                w[f] * w[f] / w2[f]
                            } else {
                                0.0
                            }
                        })
                    })
                    .collect();
                if verbose {
                    println!(
                        "  seed {} face bands (lower, upper): weight share {:.3?} run share {:.3?}",
                        settings.seed, face_weight, face_runs
                    );
                }
                return Ok(RunResult {
                    face_weight,
                    face_runs,
                    face_ess,
                    abs_z: (0..5)
                        .map(|j| {
                            ((post.scaled_mean[j] - reference.mean[j]) / reference.std[j]).abs()
                        })
                        .collect(),
                    std_ratio: (0..5)
                        .map(|j| post.scaled_std[j] / reference.std[j])
                        .collect(),
                    best_rmse,
                    calls,
                    ess: post.ess,
                    sigma: post.sigma,
                });
            }
        }
    }
}

/// The exact posterior's mass in each parameter's face bands (known noise σ = 1e-4, uniform
/// prior on the box), by importance sampling from the prior with 2²² pseudo-random points
/// (the exact posterior's effective sample is then about 6400: standard error ≈ 0.004 on a
/// mass of 0.1).
fn exact_face_mass(target: &Target) -> Vec<[f64; 2]> {
    use rand::{RngExt, SeedableRng};
    let params = synthetic::search_parameters();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
    let (mut total, mut inside) = (0.0, [[0.0; 2]; 5]);
    for _ in 0..1 << 22 {
        let u: [f64; 5] = std::array::from_fn(|_| rng.random::<f64>());
        let p: Vec<f64> = params
            .iter()
            .zip(&u)
            .map(|(p, &v)| p.from_unit(v))
            .collect();
        let y = synthetic::void_ratio_ordered(&target.x, &[p[0], p[1], p[2], p[3], p[4]]);
        let s: f64 = y
            .iter()
            .zip(&target.y)
            .map(|(a, b)| ((a - b) / b).powi(2))
            .sum();
        // The best misfit is about 1.5e-3 (S/2σ ≈ 8): the unshifted weight cannot underflow there.
        let w = (-0.5 * s / smectite_calib::benchmark::SIGMA).exp();
        total += w;
        for j in 0..5 {
            if let Some(f) = face_band(u[j]) {
                inside[j][f] += w;
            }
        }
    }
    inside.iter().map(|v| v.map(|m| m / total)).collect()
}

/// `N` (seeds 0..N−1) or `A..B` (inclusive).
fn parse_seeds(v: &str) -> Result<Vec<u64>, Box<dyn std::error::Error>> {
    let Some((a, b)) = v.split_once("..") else {
        return Ok((0..v.parse::<u64>()?).collect());
    };
    let (a, b): (u64, u64) = (a.parse()?, b.parse()?);
    if b < a {
        return Err(format!("--seeds {v}: the last seed is below the first").into());
    }
    Ok((a..=b).collect())
}

fn read_target(path: &std::path::Path) -> Result<Target, Box<dyn std::error::Error>> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let (mut x, mut y) = (vec![], vec![]);
    for line in text.lines().skip(1).filter(|l| !l.trim().is_empty()) {
        let mut it = line.split(',');
        x.push(
            it.next()
                .ok_or("missing sigma_kPa")?
                .trim()
                .parse::<f64>()?,
        );
        y.push(it.next().ok_or("missing e")?.trim().parse::<f64>()?);
    }
    Ok(Target { x, y, y_err: None })
}

fn read_reference(path: &std::path::Path) -> Result<Reference, Box<dyn std::error::Error>> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let v: serde_json::Value = serde_json::from_str(&text)?;
    let is = &v["importance_sampling"];
    let keys = ["k1", "log10_rk_c", "rk_t", "mu", "Ds"];
    let get = |field: &str| -> Result<Vec<f64>, String> {
        keys.iter()
            .map(|k| {
                is[field][k]
                    .as_f64()
                    .ok_or(format!("reference.json: {field}.{k} missing"))
            })
            .collect()
    };
    Ok(Reference {
        mean: get("posterior_mean_search")?,
        std: get("posterior_std_search")?,
    })
}

fn min(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::INFINITY, f64::min)
}

fn max(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}
