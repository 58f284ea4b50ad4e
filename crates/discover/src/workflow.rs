//! The workflow driver: calibrate the base, check it, and if it misfits, estimate each
//! candidate's absorbability, calibrate each extension, check it, and decide.

use rand::SeedableRng;
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};
use smectite_calib::{Parameter, Target};

use crate::absorb::{AbsorbSettings, EstimatedAt, Reference, absorbability, prior_centre};
use crate::check::{MIN_REPLICATES, draw_index, predictive_check, settled, systematic_stretches};
use crate::decide::{CandidateEvidence, Thresholds, decide};
use crate::evidence::{bayes_factor, excludes_null, marginal};
use crate::noise::at_target;
use crate::report::{
    CandidateReport, Curve, Disagreement, DiscoveryReport, ModelReport, ParameterReport, Runs,
};
use crate::seeds::derive;
use crate::simulator::Run;
use crate::{Calibration, Calibrator, Candidate, DiscoverError, NoiseModel, Simulator, Variant};

/// What to discover on: the base model kind and its free parameters, the data, the
/// candidates to try (see [`crate::candidate::select`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// The base model kind.
    pub kind: String,
    /// The base model's free parameters.
    pub base: Vec<Parameter>,
    /// The observed curve.
    pub target: Target,
    /// The candidates.
    pub candidates: Vec<Candidate>,
}

/// The workflow's settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DiscoverySettings {
    /// The noise model, the same for every model.
    pub noise: NoiseModel,
    /// The criterion's thresholds.
    pub thresholds: Thresholds,
    /// The most replicate runs of each predictive check; it stops at a batch once it has
    /// passed whatever the rest would give (`check.rs`).
    pub replicates: usize,
    /// The absorbability estimate.
    pub absorb: AbsorbSettings,
    /// The discovery's seed: every run's seed derives from it.
    pub seed: u64,
}

impl DiscoverySettings {
    /// Defaults with the given noise model.
    pub fn new(noise: NoiseModel) -> Self {
        Self {
            noise,
            thresholds: Thresholds::default(),
            replicates: 100,
            absorb: AbsorbSettings::default(),
            seed: 0,
        }
    }
}

/// What the workflow reports as it goes: each stage as it starts (`base calibration`,
/// `base check`, `<candidate> absorbability`, `<candidate> calibration`, `<candidate>
/// absorbability at the posterior mean` when the first estimate failed, `<candidate>
/// check`) with the most runs it will spend.
pub trait Progress {
    /// A stage starts.
    fn stage(&self, name: &str, runs: usize);
}

/// No progress reports.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl Progress for Silent {
    fn stage(&self, _name: &str, _runs: usize) {}
}

/// The most runs an absorbability estimate spends: the extension's curve and every
/// re-fit evaluation, each over every seed.
fn absorb_budget(settings: &DiscoverySettings) -> usize {
    settings.absorb.seeds * (1 + settings.absorb.budget)
}

/// The most runs a discovery spends when the base misfits (every candidate calibrated
/// and checked, and each absorbability estimate failed once at the prior's centre, which
/// costs its seeds' runs, then made at the posterior mean); with a passing base, it stops
/// after the absorbability estimates.
pub fn expected_runs(
    calibrator: &dyn Calibrator,
    problem: &Problem,
    settings: &DiscoverySettings,
) -> usize {
    let d = problem.base.len();
    let base = calibrator.budget(d) + settings.replicates;
    let candidates: usize = problem
        .candidates
        .iter()
        .map(|c| {
            settings.absorb.seeds
                + absorb_budget(settings)
                + calibrator.budget(d + c.extra.len())
                + settings.replicates
        })
        .sum();
    base + candidates
}

/// Runs the discovery.
pub fn discover(
    sim: &dyn Simulator,
    calibrator: &dyn Calibrator,
    problem: &Problem,
    settings: &DiscoverySettings,
) -> Result<DiscoveryReport, DiscoverError> {
    discover_with_progress(sim, calibrator, problem, settings, &Silent)
}

