//! The plain-sphere simulator of a discovery (campaign kind `spheres`, candidate kind
//! `plain_sphere`): the base law, and per candidate the same law with its effect on.
//!
//! - `rolling_resistance` and `cohesion` add LIGGGHTS `rolling_friction cdt` and
//!   `cohesion sjkr` at null strength; the run's `mu_r` or `cohesion_energy_density`
//!   sets them.
//! - `hertz` switches the normal force to LAMMPS `gran/hertz/history`, whose k_n, k_t
//!   and γ_n multiply sqrt(δ R_eff). The base's values are mapped onto it by one rule:
//!   equal force (and damping) at the reference overlap δ* = f*/k_n of the linear law,
//!   f* = (2 R̄)² σ*, the mean contact force at the stress σ* by Love's formula
//!   p = Z φ f̄ / (4π R̄²) with Z φ ≈ π; σ* is the largest stress threshold of the
//!   protocol. So each of the three is divided by sqrt(δ* R̄/2).
//! - A data file holds one fixed sample, so the seed gives the gas its thermal state:
//!   every sphere starts with Gaussian velocity components of std
//!   [`VELOCITY_FRACTION`] of the fastest box side of the first stage (no spin). The
//!   compaction of a gas is chaotic, so that perturbation grows into a different packing:
//!   the seed-to-seed scatter of these runs is that of one gas's thermal history, not of
//!   independent gases.

use super::run::run_curve;
use anyhow::{Context, bail};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64;
use smectite_api::{
    ModelSpec, Observable, SphereAxis, SphereLaw, SphereNormal, SphereProtocol, SphereStop,
    same_shape,
};
use smectite_calib::SimCurve;
use smectite_dem::io::lammps_data::{DataFile, parse_data_file};
use smectite_dem::spheres::SphereModel;
use smectite_discover::{Candidate, Point, Simulator, Variant};
use smectite_worker::model::{RunInput, SpheresModel};
use std::collections::BTreeMap;
use std::fmt::Write;
use std::time::Duration;

/// The model kind the candidates name for the `spheres` campaign kind.
pub const PLAIN_SPHERE: &str = "plain_sphere";

/// Velocity std of the seeded gas, as a fraction of the first stage's fastest box side.
pub const VELOCITY_FRACTION: f64 = 0.1;

/// The `spheres` kind's simulator.
pub struct Spheres {
    data: String,
    atoms: Vec<u64>,
    velocity_std: f64,
    base: SphereLaw,
    effects: BTreeMap<String, SphereLaw>,
    protocol: SphereProtocol,
    observable: Observable,
    timeout: Duration,
    fixed: BTreeMap<String, f64>,
    /// The rule of `hertz`: f* (N) and R̄/2 (m).
    hertz: (f64, f64),
    threads: usize,
}

impl Spheres {
    /// The simulator of `spec` (a `spheres` model) and its candidates. Refuses a free or
    /// fixed name the law does not know, a candidate this kind has no simulator for, and
    /// a data file that already carries velocities (the seed sets them).
    pub fn new(
        spec: &ModelSpec,
        fixed: &BTreeMap<String, f64>,
        free: &[String],
        candidates: &[Candidate],
        threads: usize,
    ) -> anyhow::Result<Self> {
        let ModelSpec::Spheres {
            data,
            law,
            protocol,
            observable,
            timeout_s,
        } = spec
        else {
            bail!("model.kind: expected spheres");
        };
        let file = parse_data_file(data, "model.data").map_err(|e| anyhow::anyhow!("{e}"))?;
        if file
            .atoms
            .iter()
            .any(|a| a.velocity.norm() > 0.0 || a.angular_velocity.norm() > 0.0)
        {
            bail!(
                "model.data: has a Velocities section; expected a sample at rest (the discovery's seed sets the velocities)"
            );
        }
        check_names(law, "parameters", free)?;
        check_names(law, "fixed", &fixed.keys().cloned().collect::<Vec<_>>())?;
        if law.normal != SphereNormal::Hooke {
            bail!("model.law.normal: expected hooke (the `hertz` candidate is the Hertzian law)");
        }
        let mut effects = BTreeMap::new();
        for c in candidates {
            let mut extended = *law;
            match c.name.as_str() {
                "rolling_resistance" => {
                    extended.effects.rolling_cdt = Some(smectite_api::RollingCdtSpec { mu_r: 0.0 })
                }
                "cohesion" => {
                    extended.effects.cohesion_sjkr = Some(smectite_api::CohesionSjkrSpec {
                        energy_density: 0.0,
                    })
                }
                "hertz" => extended.normal = SphereNormal::Hertz,
                other => bail!("discover.candidates: `{other}` has no plain-sphere simulator"),
            }
            effects.insert(c.name.clone(), extended);
        }
        let mean_radius = mean_radius(&file);
        let stress = reference_stress(protocol)?;
        Ok(Self {
            data: data.clone(),
            atoms: file.atoms.iter().map(|a| a.id).collect(),
            velocity_std: VELOCITY_FRACTION * side_speed(&file, law, protocol),
            base: *law,
            effects,
            protocol: protocol.clone(),
            observable: observable.clone(),
            timeout: Duration::from_secs(*timeout_s),
            fixed: fixed.clone(),
            hertz: ((2.0 * mean_radius).powi(2) * stress, mean_radius / 2.0),
            threads,
        })
    }

