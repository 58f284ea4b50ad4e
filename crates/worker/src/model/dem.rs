//! The `dem_oedometer` model kind: the oedometric protocol of
//! `smectite_dem::protocol` on a thesis preset's sample, reported as the
//! campaign's observable (by default the uniaxial stage's σ_zz (Pa) → e
//! curve; a chemical preset's strain–time path through the fluid change, for
//! instance) with `e_macro` and `e_micro` series.
//!
//! Stiffness scaling (thesis §4.3): under strain-per-step control with a
//! time step proportional to sqrt(m/k), multiplying every stiffness by c
//! leaves the trajectory unchanged and multiplies every stress by c
//! (`crates/dem/tests/dem/stiffness_scaling.rs` checks it), so a run at a
//! reference k1 serves every k1.

use smectite_api::{Curve, Observable, StiffnessScaling};
use smectite_dem::protocol::curve::{CurveRecord, UNIAXIAL_STAGE};
use smectite_dem::protocol::presets::lookup;
use smectite_dem::protocol::{ProtocolJob, RunOptions, run};
use smectite_dem::sample::SampleSpec;

use super::observed::{self, Series};
use super::{Model, ModelError, RunContext, RunInput, RunOutput};

/// The kind's name in error messages.
const KIND: &str = "dem_oedometer";

/// The stiffness parameter the scaling acts on.
const K1: &str = "k1";

/// One DEM oedometer configuration; runs are independent and stateless.
#[derive(Debug, Clone)]
pub struct DemOedometerModel {
    /// The thesis preset giving the model, its defaults and the protocol.
    pub preset: String,
    /// The sample size.
    pub sample: SampleSpec,
    /// Factor on every strain per step of the preset.
    pub strain_rate_scale: f64,
    /// How k1 enters the run.
    pub stiffness: StiffnessScaling,
    /// Which path of the run is the curve.
    pub observable: Observable,
    /// Wall-clock limit of one run.
    pub timeout: std::time::Duration,
}

impl DemOedometerModel {
    /// The protocol job of one parameter set, and the factor that takes the
    /// simulated stresses to the job's k1 (`None` when anchored: it is only
    /// known from the curve).
    fn job(&self, input: &RunInput) -> Result<(ProtocolJob, Option<f64>), ModelError> {
        let p =
            lookup(&self.preset).map_err(|e| ModelError::Failed(format!("model.preset: {e}")))?;
        let mut model = p.model;
        for (name, value) in &input.parameters {
            model
                .set(name, *value)
                .map_err(|e| ModelError::Failed(e.to_string()))?;
        }
        let factor = match self.stiffness {
            StiffnessScaling::Simulated => Some(1.0),
            StiffnessScaling::Rescaled { reference_k1 } => {
                let k1 = input.parameters.get(K1).copied().ok_or_else(|| {
                    ModelError::Failed(
                        "parameter k1: missing; the rescaled stiffness mode needs k1 as a free or fixed parameter"
                            .into(),
                    )
                })?;
                Some(k1 / reference_k1)
            }
            StiffnessScaling::Anchored { .. } => None,
        };
        if let StiffnessScaling::Rescaled { reference_k1 }
        | StiffnessScaling::Anchored { reference_k1, .. } = self.stiffness
        {
            model
                .set(K1, reference_k1)
                .map_err(|e| ModelError::Failed(e.to_string()))?;
        }
        // Records, and the stop checks made at them, keep the preset's strain
        // spacing: a faster rate must not overshoot the stages' void ratios.
        let protocol = p.protocol.with_strain_rate_scaled(self.strain_rate_scale);
        let job = ProtocolJob {
            parameters: model,
            protocol,
            sample: self.sample,
            seed: input.seed,
        };
        Ok((job, factor))
    }
}

/// Half-width of the void-ratio window over which the anchor stress is
/// averaged: small samples give stresses that scatter from record to record.
const ANCHOR_WINDOW: f64 = 0.02;

/// The macro and micro void ratios, posted beside the curve.
const SERIES: [Series; 2] = [("e_macro", |r| r.e_macro), ("e_micro", |r| r.e_micro)];

/// The observed path with the void-ratio series.
fn observed_curve(records: &[&CurveRecord], observable: &Observable, factor: f64) -> Curve {
    observed::observed_curve(records, observable, factor, &SERIES)
}

