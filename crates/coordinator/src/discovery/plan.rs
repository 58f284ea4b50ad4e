//! A discovery's plan, from its request: the criterion's problem and settings, the
//! calibrator, the simulator noise, the targets (one, or several whose joint curve the
//! workflow sees: [`super::joint`]) with every variant's job on each, every check
//! `smectite discover` makes before a run (each error names its field), and [`execute`],
//! which measures the scatter if asked and runs the workflow over any [`Simulator`]: the
//! same code in-process and on the coordinator.

use super::joint::{Joint, TargetSimulator};
use super::variants::{DEFAULT_MICRO_POROSITY_PRESET, Variants, kind};
use smectite_api::{
    CalibratorKind, CreateDiscovery, DiscoverSpec, FilterSpec, MAX_DISCOVERY_RUNS, ModelSpec,
    ParameterSpec, Scale, ScatterKind, SimulatorNoiseSpec, TargetSpec, for_target, scoped,
};
use smectite_calib::{Parameter, Target, joint_target};
use smectite_discover::Candidate;
use smectite_discover::candidate::{catalogue, select};
use smectite_discover::noise::{Scatter, simulator_scatter};
use smectite_discover::seeds::derive;
use smectite_discover::{
    Calibrator, DiscoveryReport, DiscoverySettings, FilterCalibrator, LaplaceImportance,
    NoiseModel, Point, Problem, Progress, Simulator, Variant, discover_with_progress,
    expected_runs, validate,
};
use std::collections::BTreeMap;

/// The seed stage of the simulator-scatter runs (the workflow's own stages are below 100).
const SCATTER_STAGE: u64 = 100;

/// The simulator part of the noise model: given, or measured before the discovery.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SimulatorNoise {
    /// A relative std.
    Given(f64),
    /// Measured by this many runs of the base model at its prior's centre.
    Measure {
        /// Runs of the measurement.
        runs: usize,
    },
}

/// Which calibrator each model is calibrated with.
#[derive(Debug, Clone, PartialEq)]
pub enum CalibratorChoice {
    /// The iterative Bayesian filter with the `[filter]` budget.
    Filter(FilterCalibrator),
    /// Importance sampling from a Laplace approximation (cheap simulators).
    Laplace(LaplaceImportance),
}

impl CalibratorChoice {
    /// The calibrator.
    pub fn get(&self) -> &dyn Calibrator {
        match self {
            Self::Filter(c) => c,
            Self::Laplace(c) => c,
        }
    }
}

/// One target of a discovery: its name, its observed curve and every variant's job on it.
#[derive(Debug, Clone)]
pub struct PlanTarget {
    /// The name (`target` for a single `[target]`).
    pub name: String,
    /// The observed curve.
    pub curve: Target,
    /// The job of every variant on this target.
    pub variants: Variants,
}

/// A checked discovery.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The criterion's problem (its target the targets' joint one).
    pub problem: Problem,
    /// The targets, in order.
    pub targets: Vec<PlanTarget>,
    /// Their observed curves, in order.
    parts: Vec<Target>,
    /// The simulator noise.
    pub simulator: SimulatorNoise,
    /// Whether the measured scatter's common mode enters the noise model.
    pub scatter: ScatterKind,
    /// The calibrator.
    pub calibrator: CalibratorChoice,
    /// Settings of the criterion (noise filled in once the simulator's is known).
    pub settings: DiscoverySettings,
    /// The most runs the discovery may spend.
    pub max_runs: Option<usize>,
    /// The dual-porosity preset of `micro_porosity` (on targets not given their own).
    pub micro_porosity_preset: String,
}

