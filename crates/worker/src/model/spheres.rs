//! The `spheres` model kind: plain spheres from the data file the campaign
//! carries, the law with the job's parameters, the protocol's stages
//! (`smectite_dem::spheres`), reported as the campaign's observable with the
//! coordination number as a series. With `seed_velocity_std`, the job's seed
//! gives every sphere Gaussian velocity components (no spin): each seed is
//! another thermal history of the one sample a data file holds.

use std::fmt::Write;
use std::time::{Duration, Instant};

use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64;

use smectite_api::{Observable, SphereLaw, SphereProtocol, same_shape};
use smectite_dem::io::lammps_data::parse_data_file;
use smectite_dem::protocol::RunOptions;
use smectite_dem::protocol::spec::Protocol;
use smectite_dem::spheres::{SphereModel, run_data};

use super::observed::{self, Series};
use super::{Model, ModelError, RunContext, RunInput, RunOutput};

/// The kind's name in error messages.
const KIND: &str = "spheres";

/// Mean contacts per sphere, posted beside the curve.
const SERIES: [Series; 1] = [("coordination", |r| r.coordination)];

/// One plain-sphere configuration; runs are independent and stateless.
#[derive(Debug, Clone)]
pub struct SpheresModel {
    /// The LAMMPS data file's text.
    pub data: String,
    /// The law before the job's parameters.
    pub law: SphereLaw,
    /// The stages.
    pub protocol: SphereProtocol,
    /// Which path of the run is the curve.
    pub observable: Observable,
    /// Wall-clock limit of one run.
    pub timeout: Duration,
    /// The std (m/s) of the seed's velocity components, if the seed sets them.
    pub seed_velocity_std: Option<f64>,
}

/// `data` with a `Velocities` section drawn from `seed`: Gaussian components of
/// std `std` for each atom of `ids`, in that order, no spin.
fn seeded_velocities(data: &str, ids: &[u64], std: f64, seed: u64) -> String {
    let mut rng = Pcg64::seed_from_u64(seed);
    let normal = Normal::new(0.0, std).expect("a finite std");
    let mut text = data.to_string();
    text.push_str("\nVelocities\n\n");
    for id in ids {
        let [vx, vy, vz] = [(); 3].map(|_| normal.sample(&mut rng));
        writeln!(text, "{id} {vx:.12e} {vy:.12e} {vz:.12e} 0 0 0").expect("a String");
    }
    text
}

impl SpheresModel {
    /// The engine's law with the job's parameters, and its protocol.
    fn job(&self, input: &RunInput) -> Result<(SphereModel, Protocol), ModelError> {
        let failed = |field: &str, e: String| ModelError::Failed(format!("{KIND}: {field}: {e}"));
        let mut law: SphereModel = same_shape(&self.law).map_err(|e| failed("model.law", e))?;
        for (name, value) in &input.parameters {
            law.set(name, *value)
                .map_err(|e| failed("parameters", e.to_string()))?;
        }
        let protocol = same_shape(&self.protocol).map_err(|e| failed("model.protocol", e))?;
        Ok((law, protocol))
    }
}

