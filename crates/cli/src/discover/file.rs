//! The discovery file: a campaign file (`[model]`, `[[parameters]]`, `[fixed]`,
//! `[target]`, `[filter]`, `[local]`, every key as `smectite calibrate` reads it) plus a
//! `[discover]` table. Documented key by key in `config/README.md`.

use super::models::DiscoverModel;
use crate::campaign::file::{Local, Parts, check_model, parse_parts};
use anyhow::{Context, bail};
use serde::Deserialize;
use smectite_api::{FilterSpec, ModelSpec, Scale, TargetSpec};
use smectite_calib::{FilterSettings, Parameter, Target};
use smectite_discover::candidate::{catalogue, select};
use smectite_discover::{Candidate, DiscoverySettings, FilterCalibrator, LaplaceImportance};
use std::collections::BTreeMap;
use std::path::Path;

/// The `[discover]` table as written.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct Table {
    /// Candidate names [default: every candidate the model kind supports].
    candidates: Option<Vec<String>>,
    /// Relative std of the measurement noise.
    observation: Option<f64>,
    /// Relative std of the simulator's seed-to-seed scatter, or `"measure"`.
    simulator: Option<toml::Value>,
    /// Runs of the scatter measurement.
    scatter_runs: Option<usize>,
    /// `filter` or `laplace`.
    calibrator: Option<String>,
    /// The discovery's seed [default: the campaign's].
    seed: Option<u64>,
    /// Replicate runs of each predictive check.
    replicates: Option<usize>,
    /// The most runs the discovery may spend.
    max_runs: Option<usize>,
    /// The dual-porosity preset `micro_porosity` runs.
    micro_porosity_preset: Option<String>,
    /// Objective evaluations of each absorbability re-fit.
    absorb_evaluations: Option<usize>,
    /// Seeds each absorbability curve is averaged over.
    absorb_seeds: Option<usize>,
}

/// The simulator part of the noise model: given, or measured before the discovery.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SimulatorNoise {
    /// A relative std.
    Given(f64),
    /// Measured by this many runs of the base model at its prior's centre.
    Measure { runs: usize },
}

/// Which calibrator each model is calibrated with.
#[derive(Debug, Clone, PartialEq)]
pub enum CalibratorChoice {
    /// The iterative Bayesian filter with the file's `[filter]` budget.
    Filter(FilterCalibrator),
    /// Importance sampling from a Laplace approximation (cheap simulators).
    Laplace(LaplaceImportance),
}

impl CalibratorChoice {
    /// The calibrator.
    pub fn get(&self) -> &dyn smectite_discover::Calibrator {
        match self {
            Self::Filter(c) => c,
            Self::Laplace(c) => c,
        }
    }
}

/// A parsed, checked discovery file.
#[derive(Debug, Clone)]
pub struct DiscoverFile {
    /// The campaign's name (the default output folder).
    pub name: String,
    /// The model table.
    pub model: DiscoverModel,
    /// The base model's free parameters.
    pub parameters: Vec<Parameter>,
    /// Parameters held fixed in every variant.
    pub fixed: BTreeMap<String, f64>,
    /// The data.
    pub target: Target,
    /// The candidates to try.
    pub candidates: Vec<Candidate>,
    /// The simulator noise.
    pub simulator: SimulatorNoise,
    /// The calibrator.
    pub calibrator: CalibratorChoice,
    /// Settings of the criterion (noise filled in once the simulator's is known).
    pub settings: DiscoverySettings,
    /// The most runs the discovery may spend.
    pub max_runs: Option<usize>,
    /// The dual-porosity preset of `micro_porosity`.
    pub micro_porosity_preset: String,
    /// Local execution settings.
    pub local: Local,
}

/// Only the model kind, to choose how the rest of the file is read.
#[derive(Deserialize)]
struct Probe {
    model: ProbeModel,
}

#[derive(Deserialize)]
struct ProbeModel {
    kind: String,
}

/// The analytic test-bed's model table.
#[derive(Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
enum AnalyticTable {
    Analytic {
        /// Wall time added to each run, milliseconds.
        #[serde(default)]
        delay_ms: u64,
    },
}