impl Plan {
    /// Checks `req` as `smectite discover` checks its file; the error names the field.
    pub fn new(req: &CreateDiscovery) -> Result<Self, String> {
        let campaign = req.campaign();
        crate::validate::targets::check(&campaign).map_err(|e| e.message)?;
        let list = campaign.target_list();
        let names: Vec<&str> = list.iter().map(|t| t.name.as_str()).collect();
        let kind = kind(&req.model)?;
        let d = &req.discover;
        let selected =
            select(&catalogue(), &kind, d.candidates.as_deref()).map_err(|e| e.to_string())?;
        let per = per_target(d.per_target.as_deref(), &names, &req.parameters, &selected)?;
        let parameters = parameters(&copies(&req.parameters, &per, &names))?;
        let candidates: Vec<Candidate> = selected
            .into_iter()
            .map(|c| candidate_copies(c, &per, &names))
            .collect();
        let observation = d.observation.ok_or(
            "discover.observation: missing; expected the data's relative measurement std, e.g. 0.01",
        )?;
        let simulator = match d.simulator {
            None | Some(SimulatorNoiseSpec::Measure(_)) => SimulatorNoise::Measure {
                runs: scatter_runs(d.scatter_runs)?,
            },
            Some(SimulatorNoiseSpec::Given(v)) => SimulatorNoise::Given(v),
        };
        for (field, v) in [
            ("discover.observation", Some(observation)),
            (
                "discover.simulator",
                match simulator {
                    SimulatorNoise::Given(v) => Some(v),
                    SimulatorNoise::Measure { .. } => None,
                },
            ),
        ] {
            if let Some(v) = v.filter(|v| !(v.is_finite() && *v >= 0.0)) {
                return Err(format!("{field} = {v}: expected a finite relative std ≥ 0"));
            }
        }
        if d.scatter_runs.is_some() && matches!(simulator, SimulatorNoise::Given(_)) {
            return Err(
                "discover.scatter_runs: given with a fixed discover.simulator; expected it only with simulator = \"measure\"".into(),
            );
        }
        let scatter = d.scatter.unwrap_or_default();
        if scatter == ScatterKind::CommonMode && matches!(simulator, SimulatorNoise::Given(_)) {
            return Err(
                "discover.scatter = \"common_mode\": given with a fixed discover.simulator; expected simulator = \"measure\" (the common mode is measured by the scatter runs)".into(),
            );
        }
        let calibrator = calibrator(d, &req.filter)?;
        let mut settings = DiscoverySettings::new(NoiseModel::independent(
            observation,
            match simulator {
                SimulatorNoise::Given(v) => v,
                SimulatorNoise::Measure { .. } => 0.0,
            },
        ));
        settings.seed = d.seed.unwrap_or(req.seed);
        if let Some(r) = d.replicates {
            settings.replicates = r;
        }
        for (field, value, least, slot) in [
            (
                "discover.absorb_evaluations",
                d.absorb_evaluations,
                10,
                &mut settings.absorb.budget,
            ),
            (
                "discover.absorb_seeds",
                d.absorb_seeds,
                1,
                &mut settings.absorb.seeds,
            ),
        ] {
            match value {
                Some(v) if v < least => {
                    return Err(format!("{field} = {v}: expected at least {least}"));
                }
                Some(v) => *slot = v,
                None => {}
            }
        }
        if d.max_runs == Some(0) {
            return Err(
                "discover.max_runs = 0: expected at least 1 (or leave it out for no limit)".into(),
            );
        }
        let micro_porosity_preset = d
            .micro_porosity_preset
            .clone()
            .unwrap_or_else(|| DEFAULT_MICRO_POROSITY_PRESET.into());
        let presets = d.micro_porosity_presets.clone().unwrap_or_default();
        if let Some(name) = presets.keys().find(|n| !names.contains(&n.as_str())) {
            return Err(format!(
                "discover.micro_porosity_presets.{name}: no target `{name}`; expected the name of one of the [[targets]] {names:?}"
            ));
        }
        let multi = !req.targets.is_empty();
        let mut targets = Vec::with_capacity(list.len());
        for (k, t) in list.iter().enumerate() {
            let on = |e: String| match multi {
                true => format!("targets[{k}] ({:?}): {e}", t.name),
                false => e,
            };
            let model = campaign
                .model_for(k)
                .map_err(|e| format!("targets[{k}].model: {e}; expected keys of `model`"))?;
            target_kind(&model, &kind).map_err(on)?;
            let fixed = for_target(&t.name, req.fixed.iter().map(|(n, v)| (n.as_str(), *v)));
            let free: Vec<String> =
                for_target(&t.name, parameters.iter().map(|p| (p.name.as_str(), 0.0)))
                    .into_keys()
                    .collect();
            let preset = presets.get(&t.name).unwrap_or(&micro_porosity_preset);
            let variants = Variants::new(&model, &fixed, &free, &candidates, preset).map_err(on)?;
            let field = match multi {
                true => format!("targets[{k}]"),
                false => "target".into(),
            };
            targets.push(PlanTarget {
                name: t.name.clone(),
                curve: target(&t.curve(), &field)?,
                variants,
            });
        }
        let parts: Vec<Target> = targets.iter().map(|t| t.curve.clone()).collect();
        let plan = Self {
            problem: Problem {
                kind,
                base: parameters,
                target: joint_target(&parts),
                candidates,
            },
            targets,
            parts,
            simulator,
            scatter,
            calibrator,
            settings,
            max_runs: d.max_runs,
            micro_porosity_preset,
        };
        plan.check()?;
        Ok(plan)
    }