impl Model for DemOedometerModel {
    fn run(&self, input: &RunInput, ctx: &RunContext) -> Result<RunOutput, ModelError> {
        let (job, factor) = self.job(input)?;
        let options = RunOptions {
            threads: ctx.threads.max(1),
            output_dir: None,
        };
        let out = observed::run_watched(KIND, self.timeout, ctx, |progress| {
            run(&job, &options, progress)
        })?;
        let observed = observed::observed_records(KIND, &out.curve, &self.observable)?;
        let curve = match (factor, self.stiffness) {
            (Some(c), _) => observed_curve(&observed, &self.observable, c),
            (
                None,
                StiffnessScaling::Anchored {
                    reference_k1,
                    void_ratio,
                    stress_pa,
                },
            ) => {
                let uniaxial: Vec<&CurveRecord> = out.curve.stage(UNIAXIAL_STAGE).collect();
                let sigma = out
                    .curve
                    .mean_sigma_zz_near_void_ratio(UNIAXIAL_STAGE, void_ratio, ANCHOR_WINDOW)
                    .filter(|s| *s > 0.0)
                    .ok_or_else(|| {
                        let span = uniaxial.first().zip(uniaxial.last()).map_or(
                            "it recorded nothing".to_string(),
                            |(a, b)| format!("it ran from e = {:.4} to {:.4}", a.e, b.e),
                        );
                        ModelError::Failed(format!(
                            "dem_oedometer: no positive mean stress within {ANCHOR_WINDOW} of the anchor void ratio \
                             {void_ratio} on the uniaxial curve ({span})"
                        ))
                    })?;
                let c = stress_pa / sigma;
                let mut curve = observed_curve(&observed, &self.observable, c);
                curve
                    .series
                    .insert(K1.to_string(), vec![reference_k1 * c; observed.len()]);
                curve
            }
            (None, _) => unreachable!("only the anchored mode leaves the factor to the curve"),
        };
        Ok(RunOutput {
            curve,
            particle_steps: Some(out.diagnostics.particle_steps as f64),
            warnings: out.diagnostics.warnings,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use smectite_api::{ObservableX, ObservableY};
    use std::collections::BTreeMap;

    fn record(e: f64, sigma_zz_pa: f64) -> CurveRecord {
        CurveRecord {
            stage: UNIAXIAL_STAGE.into(),
            step: 0,
            time_s: 0.0,
            e,
            e_macro: e / 2.0,
            e_micro: 0.4,
            e_micro_gyration: 0.4,
            sigma_xx_pa: 0.0,
            sigma_yy_pa: 0.0,
            sigma_zz_pa,
            sigma_mean_pa: 0.0,
            ke_over_ue: 0.0,
            inertia_number: 0.0,
            coordination: 0.0,
            delta0: 0.0,
        }
    }

    #[test]
    fn the_curve_scales_stresses_only() {
        let r = [record(1.0, 1e4), record(0.95, 3e4)];
        let refs: Vec<&CurveRecord> = r.iter().collect();
        let c = observed_curve(&refs, &Observable::default(), 2.0);
        assert_eq!(c.x, vec![2e4, 6e4]);
        assert_eq!(c.y, vec![1.0, 0.95]);
        assert_eq!(c.series["e_macro"], vec![0.5, 0.475]);
    }

    #[test]
    fn a_strain_time_observable_counts_from_the_first_chosen_record() {
        let mut r = [record(1.0, 1e6), record(0.9, 1e6), record(0.8, 1e6)];
        for (i, rec) in r.iter_mut().enumerate() {
            rec.step = 1000 + 10 * i as u64;
            rec.time_s = 2.0 + i as f64;
            rec.delta0 = 0.123 * (1.0 + i as f64);
        }
        let refs: Vec<&CurveRecord> = r.iter().collect();
        let observable = |x, y| Observable {
            stages: vec!["chemical".into()],
            x,
            y,
        };
        let c = observed_curve(
            &refs,
            &observable(ObservableX::TimeS, ObservableY::VolumetricStrain),
            3.0,
        );
        // At 3 times the stiffness the same steps take 1/sqrt(3) of the time.
        assert_eq!(c.x, vec![0.0, 1.0 / 3f64.sqrt(), 2.0 / 3f64.sqrt()]);
        // ε_v = (e0 − e)/(1 + e0) with e0 = 1: 0, 0.05, 0.1 (to rounding).
        for (got, want) in c.y.iter().zip([0.0, 0.05, 0.1]) {
            assert!((got - want).abs() < 1e-15, "{got} vs {want}");
        }
        let steps = observed_curve(&refs, &observable(ObservableX::Step, ObservableY::E), 3.0);
        assert_eq!(
            (steps.x, steps.y),
            (vec![0.0, 10.0, 20.0], vec![1.0, 0.9, 0.8])
        );
        let d = observed_curve(&refs, &observable(ObservableX::Delta0, ObservableY::E), 3.0);
        assert_eq!(d.x, vec![0.123, 0.246, 0.123 * 3.0]);
    }

    #[test]
    fn a_tiny_salinisation_run_returns_its_strain_time_path_through_the_fluid_change() {
        // 8 clusters of 10 spheres at ten times the thesis's rates: seconds.
        let model = DemOedometerModel {
            preset: "DW_NC_Sa_Mo_1600".into(),
            sample: SampleSpec {
                clusters: 8,
                particles_per_cluster: 10,
                templates: 2,
                ..SampleSpec::thesis_dual_porosity()
            },
            strain_rate_scale: 10.0,
            stiffness: StiffnessScaling::Simulated,
            timeout: std::time::Duration::from_secs(3600),
            observable: Observable {
                stages: vec!["chemical".into()],
                x: ObservableX::TimeS,
                y: ObservableY::VolumetricStrain,
            },
        };
        let ctx = RunContext {
            cancel: tokio_util::sync::CancellationToken::new(),
            threads: 1,
        };
        let input = RunInput {
            parameters: BTreeMap::new(),
            seed: 3,
        };
        let out = model.run(&input, &ctx).unwrap();
        let c = &out.curve;
        assert!(c.x.len() >= 2, "{} points", c.x.len());
        assert_eq!((c.x[0], c.y[0]), (0.0, 0.0));
        assert!(c.x.windows(2).all(|w| w[1] > w[0]), "time increases");
        assert_eq!(c.series["e_micro"].len(), c.x.len());
        // Salinisation (δ0 0.123 → 0.251) shrinks the aggregates at a held
        // stress: the sample compresses, whatever the sample's scatter.
        let last = *c.y.last().unwrap();
        assert!(last > 0.0, "final volumetric strain {last}");
    }

    #[test]
    fn rescaled_mode_needs_k1_and_simulates_the_reference() {
        let model = DemOedometerModel {
            preset: "febex-water".into(),
            sample: SampleSpec::thesis_dual_porosity(),
            strain_rate_scale: 1.0,
            stiffness: StiffnessScaling::Rescaled {
                reference_k1: 100.0,
            },
            observable: Observable::default(),
            timeout: std::time::Duration::from_secs(3600),
        };
        let input = |params: &[(&str, f64)]| RunInput {
            parameters: params.iter().map(|(n, v)| (n.to_string(), *v)).collect(),
            seed: 1,
        };
        let err = model.job(&input(&[("mu", 0.1)])).unwrap_err();
        assert!(err.to_string().contains("k1"), "{err}");
        let (job, factor) = model.job(&input(&[("k1", 250.0), ("mu", 0.1)])).unwrap();
        assert_eq!(factor, Some(2.5));
        let smectite_dem::sample::parameters::ModelParameters::DualPorosity(p) = job.parameters
        else {
            panic!("febex-water is dual porosity")
        };
        assert_eq!((p.k1_n_per_m, p.mu), (100.0, 0.1));
    }

    #[test]
    fn unknown_presets_and_parameters_are_named() {
        let mut model = DemOedometerModel {
            preset: "febex".into(),
            sample: SampleSpec::thesis_dual_porosity(),
            strain_rate_scale: 1.0,
            stiffness: StiffnessScaling::Simulated,
            observable: Observable::default(),
            timeout: std::time::Duration::from_secs(3600),
        };
        let input = RunInput {
            parameters: BTreeMap::from([("zeta".to_string(), 1.0)]),
            seed: 1,
        };
        assert!(
            model
                .job(&input)
                .unwrap_err()
                .to_string()
                .contains("febex-water")
        );
        model.preset = "febex-water".into();
        assert!(model.job(&input).unwrap_err().to_string().contains("zeta"));
    }
}