impl Model for SpheresModel {
    fn run(&self, input: &RunInput, ctx: &RunContext) -> Result<RunOutput, ModelError> {
        let started = Instant::now();
        let (law, protocol) = self.job(input)?;
        let parse = |text: &str| {
            parse_data_file(text, "model.data")
                .map_err(|e| ModelError::Failed(format!("{KIND}: {e}")))
        };
        let mut data = parse(&self.data)?;
        if let Some(std) = self.seed_velocity_std {
            let ids: Vec<u64> = data.atoms.iter().map(|a| a.id).collect();
            data = parse(&seeded_velocities(&self.data, &ids, std, input.seed))?;
        }
        let options = RunOptions {
            threads: ctx.threads.max(1),
            output_dir: None,
        };
        let out = observed::run_watched(KIND, self.timeout, ctx, |progress| {
            run_data(&data, &law, &protocol, &options, progress, started)
        })?;
        let records = observed::observed_records(KIND, &out.curve, &self.observable)?;
        Ok(RunOutput {
            curve: observed::observed_curve(&records, &self.observable, 1.0, &SERIES),
            particle_steps: Some(out.diagnostics.particle_steps as f64),
            warnings: out.diagnostics.warnings,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use smectite_api::{ObservableX, ObservableY};
    use smectite_dem::protocol::spec::{AxisDrive, StopCondition, StressMeasure};
    use smectite_dem::spheres::NormalKind;

    /// The 200-sphere gas of `config/spheres-campaign.toml`.
    const GAS: &str = include_str!("../../../../config/data/gas_N200.data");

    fn model(protocol: serde_json::Value, observable: Observable) -> SpheresModel {
        SpheresModel {
            data: GAS.into(),
            law: serde_json::from_value(serde_json::json!({
                "kn": 1000.0, "kt": 500.0, "gamma_n": 3.7e6, "mu": 0.3, "dt": 7.4e-9,
                "effects": {"rolling_cdt": {"mu_r": 0.1}}
            }))
            .unwrap(),
            protocol: serde_json::from_value(protocol).unwrap(),
            observable,
            timeout: Duration::from_secs(600),
            seed_velocity_std: None,
        }
    }

    fn input(params: &[(&str, f64)]) -> RunInput {
        RunInput {
            parameters: params.iter().map(|(n, v)| (n.to_string(), *v)).collect(),
            seed: 1,
        }
    }

    #[test]
    fn the_campaign_parts_become_the_engines_law_and_stages_with_the_jobs_parameters() {
        let m = model(
            serde_json::json!({"sample_every": 50, "stages": [
                {"name": "load", "axes": ["fixed", "fixed", {"engineering_strain_per_step": -1e-5}],
                 "until": [{"stress_at_least": {"measure": "zz", "pa": 3e6}}, {"steps": 900}],
                 "max_steps": 1000},
                {"name": "unload", "axes": ["fixed", "fixed", {"strain_per_step": 1e-5}],
                 "until": [{"stress_at_most": {"measure": "mean", "pa": 1e5}}],
                 "max_steps": 1000, "quasi_static": false}
            ]}),
            Observable::default(),
        );
        let (law, protocol) = m.job(&input(&[("kn", 2000.0), ("mu_r", 0.2)])).unwrap();
        assert_eq!(
            (law.normal, law.kn, law.kt, law.mu, law.dt),
            (NormalKind::Hooke, 2000.0, 500.0, 0.3, 7.4e-9)
        );
        assert_eq!(law.effects.rolling_cdt.unwrap().mu_r, 0.2);
        assert!(law.effects.cohesion_sjkr.is_none());
        assert_eq!(protocol.sample_every, 50);
        let [load, unload] = &protocol.stages[..] else {
            panic!("two stages")
        };
        assert_eq!(
            load.axes,
            [
                AxisDrive::Fixed,
                AxisDrive::Fixed,
                AxisDrive::EngineeringStrainPerStep(-1e-5)
            ]
        );
        assert_eq!(
            load.until,
            vec![
                StopCondition::StressAtLeast {
                    measure: StressMeasure::Zz,
                    pa: 3e6
                },
                StopCondition::Steps(900)
            ]
        );
        assert!(load.quasi_static && !unload.quasi_static);
        assert_eq!(
            unload.until,
            vec![StopCondition::StressAtMost {
                measure: StressMeasure::Mean,
                pa: 1e5
            }]
        );
        let err = m
            .job(&input(&[("cohesion_energy_density", 1.0)]))
            .unwrap_err();
        assert!(err.to_string().contains("effects.cohesion_sjkr"), "{err}");
    }

    #[test]
    fn a_gas_compressed_on_all_axes_follows_the_imposed_volume_and_posts_its_coordination() {
        // 2000 steps of 200 spheres: a fraction of a second in release.
        let rate: f64 = -1e-5;
        let m = model(
            serde_json::json!({"sample_every": 100, "stages": [
                {"name": "isotropic", "axes": [{"strain_per_step": rate}, {"strain_per_step": rate},
                    {"strain_per_step": rate}],
                 "until": [{"steps": 2000}], "max_steps": 2000, "quasi_static": false}
            ]}),
            Observable {
                stages: vec!["isotropic".into()],
                x: ObservableX::Step,
                y: ObservableY::E,
            },
        );
        let ctx = RunContext {
            cancel: tokio_util::sync::CancellationToken::new(),
            threads: 1,
        };
        let out = m.run(&input(&[]), &ctx).unwrap();
        let c = &out.curve;
        assert!(c.x.len() >= 20, "{} records", c.x.len());
        assert_eq!(c.x[0], 0.0);
        // The box volume goes as (1 + r)^{3n} and the solid volume stays:
        // 1 + e_n = (1 + e_0)(1 + r)^{3n}, to rounding of the box update.
        for (x, e) in c.x.iter().zip(&c.y) {
            let want = (1.0 + c.y[0]) * (1.0 + rate).powf(3.0 * x) - 1.0;
            assert!(
                (e - want).abs() < 1e-9 * (1.0 + want),
                "step {x}: e {e} vs {want}"
            );
        }
        // The gas at solid fraction 0.3 is still a gas at 0.32: few contacts.
        let z = &c.series["coordination"];
        assert_eq!(z.len(), c.x.len());
        assert!(z.iter().all(|z| (0.0..2.0).contains(z)), "{z:?}");
        assert_eq!(
            c.series.keys().collect::<Vec<_>>(),
            vec!["coordination"],
            "no cluster void ratios for plain spheres"
        );
    }
}