    /// Runs of the scatter measurement.
    pub fn scatter_runs(&self) -> usize {
        match self.simulator {
            SimulatorNoise::Measure { runs } => runs,
            SimulatorNoise::Given(_) => 0,
        }
    }

    /// The most runs the discovery spends (every candidate calibrated and checked); each
    /// run is one job per target.
    pub fn most_runs(&self) -> usize {
        expected_runs(self.calibrator.get(), &self.problem, &self.settings) + self.scatter_runs()
    }

    /// The most jobs: [`Plan::most_runs`] on every target.
    pub fn most_jobs(&self) -> usize {
        self.most_runs() * self.targets.len()
    }

    /// The workflow's simulator: `inner`'s jobs on every target, joined.
    pub fn joint<'a>(&'a self, inner: &'a dyn TargetSimulator) -> Joint<'a> {
        Joint::new(&self.parts, inner)
    }

    /// The job of a run of `variant` at `point` on target `k`: its model and parameters
    /// (`name@target` values on their target only, as `name`, over a bare `name`).
    pub fn job(
        &self,
        variant: Variant<'_>,
        k: usize,
        point: Point<'_>,
    ) -> Option<(&ModelSpec, BTreeMap<String, f64>)> {
        let t = self.targets.get(k)?;
        let pairs = point
            .names
            .iter()
            .map(String::as_str)
            .zip(point.values.iter());
        let (names, values): (Vec<String>, Vec<f64>) =
            for_target(&t.name, pairs.map(|(n, v)| (n, *v)))
                .into_iter()
                .unzip();
        t.variants.job(
            variant,
            Point {
                names: &names,
                values: &values,
            },
        )
    }

    /// The name the jobs of `variant` on target `k` go by (journal entries, the
    /// coordinator's variant campaigns): the variant's label, `label@target` with
    /// several targets.
    pub fn run_label(&self, variant: Option<&str>, k: usize) -> String {
        let label = variant.unwrap_or("base");
        match self.targets.as_slice() {
            [_] => label.into(),
            many => format!("{label}@{}", many[k].name),
        }
    }

    /// The criterion's input checks (a scatter still to measure counts as positive
    /// noise) and the run budget.
    fn check(&self) -> Result<(), String> {
        let mut checked = self.settings.clone();
        if let SimulatorNoise::Measure { .. } = self.simulator {
            checked.noise.simulator = f64::MIN_POSITIVE;
        }
        validate(&self.problem, &checked).map_err(|e| {
            let e = e.to_string();
            match (e.strip_prefix("target: "), self.targets.len()) {
                (Some(rest), n) if n > 1 => {
                    format!("targets: the {n} targets' joint curve has {rest}")
                }
                _ => e,
            }
        })?;
        let most = self.most_runs();
        let limit = self
            .max_runs
            .unwrap_or(MAX_DISCOVERY_RUNS)
            .min(MAX_DISCOVERY_RUNS);
        if most > limit {
            return Err(format!(
                "discover.max_runs = {limit}: this discovery may spend up to {most} runs \
                 (calibrator budget and {} replicates per model, {} candidate(s)); expected a limit of at least {most}, \
                 or a smaller [filter] budget, fewer replicates or candidates",
                self.settings.replicates,
                self.problem.candidates.len()
            ));
        }
        Ok(())
    }
}