impl DiscoverFile {
    /// Reads and checks `path`.
    pub fn load(path: &Path) -> anyhow::Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("reading the discovery file {}", path.display()))?;
        let dir = path.parent().unwrap_or(Path::new("."));
        Self::parse(&text, dir).with_context(|| format!("in the discovery file {}", path.display()))
    }

    /// Parses and checks a discovery file's text; relative paths in it are
    /// read from `dir`.
    pub fn parse(text: &str, dir: &Path) -> anyhow::Result<Self> {
        let analytic = toml::from_str::<Probe>(text)
            .is_ok_and(|p| p.model.kind == smectite_discover::candidate::ANALYTIC);
        let parts: Parts<DiscoverModel, Table> = if analytic {
            parse_parts::<AnalyticTable, Table>(text, dir)?.map_model(
                |AnalyticTable::Analytic { delay_ms }| DiscoverModel::Analytic { delay_ms },
            )
        } else {
            let p: Parts<ModelSpec, Table> = parse_parts(text, dir)?;
            check_model(&p.model)?;
            p.map_model(DiscoverModel::Campaign)
        };
        let model = parts.model.clone();
        let d = parts.discover;
        let parameters = parameters(&parts.parameters)?;
        let one = parts.target.as_ref().context(
            "targets: discovery compares models on one observed curve; expected a [target] table",
        )?;
        let target = target(one)?;
        let kind = model.kind()?;
        let candidates = select(&catalogue(), &kind, d.candidates.as_deref())?;
        let observation = d
            .observation
            .context("discover.observation: missing; expected the data's relative measurement std, e.g. 0.01")?;
        let simulator = match d.simulator {
            None => SimulatorNoise::Measure {
                runs: scatter_runs(d.scatter_runs)?,
            },
            Some(toml::Value::String(s)) if s == "measure" => SimulatorNoise::Measure {
                runs: scatter_runs(d.scatter_runs)?,
            },
            Some(toml::Value::Float(v)) => SimulatorNoise::Given(v),
            Some(toml::Value::Integer(v)) => SimulatorNoise::Given(v as f64),
            Some(other) => bail!(
                "discover.simulator = {other}: expected a relative std (e.g. 0.005) or \"measure\""
            ),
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
                bail!("{field} = {v}: expected a finite relative std ≥ 0");
            }
        }
        if d.scatter_runs.is_some() && matches!(simulator, SimulatorNoise::Given(_)) {
            bail!(
                "discover.scatter_runs: given with a fixed discover.simulator; expected it only with simulator = \"measure\""
            );
        }
        let calibrator = match d.calibrator.as_deref().unwrap_or("filter") {
            "filter" => CalibratorChoice::Filter(filter_calibrator(&parts.filter)?),
            "laplace" => {
                if parts.filter != FilterSpec::default() {
                    bail!(
                        "filter: given with discover.calibrator = \"laplace\"; expected no [filter] table (it sets the filter's budget)"
                    );
                }
                CalibratorChoice::Laplace(LaplaceImportance::default())
            }
            other => bail!("discover.calibrator = {other:?}: expected \"filter\" or \"laplace\""),
        };
        let mut settings = DiscoverySettings::new(smectite_discover::NoiseModel {
            observation,
            simulator: match simulator {
                SimulatorNoise::Given(v) => v,
                SimulatorNoise::Measure { .. } => 0.0,
            },
        });
        settings.seed = d.seed.unwrap_or(parts.seed);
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
                Some(v) if v < least => bail!("{field} = {v}: expected at least {least}"),
                Some(v) => *slot = v,
                None => {}
            }
        }
        if d.max_runs == Some(0) {
            bail!("discover.max_runs = 0: expected at least 1 (or leave it out for no limit)");
        }
        let micro_porosity_preset = d
            .micro_porosity_preset
            .unwrap_or_else(|| "febex-water-nc".into());
        Ok(Self {
            name: parts.name,
            model,
            parameters,
            fixed: parts.fixed,
            target,
            candidates,
            simulator,
            calibrator,
            settings,
            max_runs: d.max_runs,
            micro_porosity_preset,
            local: parts.local,
        })
    }
}

fn scatter_runs(runs: Option<usize>) -> anyhow::Result<usize> {
    match runs.unwrap_or(8) {
        n if n < 2 => {
            bail!("discover.scatter_runs = {n}: expected at least 2 runs to measure a scatter")
        }
        n => Ok(n),
    }
}

/// The free parameters as the criterion takes them (each checked, naming its index).
fn parameters(specs: &[smectite_api::ParameterSpec]) -> anyhow::Result<Vec<Parameter>> {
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
                .with_context(|| format!("parameters[{i}] (`{}`)", p.name))?;
            Ok(param)
        })
        .collect()
}

fn target(t: &TargetSpec) -> anyhow::Result<Target> {
    if t.y_err.is_some() {
        bail!(
            "target.y_err: not read by discover; expected the noise model in discover.observation and discover.simulator"
        );
    }
    let target = Target {
        x: t.x.clone(),
        y: t.y.clone(),
        y_err: None,
    };
    target.validate()?;
    Ok(target)
}

/// The filter calibrator with the `[filter]` budget (the discovery fixes σ itself).
fn filter_calibrator(spec: &FilterSpec) -> anyhow::Result<FilterCalibrator> {
    if spec.relative_noise.is_some() {
        bail!(
            "filter.relative_noise: not read by discover; expected the noise model in discover.observation and discover.simulator"
        );
    }
    let mut c = FilterCalibrator::default();
    let s: &mut FilterSettings = &mut c.settings;
    if let Some(v) = spec.samples_per_iteration {
        s.samples_per_iteration = v;
    }
    if let Some(v) = spec.max_iterations {
        s.max_iterations = v;
    }
    if let Some(v) = spec.ess_target {
        s.ess_target = v;
    }
    if let Some(v) = spec.tolerance {
        s.tolerance = v;
    }
    if let Some(v) = spec.emulator_weight {
        s.emulator_weight = v;
    }
    if let Some(v) = spec.replicate_fraction {
        s.replicate_fraction = v;
    }
    s.validate().context("filter")?;
    Ok(c)
}
