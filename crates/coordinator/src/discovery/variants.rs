//! The one mapping from a discovery's model variant (the base model kind, at most one
//! candidate effect switched on) and a point of its parameters to a job a worker runs:
//! a [`ModelSpec`] and the job's parameters. `smectite discover` runs these jobs
//! in-process through the worker's model code; the coordinator queues them for workers.
//!
//! - `analytic`: the test-bed kind with the effect named ([`ModelSpec::Analytic`]).
//! - `dem_oedometer` on a single-porosity preset: `micro_porosity` is the same model on
//!   a dual-porosity preset (`discover.micro_porosity_preset`), its `delta0` and `rk_c`
//!   the preset's slots.
//! - `spheres` (candidate kind `plain_sphere`): `rolling_resistance` and `cohesion` add
//!   LIGGGHTS `rolling_friction cdt` and `cohesion sjkr` at null strength, the run's
//!   `mu_r` or `cohesion_energy_density` setting them. `hertz` switches the normal force
//!   to LAMMPS `gran/hertz/history`, whose k_n, k_t and γ_n multiply sqrt(δ R_eff): the
//!   base's values are mapped onto it by equal force (and damping) at the reference
//!   overlap δ* = f*/k_n of the linear law, f* = (2 R̄)² σ*, the mean contact force at
//!   the stress σ* by Love's formula p = Z φ f̄ / (4π R̄²) with Z φ ≈ π; σ* is the
//!   largest stress threshold of the protocol. So each of the three is divided by
//!   sqrt(δ* R̄/2). A data file holds one sample, so the seed gives the gas its thermal
//!   state ([`VELOCITY_FRACTION`] of the first stage's fastest box side as the std of
//!   each velocity component, `seed_velocity_std`): the compaction is chaotic, so that
//!   perturbation grows into another packing.

use smectite_api::{
    CohesionSjkrSpec, ModelSpec, RollingCdtSpec, SphereAxis, SphereLaw, SphereNormal,
    SphereProtocol, SphereStop, same_shape,
};
use smectite_dem::io::lammps_data::{DataFile, parse_data_file};
use smectite_dem::protocol::presets::lookup;
use smectite_dem::sample::parameters::ModelParameters;
use smectite_dem::spheres::SphereModel;
use smectite_discover::candidate::ANALYTIC;
use smectite_discover::{Candidate, Point, Variant};
use std::collections::BTreeMap;

/// The model kind the candidates name for the `spheres` campaign kind.
pub const PLAIN_SPHERE: &str = "plain_sphere";

/// Velocity std of the seeded gas, as a fraction of the first stage's fastest box side.
pub const VELOCITY_FRACTION: f64 = 0.1;

/// The `micro_porosity` preset when the discovery names none.
pub const DEFAULT_MICRO_POROSITY_PRESET: &str = "febex-water-nc";

/// The model kind a campaign model is for the candidates (`analytic`,
/// `single_porosity`, `dual_porosity`, `plain_sphere`).
pub fn kind(model: &ModelSpec) -> Result<String, String> {
    Ok(match model {
        ModelSpec::Analytic { effect: None, .. } => ANALYTIC.into(),
        ModelSpec::Analytic {
            effect: Some(_), ..
        } => {
            return Err(
                "model.effect: the base model of a discovery has no effect switched on; expected none".into(),
            );
        }
        ModelSpec::DemOedometer { preset, .. } => dem_kind(preset)?.into(),
        ModelSpec::Spheres { .. } => PLAIN_SPHERE.into(),
        _ => {
            return Err(
                "model.kind: this kind has no discovery; expected analytic, dem_oedometer or spheres"
                    .into(),
            );
        }
    })
}

/// The model kind of a `dem_oedometer` preset: its engine model.
fn dem_kind(preset: &str) -> Result<&'static str, String> {
    let p = lookup(preset).map_err(|e| format!("model.preset: {e}"))?;
    Ok(match p.model {
        ModelParameters::SinglePorosity(_) => "single_porosity",
        ModelParameters::DualPorosity(_) => "dual_porosity",
    })
}

/// The `hertz` rule of a `spheres` discovery: f* (N), R̄/2 (m), and the base law.
#[derive(Debug, Clone, Copy, PartialEq)]
struct HertzRule {
    force: f64,
    r_eff: f64,
    law: SphereLaw,
}

/// Every variant's job model, and the rule for its parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Variants {
    base: ModelSpec,
    effects: BTreeMap<String, ModelSpec>,
    fixed: BTreeMap<String, f64>,
    hertz: Option<HertzRule>,
}