/// Measures the scatter if the plan asks for it (and its common mode, which enters the
/// noise model with `scatter = "common_mode"`), then runs the workflow on `sim`,
/// announcing each stage (the scatter's as `simulator scatter`) to `progress`.
pub fn execute(
    plan: &Plan,
    sim: &dyn Simulator,
    progress: &dyn Progress,
) -> Result<DiscoveryReport, String> {
    let mut settings = plan.settings.clone();
    if let SimulatorNoise::Measure { runs } = plan.simulator {
        let scatter = measure_scatter(sim, progress, &plan.problem, settings.seed, runs)?;
        settings.noise.simulator = scatter.total;
        if plan.scatter == ScatterKind::CommonMode {
            settings.noise.common = scatter.common;
        }
    }
    discover_with_progress(
        sim,
        plan.calibrator.get(),
        &plan.problem,
        &settings,
        progress,
    )
    .map_err(|e| e.to_string())
}

/// The simulator's seed-to-seed scatter at the centre of the base's prior.
fn measure_scatter(
    sim: &dyn Simulator,
    progress: &dyn Progress,
    problem: &Problem,
    seed: u64,
    runs: usize,
) -> Result<Scatter, String> {
    progress.stage("simulator scatter", runs);
    let names: Vec<String> = problem.base.iter().map(|p| p.name.clone()).collect();
    let centre: Vec<f64> = problem.base.iter().map(|p| p.from_unit(0.5)).collect();
    let variant = Variant {
        kind: &problem.kind,
        effect: None,
    };
    let point = Point {
        names: &names,
        values: &centre,
    };
    let seeds = (0..runs as u64).map(|k| derive(seed, SCATTER_STAGE, k));
    simulator_scatter(sim, variant, point, &problem.target, seeds).ok_or_else(|| {
        "discover.simulator = \"measure\": fewer than 2 runs at the prior's centre succeeded; expected a scatter to measure".into()
    })
}

fn scatter_runs(runs: Option<usize>) -> Result<usize, String> {
    match runs.unwrap_or(8) {
        n if n < 2 => Err(format!(
            "discover.scatter_runs = {n}: expected at least 2 runs to measure a scatter"
        )),
        n => Ok(n),
    }
}

/// The free parameters as the criterion takes them (each checked, naming its index).
fn parameters(specs: &[ParameterSpec]) -> Result<Vec<Parameter>, String> {
    specs
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let param = match p.scale {
                Scale::Linear => Parameter::linear(&p.name, p.lo, p.hi),
                Scale::Log => Parameter::log(&p.name, p.lo, p.hi),
            };
            param
                .validate()
                .map_err(|e| format!("parameters[{i}] (`{}`): {e}", p.name))?;
            Ok(param)
        })
        .collect()
}

/// A target's model patch keeps the base's model kind for the candidates.
fn target_kind(model: &ModelSpec, base: &str) -> Result<(), String> {
    match kind(model)? {
        k if k == base => Ok(()),
        k => Err(format!(
            "model: a `{k}` model; expected the base's kind `{base}` (a target changes settings, not the model the candidates extend)"
        )),
    }
}

