//! The in-process simulator of a discovery: each run is the job the coordinator would
//! queue for it (`smectite_coordinator::discovery::variants`: one mapping of a variant
//! and point to a model and parameters), run through the worker's model code.

use super::run::run_curve;
use smectite_api::ModelSpec;
use smectite_calib::SimCurve;
use smectite_coordinator::discovery::variants::Variants;
use smectite_discover::{Candidate, Point, Simulator, Variant};
use smectite_worker::model::{Model, Policy, RunInput, build};
use std::collections::BTreeMap;

/// Every variant's job model, built once.
pub struct Jobs {
    variants: Variants,
    models: BTreeMap<Option<String>, Box<dyn Model>>,
    threads: usize,
}

impl Jobs {
    /// The simulator of `spec` (the base) and its candidates, each run with `threads`
    /// engine threads; refuses what [`Variants::new`] refuses.
    pub fn new(
        spec: &ModelSpec,
        fixed: &BTreeMap<String, f64>,
        free: &[String],
        candidates: &[Candidate],
        micro_porosity_preset: &str,
        threads: usize,
    ) -> anyhow::Result<Self> {
        let variants = Variants::new(spec, fixed, free, candidates, micro_porosity_preset)
            .map_err(anyhow::Error::msg)?;
        let mut models = BTreeMap::new();
        let effects = std::iter::once(None).chain(candidates.iter().map(|c| Some(c.name.clone())));
        for effect in effects {
            if let Some(m) = variants.model(effect.as_deref()) {
                let model =
                    build(m, &Policy::default()).map_err(|e| anyhow::anyhow!("model: {e}"))?;
                models.insert(effect, model);
            }
        }
        Ok(Self {
            variants,
            models,
            threads,
        })
    }
}

impl Simulator for Jobs {
    fn simulate(&self, variant: Variant<'_>, point: Point<'_>, seed: u64) -> Option<SimCurve> {
        let (_, parameters) = self.variants.job(variant, point)?;
        let model = self.models.get(&variant.effect.map(String::from))?;
        run_curve(
            model.as_ref(),
            &RunInput { parameters, seed },
            self.threads,
            variant,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use smectite_coordinator::discovery::variants::PLAIN_SPHERE;

    /// The 200-sphere gas of `config/discover-spheres.toml`.
    const GAS: &str = include_str!("../../../../config/data/gas_N200.data");

    #[test]
    fn the_seed_sets_the_gas_velocities_so_two_seeds_give_two_samples_and_one_seed_replays() {
        // The gas compressed on all axes for 6000 steps (to solid fraction 0.51: a dense
        // gas with transient contacts), its σ_zz against step.
        let spec: ModelSpec = serde_json::from_value(serde_json::json!({
            "kind": "spheres", "data": GAS,
            "law": {"kn": 1000.0, "kt": 500.0, "gamma_n": 3.7e6, "mu": 0.3, "dt": 7.4e-9},
            "protocol": {"sample_every": 100, "stages": [
                {"name": "iso", "axes": [{"strain_per_step": -3e-5}, {"strain_per_step": -3e-5},
                    {"strain_per_step": -3e-5}],
                 "until": [{"stress_at_least": {"measure": "mean", "pa": 1e9}}, {"steps": 6000}],
                 "max_steps": 6000, "quasi_static": false}]},
            "observable": {"stages": ["iso"], "x": "step", "y": "sigma_zz_pa"}
        }))
        .unwrap();
        let sim = Jobs::new(&spec, &BTreeMap::new(), &["mu".into()], &[], "", 1).unwrap();
        let names = ["mu".to_string()];
        let run = |seed| {
            let point = Point {
                names: &names,
                values: &[0.3],
            };
            let base = Variant {
                kind: PLAIN_SPHERE,
                effect: None,
            };
            sim.simulate(base, point, seed).expect("the run succeeds")
        };
        let (a, b, again) = (run(1), run(2), run(1));
        assert_eq!(a, again, "same seed, same curve");
        // The stress the first contacts carry differs between the two thermal states.
        let last = |c: &SimCurve| *c.y.last().unwrap();
        assert!(
            last(&a) > 0.0 && last(&b) > 0.0,
            "{} {}",
            last(&a),
            last(&b)
        );
        assert!(
            (last(&a) - last(&b)).abs() > 1e-3 * last(&a),
            "{} vs {}",
            last(&a),
            last(&b)
        );
    }
}