impl Variants {
    /// The variants of `model` (the base) for `candidates`, with `fixed` in every job.
    /// Refuses a free or fixed name a variant's model does not know, a candidate the kind
    /// has no model for, naming the field.
    pub fn new(
        model: &ModelSpec,
        fixed: &BTreeMap<String, f64>,
        free: &[String],
        candidates: &[Candidate],
        micro_porosity_preset: &str,
    ) -> Result<Self, String> {
        kind(model)?;
        let fixed_names: Vec<String> = fixed.keys().cloned().collect();
        let mut effects = BTreeMap::new();
        let mut hertz = None;
        let base = match model {
            ModelSpec::Analytic { effect: None, .. } => {
                if !fixed.is_empty() {
                    return Err(
                        "fixed: the analytic model has no fixed parameters; expected none".into(),
                    );
                }
                for c in candidates {
                    let mut extended = model.clone();
                    if let ModelSpec::Analytic { effect, .. } = &mut extended {
                        *effect = Some(c.name.clone());
                    }
                    effects.insert(c.name.clone(), extended);
                }
                model.clone()
            }
            ModelSpec::DemOedometer { preset, .. } => {
                preset_names(preset, "parameters", free)?;
                preset_names(preset, "fixed", &fixed_names)?;
                for c in candidates {
                    let extended = match c.name.as_str() {
                        "micro_porosity" => {
                            if dem_kind(micro_porosity_preset)? != "dual_porosity" {
                                return Err(format!(
                                    "discover.micro_porosity_preset = {micro_porosity_preset:?}: expected a dual-porosity preset (febex-water-nc, febex-water, ...)"
                                ));
                            }
                            let mut extended = model.clone();
                            if let ModelSpec::DemOedometer { preset, .. } = &mut extended {
                                *preset = micro_porosity_preset.into();
                            }
                            extended
                        }
                        // Parameters of the base's own model, off at 0 (`mu_r`,
                        // `cohesion_energy_density`): the job carries them.
                        "inter_aggregate_rolling" | "inter_aggregate_cohesion" => model.clone(),
                        other => {
                            return Err(format!("discover.candidates: `{other}` has no DEM model"));
                        }
                    };
                    effects.insert(c.name.clone(), extended);
                }
                model.clone()
            }
            ModelSpec::Spheres {
                data,
                law,
                protocol,
                seed_velocity_std,
                ..
            } => {
                let file = parse_data_file(data, "model.data").map_err(|e| e.to_string())?;
                if file
                    .atoms
                    .iter()
                    .any(|a| a.velocity.norm() > 0.0 || a.angular_velocity.norm() > 0.0)
                {
                    return Err(
                        "model.data: has a Velocities section; expected a sample at rest (the discovery's seed sets the velocities)".into(),
                    );
                }
                law_names(law, "parameters", free)?;
                law_names(law, "fixed", &fixed_names)?;
                if law.normal != SphereNormal::Hooke {
                    return Err(
                        "model.law.normal: expected hooke (the `hertz` candidate is the Hertzian law)"
                            .into(),
                    );
                }
                let mut base = model.clone();
                if let ModelSpec::Spheres {
                    seed_velocity_std: v,
                    ..
                } = &mut base
                {
                    *v = Some(
                        seed_velocity_std
                            .unwrap_or(VELOCITY_FRACTION * side_speed(&file, law, protocol)),
                    );
                }
                for c in candidates {
                    let mut extended = base.clone();
                    let ModelSpec::Spheres { law: l, .. } = &mut extended else {
                        unreachable!("a spheres model")
                    };
                    match c.name.as_str() {
                        "rolling_resistance" => {
                            l.effects.rolling_cdt = Some(RollingCdtSpec { mu_r: 0.0 })
                        }
                        "cohesion" => {
                            l.effects.cohesion_sjkr = Some(CohesionSjkrSpec {
                                energy_density: 0.0,
                            })
                        }
                        "hertz" => {
                            l.normal = SphereNormal::Hertz;
                            let r = mean_radius(&file);
                            hertz = Some(HertzRule {
                                force: (2.0 * r).powi(2) * reference_stress(protocol)?,
                                r_eff: r / 2.0,
                                law: *law,
                            });
                        }
                        other => {
                            return Err(format!(
                                "discover.candidates: `{other}` has no plain-sphere model"
                            ));
                        }
                    }
                    effects.insert(c.name.clone(), extended);
                }
                base
            }
            _ => return Err("model.kind: expected analytic, dem_oedometer or spheres".into()),
        };
        Ok(Self {
            base,
            effects,
            fixed: fixed.clone(),
            hertz,
        })
    }

