//! The `analytic` model kind: the discovery criterion's test-bed
//! (`smectite_discover::testbed`), σ reported in Pa. Stateless and fast; the seed
//! draws the sample's own scatter, so discoveries can run on workers in tests.

use std::time::Duration;

use smectite_api::Curve;
use smectite_discover::testbed::AnalyticBed;
use smectite_discover::{Point, Simulator, Variant, candidate::ANALYTIC};

use super::{Model, ModelError, RunContext, RunInput, RunOutput};

/// The test-bed with one effect (or none) switched on.
#[derive(Debug, Clone)]
pub struct AnalyticModel {
    /// The effect, by the test-bed's name.
    pub effect: Option<String>,
    /// Wall time added to each run.
    pub delay: Duration,
}

impl Model for AnalyticModel {
    fn run(&self, input: &RunInput, _ctx: &RunContext) -> Result<RunOutput, ModelError> {
        std::thread::sleep(self.delay);
        let (names, values): (Vec<String>, Vec<f64>) = input
            .parameters
            .iter()
            .map(|(n, v)| (n.clone(), *v))
            .unzip();
        let variant = Variant {
            kind: ANALYTIC,
            effect: self.effect.as_deref(),
        };
        let point = Point {
            names: &names,
            values: &values,
        };
        let c = AnalyticBed
            .simulate(variant, point, input.seed)
            .ok_or_else(|| {
                ModelError::Failed(format!(
                    "analytic: expected parameters lambda, p_c and the effect's; got {names:?}"
                ))
            })?;
        Ok(RunOutput {
            curve: Curve {
                x: c.x.iter().map(|s| s * 1e3).collect(),
                y: c.y,
                series: Default::default(),
            },
            particle_steps: None,
            warnings: Vec::new(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tokio_util::sync::CancellationToken;

    #[test]
    fn the_worker_runs_the_test_bed_in_pa_with_its_effect_and_seed() {
        let ctx = RunContext {
            cancel: CancellationToken::new(),
            threads: 1,
        };
        let run = |effect: Option<&str>, h: Option<f64>, seed| {
            let mut parameters = std::collections::BTreeMap::from([
                ("lambda".to_string(), 0.12),
                ("p_c".to_string(), 20.0),
            ]);
            parameters.extend(h.map(|h| ("h".to_string(), h)));
            AnalyticModel {
                effect: effect.map(String::from),
                delay: Duration::ZERO,
            }
            .run(&RunInput { parameters, seed }, &ctx)
        };
        let base = run(None, None, 3).unwrap().curve;
        let names = ["lambda".to_string(), "p_c".to_string()];
        let direct = AnalyticBed
            .simulate(
                Variant {
                    kind: ANALYTIC,
                    effect: None,
                },
                Point {
                    names: &names,
                    values: &[0.12, 20.0],
                },
                3,
            )
            .unwrap();
        assert_eq!(base.y, direct.y, "the same seed gives the test-bed's curve");
        assert_eq!(base.x[0], direct.x[0] * 1e3, "x in Pa");
        // The effect at its null value is the base; a missing effect parameter fails.
        assert_eq!(
            run(Some("hardening"), Some(0.0), 3).unwrap().curve.y,
            base.y
        );
        assert!(run(Some("hardening"), None, 3).is_err());
    }
}
