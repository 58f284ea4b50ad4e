//! The `synthetic` model kind: the analytic stand-in of
//! `shared/data/synthetic` (`smectite_calib::synthetic`), evaluated at the
//! benchmark's 20 stresses (500 to 2000 kPa), reported in Pa. A fast model for tests and demonstrations; the
//! seed is unused because the model is deterministic.

use smectite_api::Curve;

use super::{Model, ModelError, RunContext, RunInput, RunOutput};

/// The analytic model; stateless.
#[derive(Debug, Clone, Copy)]
pub struct SyntheticModel;

impl Model for SyntheticModel {
    fn run(&self, input: &RunInput, _ctx: &RunContext) -> Result<RunOutput, ModelError> {
        let stress = smectite_calib::synthetic::target_stresses_kpa();
        let e = smectite_calib::synthetic::void_ratio(&stress, &input.parameters)
            .map_err(|err| ModelError::Failed(format!("synthetic model: {err}")))?;
        Ok(RunOutput {
            curve: Curve {
                x: stress.iter().map(|s| s * 1e3).collect(),
                y: e,
                series: Default::default(),
            },
            particle_steps: None,
            warnings: Vec::new(),
        })
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use tokio_util::sync::CancellationToken;

    use super::*;

    /// The noise-free truth curve of `shared/data/synthetic/synthetic_truth.json`
    /// (copied into the calib crate's data).
    fn truth_file() -> serde_json::Value {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../calib/data/synthetic/synthetic_truth.json"
        );
        serde_json::from_str(
            &std::fs::read_to_string(path).expect("the calib crate's copy of the truth"),
        )
        .unwrap()
    }

    fn run(parameters: BTreeMap<String, f64>) -> Result<RunOutput, ModelError> {
        let ctx = RunContext {
            cancel: CancellationToken::new(),
            threads: 1,
        };
        SyntheticModel.run(
            &RunInput {
                parameters,
                seed: 0,
            },
            &ctx,
        )
    }

    #[test]
    fn truth_reproduces_the_reference_curve_in_pascals() {
        let truth = truth_file();
        let params = ["k1", "rk_c", "rk_t", "mu", "Ds"]
            .iter()
            .map(|n| (n.replace("Ds", "D_s"), truth["truth"][n].as_f64().unwrap()))
            .collect();
        let out = run(params).unwrap();
        let sigma_kpa = truth["sigma_kPa"].as_array().unwrap();
        let e_true = truth["e_true_noise_free"].as_array().unwrap();
        assert_eq!(out.curve.x.len(), sigma_kpa.len());
        for i in 0..sigma_kpa.len() {
            // Same closed form as the Python reference, so agreement to
            // rounding (1e-12 relative) is expected; kPa -> Pa is exact here.
            let s = sigma_kpa[i].as_f64().unwrap() * 1e3;
            assert!((out.curve.x[i] - s).abs() <= 1e-9 * s, "stress {i}");
            assert!(
                (out.curve.y[i] - e_true[i].as_f64().unwrap()).abs() < 1e-12,
                "void ratio {i}"
            );
        }
    }

    #[test]
    fn a_missing_parameter_is_a_failure_naming_it() {
        let params = BTreeMap::from([("k1".to_string(), 1500.0)]);
        let err = run(params).unwrap_err();
        assert!(matches!(err, ModelError::Failed(_)));
        assert!(err.to_string().contains("rk_c"), "{err}");
    }
}