/// The bare names of `discover.per_target`, checked: several targets, each name a free
/// parameter of the base (not already scoped) or an extra parameter of a candidate.
fn per_target(
    given: Option<&[String]>,
    targets: &[&str],
    base: &[ParameterSpec],
    candidates: &[Candidate],
) -> Result<Vec<String>, String> {
    let Some(given) = given else {
        return Ok(Vec::new());
    };
    if targets.len() < 2 && !given.is_empty() {
        return Err(
            "discover.per_target: given with one target; expected several [[targets]] for a parameter per target".into(),
        );
    }
    let mut known: Vec<&str> = base.iter().map(|p| scoped(&p.name).0).collect();
    known.extend(
        candidates
            .iter()
            .flat_map(|c| c.extra.iter().map(|e| e.prior.name.as_str())),
    );
    for (i, name) in given.iter().enumerate() {
        let field = format!("discover.per_target[{i}]");
        if !known.contains(&name.as_str()) {
            return Err(format!(
                "{field}: `{name}` is no free parameter of the base nor an extra parameter of the candidates; expected one of {known:?}"
            ));
        }
        if given[..i].contains(name) {
            return Err(format!(
                "{field}: `{name}` appears twice; expected each once"
            ));
        }
        let scoped_copy =
            |p: &ParameterSpec| matches!(scoped(&p.name), (bare, Some(_)) if bare == name);
        if let Some(j) = base.iter().position(scoped_copy) {
            return Err(format!(
                "parameters[{j}] ({:?}): scoped to a target while {field} makes `{name}` one per target; expected one of the two",
                base[j].name
            ));
        }
    }
    Ok(given.to_vec())
}

/// `name` as one copy per target, `name@target`, when `per` names it.
fn copies_of(name: &str, per: &[String], targets: &[&str]) -> Vec<String> {
    match per.iter().any(|p| p == name) {
        true => targets.iter().map(|t| format!("{name}@{t}")).collect(),
        false => vec![name.into()],
    }
}

/// The base's parameters with one copy per target of those `per` names (same prior).
fn copies(specs: &[ParameterSpec], per: &[String], targets: &[&str]) -> Vec<ParameterSpec> {
    specs
        .iter()
        .flat_map(|p| {
            copies_of(&p.name, per, targets)
                .into_iter()
                .map(|name| ParameterSpec { name, ..p.clone() })
        })
        .collect()
}

/// A candidate with one copy per target of the extras `per` names (same prior and null).
fn candidate_copies(mut c: Candidate, per: &[String], targets: &[&str]) -> Candidate {
    c.extra = c
        .extra
        .iter()
        .flat_map(|e| {
            copies_of(&e.prior.name, per, targets)
                .into_iter()
                .map(|name| {
                    let mut copy = e.clone();
                    copy.prior.name = name;
                    copy
                })
        })
        .collect();
    c
}

/// A target's observed curve (`field` names it in errors).
fn target(t: &TargetSpec, field: &str) -> Result<Target, String> {
    if t.y_err.is_some() {
        return Err(format!(
            "{field}.y_err: not read by discover; expected the noise model in discover.observation and discover.simulator"
        ));
    }
    let target = Target {
        x: t.x.clone(),
        y: t.y.clone(),
        y_err: None,
    };
    target.validate().map_err(|e| e.to_string())?;
    Ok(target)
}

fn calibrator(d: &DiscoverSpec, filter: &FilterSpec) -> Result<CalibratorChoice, String> {
    Ok(match d.calibrator.unwrap_or_default() {
        CalibratorKind::Filter => CalibratorChoice::Filter(filter_calibrator(filter)?),
        CalibratorKind::Laplace => {
            if *filter != FilterSpec::default() {
                return Err(
                    "filter: given with discover.calibrator = \"laplace\"; expected no [filter] table (it sets the filter's budget)".into(),
                );
            }
            CalibratorChoice::Laplace(LaplaceImportance::default())
        }
    })
}

/// The filter calibrator with the `[filter]` budget (the discovery fixes σ itself).
fn filter_calibrator(spec: &FilterSpec) -> Result<FilterCalibrator, String> {
    if spec.relative_noise.is_some() {
        return Err(
            "filter.relative_noise: not read by discover; expected the noise model in discover.observation and discover.simulator".into(),
        );
    }
    let mut c = FilterCalibrator::default();
    crate::settings::apply_overrides(spec, &mut c.settings);
    c.settings.validate().map_err(|e| format!("filter: {e}"))?;
    Ok(c)
}