    /// The data file with the seed's velocities.
    fn seeded_data(&self, seed: u64) -> String {
        let mut rng = Pcg64::seed_from_u64(seed);
        let normal = Normal::new(0.0, self.velocity_std).expect("a finite std");
        let mut text = self.data.clone();
        text.push_str("\nVelocities\n\n");
        for id in &self.atoms {
            let [vx, vy, vz] = [(); 3].map(|_| normal.sample(&mut rng));
            writeln!(text, "{id} {vx:.12e} {vy:.12e} {vz:.12e} 0 0 0").expect("a String");
        }
        text
    }

    /// The run's parameters: fixed, then the point's; for `hertz` with k_n, k_t and γ_n
    /// mapped by the rule of the module.
    fn parameters(&self, effect: Option<&str>, point: Point<'_>) -> BTreeMap<String, f64> {
        let mut p = self.fixed.clone();
        p.extend(
            point
                .names
                .iter()
                .cloned()
                .zip(point.values.iter().copied()),
        );
        if effect == Some("hertz") {
            let value = |p: &BTreeMap<String, f64>, name: &str, law: f64| {
                p.get(name).copied().unwrap_or(law)
            };
            let kn = value(&p, "kn", self.base.kn);
            let factor = hertz_factor(kn, self.hertz.0, self.hertz.1);
            for (name, law) in [
                ("kn", self.base.kn),
                ("kt", self.base.kt),
                ("gamma_n", self.base.gamma_n),
            ] {
                let v = value(&p, name, law) * factor;
                p.insert(name.into(), v);
            }
        }
        p
    }
}

/// The Hertz coefficients over the linear ones: equal force at δ* = f*/k_n,
/// 1/sqrt(δ* R_eff).
pub fn hertz_factor(kn: f64, force: f64, r_eff: f64) -> f64 {
    1.0 / (force / kn * r_eff).sqrt()
}

impl Simulator for Spheres {
    fn simulate(&self, variant: Variant<'_>, point: Point<'_>, seed: u64) -> Option<SimCurve> {
        let law = match variant.effect {
            None => self.base,
            Some(e) => *self.effects.get(e)?,
        };
        let model = SpheresModel {
            data: self.seeded_data(seed),
            law,
            protocol: self.protocol.clone(),
            observable: self.observable.clone(),
            timeout: self.timeout,
        };
        let input = RunInput {
            parameters: self.parameters(variant.effect, point),
            seed,
        };
        run_curve(&model, &input, self.threads, variant)
    }
}

/// Every name of `field` must be a calibration name of the law.
fn check_names(law: &SphereLaw, field: &str, names: &[String]) -> anyhow::Result<()> {
    let mut engine: SphereModel = same_shape(law).map_err(|e| anyhow::anyhow!("model.law: {e}"))?;
    for name in names {
        engine
            .set(name, 1.0)
            .with_context(|| format!("{field}: `{name}` on the spheres law"))?;
    }
    Ok(())
}

fn mean_radius(file: &DataFile) -> f64 {
    file.atoms.iter().map(|a| a.radius).sum::<f64>() / file.atoms.len().max(1) as f64
}

/// The largest stress a stage loads to: the reference stress of the `hertz` rule.
fn reference_stress(protocol: &SphereProtocol) -> anyhow::Result<f64> {
    protocol
        .stages
        .iter()
        .flat_map(|s| &s.until)
        .filter_map(|stop| match stop {
            SphereStop::StressAtLeast { pa, .. } => Some(*pa),
            _ => None,
        })
        .filter(|pa| *pa > 0.0)
        .reduce(f64::max)
        .context("model.protocol: no stage loads to a positive stress (stress_at_least); expected one for the `hertz` candidate's reference force")
}