/// [`discover`], announcing each stage to `progress`.
pub fn discover_with_progress(
    sim: &dyn Simulator,
    calibrator: &dyn Calibrator,
    problem: &Problem,
    settings: &DiscoverySettings,
    progress: &dyn Progress,
) -> Result<DiscoveryReport, DiscoverError> {
    validate(problem, settings)?;
    let t = &settings.thresholds;
    let target = &problem.target;
    let base_variant = Variant {
        kind: &problem.kind,
        effect: None,
    };
    progress.stage("base calibration", calibrator.budget(problem.base.len()));
    let base_cal = calibrator.calibrate(
        sim,
        base_variant,
        &problem.base,
        target,
        &settings.noise,
        derive(settings.seed, 10, 0),
    )?;
    progress.stage("base check", settings.replicates);
    let base = model_report(
        sim,
        base_variant,
        &problem.base,
        &[],
        &base_cal,
        problem,
        settings,
        0,
    )?;
    let base_passes = base.p_value >= t.p_value;
    let base_mean: Vec<f64> = base.parameters.iter().map(|p| p.posterior.mean).collect();
    let mut reports = Vec::with_capacity(problem.candidates.len());
    let mut evidence = Vec::new();
    for (i, c) in problem.candidates.iter().enumerate() {
        let stage = 1 + i as u64;
        let seeds: Vec<u64> = (0..settings.absorb.seeds as u64)
            .map(|k| derive(settings.seed, 40 + stage, k))
            .collect();
        progress.stage(
            &format!("{} absorbability", c.name),
            absorb_budget(settings),
        );
        let centre = prior_centre(c);
        let reference = Reference {
            at: EstimatedAt::PriorCentre,
            base: &base_mean,
            effect: &centre,
        };
        // The same estimate at either reference: the prior's centre, then where it fits.
        let absorb_at = |reference: Reference<'_>| {
            absorbability(
                sim,
                &problem.kind,
                &problem.base,
                reference,
                c,
                target,
                &settings.noise,
                &seeds,
                settings.absorb.budget,
                t.absorb_chi2,
            )
        };
        let absorb = absorb_at(reference);
        let mut report = CandidateReport {
            name: c.name.clone(),
            description: c.description.clone(),
            absorbability: absorb,
            model: None,
            over_base: None,
            qualifies: false,
        };
        if !base_passes {
            let variant = Variant {
                kind: &problem.kind,
                effect: Some(&c.name),
            };
            let mut params = problem.base.clone();
            params.extend(c.extra.iter().map(|e| e.prior.clone()));
            let nulls: Vec<Option<f64>> = c.extra.iter().map(|e| e.null).collect();
            progress.stage(
                &format!("{} calibration", c.name),
                calibrator.budget(params.len()),
            );
            let cal = calibrator.calibrate(
                sim,
                variant,
                &params,
                target,
                &settings.noise,
                derive(settings.seed, 10, stage),
            )?;
            progress.stage(&format!("{} check", c.name), settings.replicates);
            let m = model_report(
                sim, variant, &params, &nulls, &cal, problem, settings, stage,
            )?;
            if report.absorbability.is_none() {
                // The extension failed at its prior's centre: ask again where it fits.
                let mean: Vec<f64> = m.parameters.iter().map(|p| p.posterior.mean).collect();
                let (base_at, effect) = mean.split_at(problem.base.len());
                progress.stage(
                    &format!("{} absorbability at the posterior mean", c.name),
                    absorb_budget(settings),
                );
                let reference = Reference {
                    at: EstimatedAt::PosteriorMean,
                    base: base_at,
                    effect,
                };
                report.absorbability = absorb_at(reference);
            }
            let over_base = bayes_factor(m.log_evidence, base.log_evidence, t.se_factor);
            let e = CandidateEvidence {
                name: c.name.clone(),
                over_base,
                log_evidence: m.log_evidence,
                excludes_null: off_the_null(&m.parameters),
                absorbable: report.absorbability.as_ref().map(|a| a.absorbable),
                passes_check: m.p_value >= t.p_value,
            };
            report.qualifies = e.qualifies(t);
            report.over_base = Some(over_base);
            report.model = Some(m);
            evidence.push(e);
        }
        reports.push(report);
    }
    let decision = decide(base.p_value, &evidence, t);
    let after_name = decision
        .effect
        .clone()
        .or_else(|| decision.between.first().cloned());
    let after = after_name
        .as_ref()
        .and_then(|n| reports.iter().find(|r| &r.name == n))
        .and_then(|r| r.model.as_ref());
    Ok(DiscoveryReport {
        verdict: decision.verdict,
        effect: decision.effect.clone(),
        between: decision.between.clone(),
        reason: decision.reason.clone(),
        gap_before: base.gap,
        gap_after: after.map(|m| m.gap),
        model_kind: problem.kind.clone(),
        data: Curve {
            x: target.x.clone(),
            y: target.y.clone(),
        },
        noise: settings.noise,
        thresholds: *t,
        disagreement: Disagreement {
            before: base.stretches.clone(),
            after_model: after.map(|m| m.name.clone()),
            after: after.map(|m| m.stretches.clone()).unwrap_or_default(),
        },
        base,
        candidates: reports,
    })
}