    /// The job model of a variant (`None` for a candidate not planned).
    pub fn model(&self, effect: Option<&str>) -> Option<&ModelSpec> {
        match effect {
            None => Some(&self.base),
            Some(e) => self.effects.get(e),
        }
    }

    /// The variant's job at `point`: its model and parameters (fixed, then the point's;
    /// for `hertz` k_n, k_t and γ_n mapped by the rule of the module).
    pub fn job(
        &self,
        variant: Variant<'_>,
        point: Point<'_>,
    ) -> Option<(&ModelSpec, BTreeMap<String, f64>)> {
        let model = self.model(variant.effect)?;
        let mut p = self.fixed.clone();
        p.extend(
            point
                .names
                .iter()
                .cloned()
                .zip(point.values.iter().copied()),
        );
        if let (Some("hertz"), Some(rule)) = (variant.effect, self.hertz) {
            let value = |p: &BTreeMap<String, f64>, name: &str, law: f64| {
                p.get(name).copied().unwrap_or(law)
            };
            let factor = hertz_factor(value(&p, "kn", rule.law.kn), rule.force, rule.r_eff);
            for (name, law) in [
                ("kn", rule.law.kn),
                ("kt", rule.law.kt),
                ("gamma_n", rule.law.gamma_n),
            ] {
                let v = value(&p, name, law) * factor;
                p.insert(name.into(), v);
            }
        }
        Some((model, p))
    }
}

/// The Hertz coefficients over the linear ones: equal force at δ* = f*/k_n,
/// 1/sqrt(δ* R_eff).
pub fn hertz_factor(kn: f64, force: f64, r_eff: f64) -> f64 {
    1.0 / (force / kn * r_eff).sqrt()
}

/// Every name of `field` must be a parameter of `preset`'s engine model.
fn preset_names(preset: &str, field: &str, names: &[String]) -> Result<(), String> {
    let mut model = lookup(preset)
        .map_err(|e| format!("model.preset: {e}"))?
        .model;
    for name in names {
        let value = model.k1();
        model
            .set(name, value)
            .map_err(|e| format!("{field}: `{name}` on preset {preset:?}: {e}"))?;
    }
    Ok(())
}

/// Every name of `field` must be a calibration name of the law.
fn law_names(law: &SphereLaw, field: &str, names: &[String]) -> Result<(), String> {
    let mut engine: SphereModel = same_shape(law).map_err(|e| format!("model.law: {e}"))?;
    for name in names {
        engine
            .set(name, 1.0)
            .map_err(|e| format!("{field}: `{name}` on the spheres law: {e}"))?;
    }
    Ok(())
}

fn mean_radius(file: &DataFile) -> f64 {
    file.atoms.iter().map(|a| a.radius).sum::<f64>() / file.atoms.len().max(1) as f64
}

