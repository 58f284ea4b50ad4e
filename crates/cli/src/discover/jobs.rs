//! The in-process simulator of a discovery: each run on each target is the job the
//! coordinator would queue for it ([`Plan::job`] over
//! `smectite_coordinator::discovery::variants`: one mapping of a variant, target and point
//! to a model and parameters), run through the worker's model code.

use super::run::run_curve;
use smectite_calib::SimCurve;
use smectite_coordinator::discovery::joint::TargetSimulator;
use smectite_coordinator::discovery::plan::Plan;
use smectite_discover::{Point, Variant};
use smectite_worker::model::{Model, Policy, RunInput, build};
use std::collections::BTreeMap;

/// Every variant's job model on every target, built once, by run label.
pub struct Jobs<'a> {
    plan: &'a Plan,
    models: BTreeMap<String, Box<dyn Model>>,
    threads: usize,
}

impl<'a> Jobs<'a> {
    /// The simulator of `plan`'s variants, each run with `threads` engine threads.
    pub fn new(plan: &'a Plan, threads: usize) -> anyhow::Result<Self> {
        let mut models = BTreeMap::new();
        let effects = std::iter::once(None).chain(
            plan.problem
                .candidates
                .iter()
                .map(|c| Some(c.name.as_str())),
        );
        for effect in effects {
            for (k, t) in plan.targets.iter().enumerate() {
                if let Some(m) = t.variants.model(effect) {
                    let model =
                        build(m, &Policy::default()).map_err(|e| anyhow::anyhow!("model: {e}"))?;
                    models.insert(plan.run_label(effect, k), model);
                }
            }
        }
        Ok(Self {
            plan,
            models,
            threads,
        })
    }
}

impl TargetSimulator for Jobs<'_> {
    fn simulate(
        &self,
        variant: Variant<'_>,
        target: usize,
        point: Point<'_>,
        seed: u64,
    ) -> Option<SimCurve> {
        let (_, parameters) = self.plan.job(variant, target, point)?;
        let model = self
            .models
            .get(&self.plan.run_label(variant.effect, target))?;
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
    use smectite_api::CreateDiscovery;
    use smectite_coordinator::discovery::variants::PLAIN_SPHERE;

    /// The 200-sphere gas of `config/discover-spheres.toml`.
    const GAS: &str = include_str!("../../../../config/data/gas_N200.data");

    #[test]
    fn the_seed_sets_the_gas_velocities_so_two_seeds_give_two_samples_and_one_seed_replays() {
        // The gas compressed on all axes for 6000 steps (to solid fraction 0.51: a dense
        // gas with transient contacts), its σ_zz against step.
        let request: CreateDiscovery = serde_json::from_value(serde_json::json!({
            "name": "gas", "seed": 0,
            "parameters": [{"name": "mu", "lo": 0.1, "hi": 0.5}],
            "target": {"x": [1000.0, 2000.0, 3000.0], "y": [1.0, 2.0, 3.0]},
            "discover": {"candidates": ["rolling_resistance"], "observation": 0.01,
                         "simulator": 0.0},
            "model": {"kind": "spheres", "data": GAS,
            "law": {"kn": 1000.0, "kt": 500.0, "gamma_n": 3.7e6, "mu": 0.3, "dt": 7.4e-9},
            "protocol": {"sample_every": 100, "stages": [
                {"name": "iso", "axes": [{"strain_per_step": -3e-5}, {"strain_per_step": -3e-5},
                    {"strain_per_step": -3e-5}],
                 "until": [{"stress_at_least": {"measure": "mean", "pa": 1e9}}, {"steps": 6000}],
                 "max_steps": 6000, "quasi_static": false}]},
            "observable": {"stages": ["iso"], "x": "step", "y": "sigma_zz_pa"}}
        }))
        .unwrap();
        let plan = Plan::new(&request).unwrap();
        let sim = Jobs::new(&plan, 1).unwrap();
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
            sim.simulate(base, 0, point, seed)
                .expect("the run succeeds")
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