/// The inputs' checks: target, noise, settings, parameter names ([`discover`] makes them
/// first; a caller can make them before it spends anything).
pub fn validate(problem: &Problem, settings: &DiscoverySettings) -> Result<(), DiscoverError> {
    problem.target.validate()?;
    settings.noise.validate()?;
    for p in &problem.base {
        p.validate()?;
    }
    let most_extra = problem
        .candidates
        .iter()
        .map(|c| c.extra.len())
        .max()
        .unwrap_or(0);
    let needed = (problem.base.len() + most_extra + 1).max(3);
    if problem.target.x.len() < needed {
        return Err(DiscoverError::field(
            "target",
            format!(
                "{} points; expected at least {needed} (more than the largest model's {} free parameters, and at least 3)",
                problem.target.x.len(),
                needed - 1
            ),
        ));
    }
    if settings.replicates < MIN_REPLICATES {
        return Err(DiscoverError::field(
            "discover.replicates",
            format!(
                "{}; expected at least {MIN_REPLICATES} replicate runs for the predictive check",
                settings.replicates
            ),
        ));
    }
    if settings.absorb.seeds == 0 || settings.absorb.budget < 10 {
        return Err(DiscoverError::field(
            "discover.absorb",
            "expected at least 1 seed and a re-fit budget of at least 10 evaluations",
        ));
    }
    for (i, c) in problem.candidates.iter().enumerate() {
        if !c.kinds.contains(&problem.kind) {
            return Err(DiscoverError::field(
                format!("discover.candidates[{i}]"),
                format!(
                    "candidate `{}` cannot extend model kind `{}`; it extends {}",
                    c.name,
                    problem.kind,
                    c.kinds.join(", ")
                ),
            ));
        }
        for e in &c.extra {
            e.prior.validate()?;
            if problem.base.iter().any(|p| p.name == e.prior.name) {
                return Err(DiscoverError::field(
                    format!("discover.candidates[{i}]"),
                    format!(
                        "`{}` adds `{}`, already a free parameter of the base model; expected a new parameter",
                        c.name, e.prior.name
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Whether a candidate's posterior leaves the base: the base is the point where every
/// extra parameter with a null sits at it, so one extra whose 95 % interval excludes its
/// null excludes that point. A candidate with no null to test (a switch such as `hertz`,
/// or a structural extension such as `micro_porosity`) passes: its Bayes factor over the
/// base is the test against the base.
fn off_the_null(parameters: &[ParameterReport]) -> bool {
    let tested: Vec<bool> = parameters.iter().filter_map(|p| p.excludes_null).collect();
    tested.is_empty() || tested.contains(&true)
}

/// Predictive check and summaries of one calibrated model. `nulls` are the null values of
/// the last `nulls.len()` parameters (a candidate's extras; `None` where it has none).
#[allow(clippy::too_many_arguments)]
fn model_report(
    sim: &dyn Simulator,
    variant: Variant<'_>,
    params: &[Parameter],
    nulls: &[Option<f64>],
    cal: &Calibration,
    problem: &Problem,
    settings: &DiscoverySettings,
    stage: u64,
) -> Result<ModelReport, DiscoverError> {
    let target = &problem.target;
    let t = &settings.thresholds;
    let names: Vec<String> = params.iter().map(|p| p.name.clone()).collect();
    let fail = |problem: &str| DiscoverError::Calibration {
        model: variant.label().into(),
        problem: problem.into(),
    };
    if cal.draws.is_empty() {
        return Err(fail("the calibration returned no posterior draws"));
    }
    let obs_std: Vec<f64> = target
        .y
        .iter()
        .map(|y| settings.noise.observation * y.abs())
        .collect();
    // Replicates in batches, each at a draw spread over the (equally weighted) posterior
    // draws, until the check has passed for good or has run all of them (`check.rs`). The
    // noise of replicate j is the j-th draw of one generator, the same in every batch.
    let most = settings.replicates;
    let mut curves: Vec<Vec<f64>> = Vec::with_capacity(most);
    let mut run = 0;
    let check = loop {
        let batch: Vec<Run> = (run..(run + MIN_REPLICATES).min(most))
            .map(|j| Run {
                values: cal.draws[draw_index(j, cal.draws.len())].clone(),
                seed: derive(settings.seed, 20 + stage, j as u64),
            })
            .collect();
        run += batch.len();
        curves.extend(
            sim.simulate_batch(variant, &names, &batch)
                .into_iter()
                .filter_map(|c| at_target(target, &c?)),
        );
        let mut rng = Pcg64::seed_from_u64(derive(settings.seed, 30 + stage, 0));
        let check = predictive_check(
            &target.y,
            &curves,
            &obs_std,
            settings.noise.common > 0.0,
            &mut rng,
        );
        let passed = check
            .as_ref()
            .is_some_and(|c| settled(c.exceedances, most, t.p_value));
        if passed || run >= most {
            break check;
        }
    }
    .ok_or_else(|| fail("fewer than 3 replicate runs of the predictive check succeeded"))?;
    let first_extra = params.len() - nulls.len();
    let parameters = params
        .iter()
        .enumerate()
        .map(|(j, p)| {
            let column: Vec<f64> = cal.draws.iter().map(|d| d[j]).collect();
            let posterior = marginal(&column);
            let null = if j >= first_extra {
                nulls[j - first_extra]
            } else {
                None
            };
            ParameterReport {
                excludes_null: null.map(|n| excludes_null(p, n, posterior.interval, t.null_margin)),
                prior: p.clone(),
                null,
                posterior,
            }
        })
        .collect();
    Ok(ModelReport {
        name: variant.label().into(),
        log_evidence: cal.log_evidence,
        ess: cal.ess,
        runs: Runs {
            calibration: cal.runs,
            check: run,
        },
        parameters,
        p_value: check.p_value,
        gap: check.gap,
        stretches: systematic_stretches(&target.x, &check.z, t.stretch_z, t.stretch_points),
        predictive_mean: check.mean,
        predictive_std: check.std,
        z: check.z,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn extra(excludes_null: Option<bool>) -> ParameterReport {
        ParameterReport {
            prior: Parameter::linear("x", 0.0, 1.0),
            null: excludes_null.map(|_| 0.0),
            posterior: marginal(&[0.5, 0.6]),
            excludes_null,
        }
    }

    #[test]
    fn one_extra_off_its_null_excludes_the_base_and_no_null_to_test_passes() {
        let (yes, no, untested) = (extra(Some(true)), extra(Some(false)), extra(None));
        assert!(off_the_null(&[no.clone(), yes.clone()]));
        assert!(!off_the_null(&[no.clone(), no.clone()]));
        // A structural extra (no null) neither passes nor fails a tested one.
        assert!(!off_the_null(&[untested.clone(), no]));
        assert!(off_the_null(&[untested.clone(), untested]));
        assert!(off_the_null(&[]));
    }
}