/// The fastest box side of the first stage, m/s.
fn side_speed(file: &DataFile, law: &SphereLaw, protocol: &SphereProtocol) -> f64 {
    let lengths = file.periodic_box.lengths;
    let rates = protocol.stages.first().map_or([0.0; 3], |s| {
        s.axes.map(|a| match a {
            SphereAxis::Fixed => 0.0,
            SphereAxis::StrainPerStep(r) | SphereAxis::EngineeringStrainPerStep(r) => r.abs(),
        })
    });
    (0..3)
        .map(|k| rates[k] * lengths[k] / law.dt)
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use smectite_discover::candidate::{catalogue, select};

    /// The 200-sphere gas of `config/discover-spheres.toml`.
    const GAS: &str = include_str!("../../../../config/data/gas_N200.data");

    /// The gas compressed on all axes for 6000 steps (to solid fraction 0.51: a dense
    /// gas with transient contacts), its σ_zz against step.
    fn spec(data: &str) -> ModelSpec {
        serde_json::from_value(serde_json::json!({
            "kind": "spheres", "data": data,
            "law": {"kn": 1000.0, "kt": 500.0, "gamma_n": 3.7e6, "mu": 0.3, "dt": 7.4e-9},
            "protocol": {"sample_every": 100, "stages": [
                {"name": "iso", "axes": [{"strain_per_step": -3e-5}, {"strain_per_step": -3e-5},
                    {"strain_per_step": -3e-5}],
                 "until": [{"stress_at_least": {"measure": "mean", "pa": 1e9}}, {"steps": 6000}],
                 "max_steps": 6000, "quasi_static": false}]},
            "observable": {"stages": ["iso"], "x": "step", "y": "sigma_zz_pa"}
        }))
        .unwrap()
    }

    fn simulator(data: &str, candidates: &[&str]) -> anyhow::Result<Spheres> {
        let names: Vec<String> = candidates.iter().map(|c| (*c).into()).collect();
        let chosen = match names.is_empty() {
            true => Vec::new(),
            false => select(&catalogue(), PLAIN_SPHERE, Some(&names))?,
        };
        Spheres::new(&spec(data), &BTreeMap::new(), &["mu".into()], &chosen, 1)
    }

    #[test]
    fn the_seed_sets_the_gas_velocities_so_two_seeds_give_two_samples_and_one_seed_replays() {
        let sim = simulator(GAS, &[]).unwrap();
        // 0.1 of the fastest side: 3e-5 × 1.879e-4 m / 7.4e-9 s = 0.762 m/s.
        assert!(
            (sim.velocity_std - 0.0762).abs() < 1e-4,
            "{}",
            sim.velocity_std
        );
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

    #[test]
    fn a_sample_with_velocities_an_unknown_name_or_a_hertz_base_is_refused_naming_the_field() {
        let moving = format!("{GAS}\nVelocities\n\n1 0.1 0 0 0 0 0\n");
        let err = simulator(&moving, &[]).err().unwrap().to_string();
        assert!(
            err.starts_with("model.data: has a Velocities section"),
            "{err}"
        );
        let chosen = select(&catalogue(), PLAIN_SPHERE, None).unwrap();
        let err = Spheres::new(&spec(GAS), &BTreeMap::new(), &["mu_r".into()], &chosen, 1)
            .err()
            .unwrap();
        assert!(
            format!("{err:#}").starts_with("parameters: `mu_r`"),
            "{err:#}"
        );
        let mut hertz = spec(GAS);
        if let ModelSpec::Spheres { law, .. } = &mut hertz {
            law.normal = SphereNormal::Hertz;
        }
        let err = Spheres::new(&hertz, &BTreeMap::new(), &[], &chosen, 1)
            .err()
            .unwrap();
        assert!(err.to_string().starts_with("model.law.normal"), "{err}");
    }

    #[test]
    fn the_hertz_variant_gets_kn_kt_and_gamma_scaled_by_one_factor_the_others_the_point() {
        let sim = simulator(GAS, &["hertz", "cohesion"]).unwrap();
        let names = ["kn".to_string(), "mu".to_string()];
        let point = Point {
            names: &names,
            values: &[2000.0, 0.2],
        };
        let linear = sim.parameters(Some("cohesion"), point);
        assert_eq!(linear.len(), 2);
        assert_eq!((linear["kn"], linear["mu"]), (2000.0, 0.2));
        let hertz = sim.parameters(Some("hertz"), point);
        let f = hertz_factor(2000.0, sim.hertz.0, sim.hertz.1);
        assert_eq!(hertz["kn"], 2000.0 * f);
        assert_eq!(hertz["kt"], 500.0 * f);
        assert_eq!(hertz["gamma_n"], 3.7e6 * f);
        assert_eq!(hertz["mu"], 0.2);
        // f* = (2 R̄)² σ*, σ* the protocol's largest threshold (1e9 Pa here).
        assert!((sim.hertz.0 / (4.0 * (2.0 * sim.hertz.1).powi(2) * 1e9) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn the_hertz_law_mapped_by_the_rule_carries_the_linear_force_at_the_reference_overlap() {
        // Linear: f = k_n δ*, δ* = f*/k_n. Hertz: f = k_n^H sqrt(δ R_eff) δ.
        let (kn, force, r_eff) = (1000.0, 2.9e-3, 1.34e-5);
        let delta = force / kn;
        let hertz = kn * hertz_factor(kn, force, r_eff);
        let f = hertz * (delta * r_eff).sqrt() * delta;
        assert!((f - force).abs() < 1e-12 * force, "{f} vs {force}");
    }
}
