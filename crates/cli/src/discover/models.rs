//! The one place that maps a discovery file's model table to the criterion's model kind
//! and to a [`Simulator`] for every variant (the base, and each candidate effect the kind
//! supports). A new model kind is one more arm in [`DiscoverModel::kind`] and [`build`]
//! (plain spheres: `spheres.rs`).
//!
//! The DEM simulator lives here, in the command, not in `smectite-discover`: it runs the
//! job through `smectite_worker::model` (the code path a worker runs a DEM job on), and
//! the criterion library stays free of the engine, the API types and the worker.

use super::run::run_curve;
use super::spheres::{PLAIN_SPHERE, Spheres};
use anyhow::{Context, bail};
use smectite_api::ModelSpec;
use smectite_calib::SimCurve;
use smectite_dem::protocol::presets::lookup;
use smectite_dem::sample::parameters::ModelParameters;
use smectite_discover::candidate::ANALYTIC;
use smectite_discover::testbed::AnalyticBed;
use smectite_discover::{Candidate, Point, Simulator, Variant};
use smectite_worker::model::{Model, Policy, RunInput, build as build_model};
use std::collections::BTreeMap;

/// The model table of a discovery file.
#[derive(Debug, Clone, PartialEq)]
pub enum DiscoverModel {
    /// The analytic test-bed of `smectite_discover::testbed` (σ in Pa here, as the
    /// campaign file's `stress_kpa` gives it), each run `delay_ms` long at the least.
    Analytic {
        /// Wall time added to each run, ms (stands in for a costly simulator).
        delay_ms: u64,
    },
    /// A campaign model kind.
    Campaign(ModelSpec),
}

/// The model kind of a `dem_oedometer` preset: its engine model.
fn dem_kind(preset: &str) -> anyhow::Result<&'static str> {
    let p = lookup(preset).map_err(|e| anyhow::anyhow!("model.preset: {e}"))?;
    Ok(match p.model {
        ModelParameters::SinglePorosity(_) => "single_porosity",
        ModelParameters::DualPorosity(_) => "dual_porosity",
    })
}

impl DiscoverModel {
    /// The model kind the candidates name (`analytic`, `single_porosity`, ...).
    pub fn kind(&self) -> anyhow::Result<String> {
        Ok(match self {
            Self::Analytic { .. } => ANALYTIC.into(),
            Self::Campaign(ModelSpec::DemOedometer { preset, .. }) => dem_kind(preset)?.into(),
            Self::Campaign(ModelSpec::Spheres { .. }) => PLAIN_SPHERE.into(),
            Self::Campaign(other) => bail!(
                "model.kind: `{}` has no discovery; expected analytic, dem_oedometer or spheres",
                serde_json::to_value(other)?["kind"]
                    .as_str()
                    .unwrap_or("this kind")
            ),
        })
    }
}

/// What decides a run's result besides its variant, parameters and seed: recorded in
/// the run journal so that runs of another model are never replayed.
pub fn identity(
    model: &DiscoverModel,
    fixed: &BTreeMap<String, f64>,
    micro_porosity_preset: &str,
) -> serde_json::Value {
    match model {
        // The delay changes no result.
        DiscoverModel::Analytic { .. } => serde_json::json!({"kind": ANALYTIC}),
        DiscoverModel::Campaign(spec) => serde_json::json!({
            "model": spec,
            "fixed": fixed,
            "micro_porosity_preset": micro_porosity_preset,
        }),
    }
}

/// The simulator of every variant of `model`, each run with `threads` engine threads.
/// Refuses parameter names a variant's model does not know, naming the field.
pub fn build(
    model: &DiscoverModel,
    fixed: &BTreeMap<String, f64>,
    free: &[String],
    candidates: &[Candidate],
    micro_porosity_preset: &str,
    threads: usize,
) -> anyhow::Result<Box<dyn Simulator>> {
    match model {
        DiscoverModel::Analytic { delay_ms } => {
            if !fixed.is_empty() {
                bail!("fixed: the analytic model has no fixed parameters; expected none");
            }
            Ok(Box::new(Analytic {
                delay: std::time::Duration::from_millis(*delay_ms),
            }))
        }
        DiscoverModel::Campaign(spec @ ModelSpec::DemOedometer { preset, .. }) => {
            check_names(preset, "parameters", free)?;
            check_names(preset, "fixed", &fixed.keys().cloned().collect::<Vec<_>>())?;
            let mut effects = BTreeMap::new();
            for c in candidates {
                // The catalogue's only DEM candidate for single porosity.
                if c.name != "micro_porosity" {
                    bail!("discover.candidates: `{}` has no DEM simulator", c.name);
                }
                if dem_kind(micro_porosity_preset)? != "dual_porosity" {
                    bail!(
                        "discover.micro_porosity_preset = {micro_porosity_preset:?}: expected a dual-porosity preset (febex-water-nc, febex-water, ...)"
                    );
                }
                let mut extended = spec.clone();
                if let ModelSpec::DemOedometer { preset, .. } = &mut extended {
                    *preset = micro_porosity_preset.into();
                }
                effects.insert(c.name.clone(), dem_model(&extended)?);
            }
            Ok(Box::new(Dem {
                base: dem_model(spec)?,
                effects,
                fixed: fixed.clone(),
                threads,
            }))
        }
        DiscoverModel::Campaign(spec @ ModelSpec::Spheres { .. }) => Ok(Box::new(Spheres::new(
            spec, fixed, free, candidates, threads,
        )?)),
        DiscoverModel::Campaign(_) => {
            bail!("model.kind: expected analytic, dem_oedometer or spheres")
        }
    }
}

/// Every name of `field` must be a parameter of `preset`'s engine model.
fn check_names(preset: &str, field: &str, names: &[String]) -> anyhow::Result<()> {
    let mut model = lookup(preset)
        .map_err(|e| anyhow::anyhow!("model.preset: {e}"))?
        .model;
    for name in names {
        let value = model.k1();
        model
            .set(name, value)
            .with_context(|| format!("{field}: `{name}` on preset {preset:?}"))?;
    }
    Ok(())
}

fn dem_model(spec: &ModelSpec) -> anyhow::Result<Box<dyn Model>> {
    build_model(spec, &Policy::default()).map_err(|e| anyhow::anyhow!("model: {e}"))
}

/// The analytic test-bed with σ in Pa.
struct Analytic {
    delay: std::time::Duration,
}

impl Simulator for Analytic {
    fn simulate(&self, variant: Variant<'_>, point: Point<'_>, seed: u64) -> Option<SimCurve> {
        std::thread::sleep(self.delay);
        let c = AnalyticBed.simulate(variant, point, seed)?;
        Some(SimCurve {
            x: c.x.iter().map(|s| s * 1e3).collect(),
            y: c.y,
        })
    }
}

/// The `dem_oedometer` kind: the base preset, and per candidate its extended model.
struct Dem {
    base: Box<dyn Model>,
    effects: BTreeMap<String, Box<dyn Model>>,
    fixed: BTreeMap<String, f64>,
    threads: usize,
}

impl Simulator for Dem {
    fn simulate(&self, variant: Variant<'_>, point: Point<'_>, seed: u64) -> Option<SimCurve> {
        let model = match variant.effect {
            None => &self.base,
            Some(e) => self.effects.get(e)?,
        };
        let mut parameters = self.fixed.clone();
        parameters.extend(
            point
                .names
                .iter()
                .cloned()
                .zip(point.values.iter().copied()),
        );
        run_curve(
            model.as_ref(),
            &RunInput { parameters, seed },
            self.threads,
            variant,
        )
    }
}