/// The largest stress a stage loads to: the reference stress of the `hertz` rule.
fn reference_stress(protocol: &SphereProtocol) -> Result<f64, String> {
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
        .ok_or_else(|| "model.protocol: no stage loads to a positive stress (stress_at_least); expected one for the `hertz` candidate's reference force".into())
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

    /// The gas compressed on all axes to 1 GPa at most.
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

    fn variants(data: &str, candidates: &[&str]) -> Result<Variants, String> {
        let names: Vec<String> = candidates.iter().map(|c| (*c).into()).collect();
        let chosen = match names.is_empty() {
            true => Vec::new(),
            false => select(&catalogue(), PLAIN_SPHERE, Some(&names)).unwrap(),
        };
        Variants::new(&spec(data), &BTreeMap::new(), &["mu".into()], &chosen, "")
    }

    #[test]
    fn the_seed_velocity_std_is_a_tenth_of_the_fastest_side_and_each_effect_its_law() {
        let v = variants(GAS, &["rolling_resistance", "cohesion", "hertz"]).unwrap();
        let std = |m: &ModelSpec| match m {
            ModelSpec::Spheres {
                seed_velocity_std, ..
            } => seed_velocity_std.unwrap(),
            _ => panic!("spheres"),
        };
        // 0.1 of the fastest side: 3e-5 × 1.879e-4 m / 7.4e-9 s = 0.762 m/s.
        assert!((std(&v.base) - 0.0762).abs() < 1e-4, "{}", std(&v.base));
        let law = |e: &str| match v.model(Some(e)).unwrap() {
            ModelSpec::Spheres { law, .. } => *law,
            _ => panic!("spheres"),
        };
        assert_eq!(
            law("rolling_resistance").effects.rolling_cdt.unwrap().mu_r,
            0.0
        );
        assert_eq!(
            law("cohesion")
                .effects
                .cohesion_sjkr
                .unwrap()
                .energy_density,
            0.0
        );
        assert_eq!(law("hertz").normal, SphereNormal::Hertz);
        assert!(v.model(Some("bond_stress")).is_none());
    }

    #[test]
    fn a_sample_with_velocities_an_unknown_name_or_a_hertz_base_is_refused_naming_the_field() {
        let moving = format!("{GAS}\nVelocities\n\n1 0.1 0 0 0 0 0\n");
        let err = variants(&moving, &[]).unwrap_err();
        assert!(
            err.starts_with("model.data: has a Velocities section"),
            "{err}"
        );
        let chosen = select(&catalogue(), PLAIN_SPHERE, None).unwrap();
        let err =
            Variants::new(&spec(GAS), &BTreeMap::new(), &["mu_r".into()], &chosen, "").unwrap_err();
        assert!(err.starts_with("parameters: `mu_r`"), "{err}");
        let mut hertz = spec(GAS);
        if let ModelSpec::Spheres { law, .. } = &mut hertz {
            law.normal = SphereNormal::Hertz;
        }
        let err = Variants::new(&hertz, &BTreeMap::new(), &[], &chosen, "").unwrap_err();
        assert!(err.starts_with("model.law.normal"), "{err}");
    }

    #[test]
    fn the_hertz_variant_gets_kn_kt_and_gamma_scaled_by_one_factor_the_others_the_point() {
        let v = variants(GAS, &["hertz", "cohesion"]).unwrap();
        let names = ["kn".to_string(), "mu".to_string()];
        let point = Point {
            names: &names,
            values: &[2000.0, 0.2],
        };
        let at = |effect| {
            v.job(
                Variant {
                    kind: PLAIN_SPHERE,
                    effect,
                },
                point,
            )
            .unwrap()
            .1
        };
        let linear = at(Some("cohesion"));
        assert_eq!(linear.len(), 2);
        assert_eq!((linear["kn"], linear["mu"]), (2000.0, 0.2));
        let hertz = at(Some("hertz"));
        let rule = v.hertz.unwrap();
        let f = hertz_factor(2000.0, rule.force, rule.r_eff);
        assert_eq!(hertz["kn"], 2000.0 * f);
        assert_eq!(hertz["kt"], 500.0 * f);
        assert_eq!(hertz["gamma_n"], 3.7e6 * f);
        assert_eq!(hertz["mu"], 0.2);
        // f* = (2 R̄)² σ*, σ* the protocol's largest threshold (1e9 Pa here).
        assert!((rule.force / (4.0 * (2.0 * rule.r_eff).powi(2) * 1e9) - 1.0).abs() < 1e-12);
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

    #[test]
    fn an_analytic_candidate_is_the_test_bed_with_its_effect_and_a_dem_one_another_preset() {
        let model = ModelSpec::Analytic {
            effect: None,
            delay_ms: 0,
        };
        let chosen = select(&catalogue(), ANALYTIC, Some(&["hardening".into()])).unwrap();
        let v = Variants::new(&model, &BTreeMap::new(), &[], &chosen, "").unwrap();
        assert_eq!(
            v.model(Some("hardening")),
            Some(&ModelSpec::Analytic {
                effect: Some("hardening".into()),
                delay_ms: 0
            })
        );
        let dem: ModelSpec = serde_json::from_value(serde_json::json!({
            "kind": "dem_oedometer", "preset": "single-porosity", "clusters": 20,
            "particles_per_cluster": 1
        }))
        .unwrap();
        let chosen = select(&catalogue(), "single_porosity", None).unwrap();
        let v = Variants::new(
            &dem,
            &BTreeMap::new(),
            &["mu".into()],
            &chosen,
            "febex-water-nc",
        )
        .unwrap();
        match v.model(Some("micro_porosity")).unwrap() {
            ModelSpec::DemOedometer { preset, .. } => assert_eq!(preset, "febex-water-nc"),
            _ => panic!("dem"),
        }
        let err = Variants::new(
            &dem,
            &BTreeMap::new(),
            &["mu".into()],
            &chosen,
            "single-porosity",
        )
        .unwrap_err();
        assert!(err.starts_with("discover.micro_porosity_preset"), "{err}");
    }
}
