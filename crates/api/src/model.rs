//! Model kinds and the curves they produce.

use crate::limits::{
    MAX_CURVE_POINTS, MAX_CURVE_SERIES, MAX_LIST_ITEMS, bounded_series, bounded_vec,
};
use crate::spheres::{SphereLaw, SphereProtocol};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use utoipa::ToSchema;

/// Which simulator a campaign's jobs run, tagged by `kind`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ModelSpec {
    /// The analytic stand-in model of `shared/data/synthetic`
    /// (`smectite_calib::synthetic`): x = stress in Pa, y = void ratio.
    /// Parameters `k1`, `rk_c`, `rk_t`, `mu`, `D_s`.
    Synthetic {},
    /// An external executable. In `args`, `{name}` is replaced by the value
    /// of parameter `name`, `{seed}` by the job seed and `{out}` by the path
    /// of a CSV file (with a header) that the command must write.
    Command {
        /// The executable (a path, or a name looked up in `PATH`).
        #[schema(min_length = 1, max_length = 4096, pattern = "[^ \t\r\n]")]
        program: String,
        /// Argument templates (each at most 4096 characters).
        #[serde(default, deserialize_with = "bounded_vec::<_, _, MAX_LIST_ITEMS>")]
        #[schema(max_items = 64)]
        args: Vec<String>,
        /// Wall-clock limit of one run, seconds.
        #[serde(default = "default_timeout_s")]
        #[schema(minimum = 1, maximum = 604800)]
        timeout_s: u64,
        /// The CSV column read as the curve's x.
        #[schema(min_length = 1, max_length = 64)]
        x_column: String,
        /// The CSV column read as the curve's y.
        #[schema(min_length = 1, max_length = 64)]
        y_column: String,
    },
    /// The oedometric DEM protocol of `smectite_dem::protocol` on the
    /// sample of a thesis preset: by default x = σ_zz of the uniaxial stage
    /// in Pa, y = void ratio (see [`Observable`] for other paths, such as a
    /// strain–time path through a fluid change), series `e_macro` and
    /// `e_micro` (and `k1` when anchored). Parameters use the calibration names of
    /// `smectite_dem::sample::parameters` (`k1`, `rk_c`, `rk_t`, `mu`, `D_s`,
    /// `delta0`, ...) and override the preset's values.
    DemOedometer {
        /// `febex-water`, `febex-nacl`, `febex-water-nc`, `febex-nacl-nc`,
        /// `single-porosity`, or a chemical-loading preset of thesis ch. 5
        /// such as `DW_NC_Sa_Mo_1600`.
        #[schema(min_length = 1, max_length = 64)]
        preset: String,
        /// Aggregates in the sample (clusters, or spheres for single porosity);
        /// clusters × particles per cluster at most 200 000.
        #[schema(minimum = 1, maximum = 200000)]
        clusters: usize,
        /// Particles per cluster (at least 2; ignored for single porosity).
        #[schema(minimum = 1, maximum = 200000)]
        particles_per_cluster: usize,
        /// Distinct generated clusters the sample copies (at least 1).
        #[serde(default = "default_templates")]
        #[schema(minimum = 1, maximum = 1000)]
        templates: usize,
        /// Factor on every strain per step of the preset (1 = thesis rate).
        #[serde(default = "default_strain_rate_scale")]
        #[schema(exclusive_minimum = 0, maximum = 1000)]
        strain_rate_scale: f64,
        /// Wall-clock limit of one run, seconds: a run still going after it
        /// fails (as a simulation error).
        #[serde(default = "default_dem_timeout_s")]
        #[schema(minimum = 1, maximum = 604800)]
        timeout_s: u64,
        /// How k1 enters the run (thesis §4.3 stiffness scaling).
        #[serde(default)]
        stiffness: StiffnessScaling,
        /// Which path of the run is the curve [default: the uniaxial stage's σ_zz → e].
        #[serde(default, skip_serializing_if = "Observable::is_default")]
        observable: Observable,
    },
    /// Plain spheres as LAMMPS and LIGGGHTS decks run them
    /// (`smectite_dem::spheres`): the start state of `data`, the contact
    /// law `law`, the stages of `protocol`; the curve is `observable` (its
    /// `stages` name the protocol's), with the series `coordination`.
    /// Parameters are the law's calibration names (`kn`, `kt`, `gamma_n`,
    /// `mu`, `dt`, and `mu_r`, `cohesion_energy_density` of the effects the
    /// law lists) and replace its values.
    Spheres {
        /// The start state, carried with the campaign so that any worker can
        /// run it: the text of a LAMMPS data file of atom style `sphere`
        /// (`id type diameter density x y z` lines; the radii, densities and
        /// periodic box come from it), at most 524 288 characters. A
        /// campaign file may name it as `data_file` instead.
        #[schema(min_length = 1, max_length = 524288)]
        data: String,
        /// The contact law and time step.
        law: SphereLaw,
        /// The loading path.
        protocol: SphereProtocol,
        /// Which path of the run is the curve.
        observable: Observable,
        /// Wall-clock limit of one run, seconds.
        #[serde(default = "default_dem_timeout_s")]
        #[schema(minimum = 1, maximum = 604800)]
        timeout_s: u64,
        /// The std (m/s) of Gaussian velocity components every sphere starts
        /// with, drawn from the job's seed (no spin): a data file is one
        /// sample, and this makes each seed another thermal history of it.
        /// The data file must then carry no velocities. Left out, the data's.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[schema(exclusive_minimum = 0)]
        seed_velocity_std: Option<f64>,
    },
    /// The analytic test-bed of the discovery criterion
    /// (`smectite_discover::testbed`): e(σ) = 1.2 − λ ln(1 + σ/p_c) at 12
    /// stresses from 10 kPa to 3 MPa (x in Pa), each seed another sample of
    /// it. Parameters `lambda`, `p_c` (kPa) and the effect's (`h`, `m`, `b`,
    /// `c`, `a`). Runs in microseconds: discovery's tests run it on workers.
    Analytic {
        /// The effect switched on (`hardening`, `second_porosity`,
        /// `bond_stress`, `creep`, `bump`), or none.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[schema(min_length = 1, max_length = 64)]
        effect: Option<String>,
        /// Wall time added to each run, milliseconds (stands in for a costly
        /// simulator).
        #[serde(default, skip_serializing_if = "is_zero")]
        #[schema(minimum = 0, maximum = 60000)]
        delay_ms: u64,
    },
}

fn is_zero(v: &u64) -> bool {
    *v == 0
}

/// The path of a DEM run that a campaign compares with its target: the
/// records of the named stages, in run order, as `x → y`. The default is the
/// oedometric compression curve, σ_zz (Pa) → e of the `uniaxial` stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Observable {
    /// Stage names whose records form the curve (a stage name the preset
    /// repeats, such as the two `chemical` stages of a cycle, takes all of them).
    #[serde(
        default = "default_stages",
        deserialize_with = "bounded_vec::<_, _, MAX_LIST_ITEMS>"
    )]
    #[schema(min_items = 1, max_items = 64)]
    pub stages: Vec<String>,
    /// The abscissa.
    #[serde(default)]
    pub x: ObservableX,
    /// The ordinate.
    #[serde(default)]
    pub y: ObservableY,
}

/// Abscissa of an [`Observable`]. The filter interpolates in ln x, so the
/// target's x must be positive and increasing along the chosen stages.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum ObservableX {
    /// Vertical stress σ_zz [Pa] (scaled with k1 under stiffness scaling).
    #[default]
    SigmaZzPa,
    /// Simulated time since the first record of the chosen stages [s]
    /// (under stiffness scaling, at the job's k1: the time step goes as
    /// sqrt(m/k) while the steps stay the same).
    TimeS,
    /// Steps since the first record of the chosen stages.
    Step,
    /// The intra-cluster penetration depth max δ0 (the pore fluid; not of
    /// plain spheres).
    Delta0,
    /// Compressive axial strain since the first record of the chosen
    /// stages, (e_0 − e)/(1 + e_0): the z strain when x and y are fixed
    /// through them, which the chosen stages must then do. It falls during
    /// an unloading: a load–unload–reload curve takes `step` as x.
    AxialStrain,
}

/// Ordinate of an [`Observable`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum ObservableY {
    /// Total void ratio e.
    #[default]
    E,
    /// Volumetric strain since the first record of the chosen stages,
    /// (e_0 − e)/(1 + e_0), compression positive: the axial strain of a
    /// laterally confined (oedometric) lab sample.
    VolumetricStrain,
    /// Vertical stress σ_zz [Pa] (scaled with k1 under stiffness scaling).
    SigmaZzPa,
}

fn default_stages() -> Vec<String> {
    vec!["uniaxial".to_string()]
}

impl Default for Observable {
    fn default() -> Self {
        Self {
            stages: default_stages(),
            x: ObservableX::default(),
            y: ObservableY::default(),
        }
    }
}

impl Observable {
    /// Whether this is the default (left out when serialised).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// Checks the stage names against the stages of the preset's protocol;
    /// the message names the field (`model.observable.stages[i]`).
    pub fn validate(&self, protocol_stages: &[&str]) -> Result<(), String> {
        if self.stages.is_empty() {
            return Err("model.observable.stages: expected at least one stage name".into());
        }
        for (i, name) in self.stages.iter().enumerate() {
            if !protocol_stages.contains(&name.as_str()) {
                return Err(format!(
                    "model.observable.stages[{i}]: {name:?} is not a stage of the preset's protocol; expected one of {protocol_stages:?}"
                ));
            }
            if self.stages[..i].contains(name) {
                return Err(format!(
                    "model.observable.stages[{i}]: {name:?} is listed twice"
                ));
            }
        }
        Ok(())
    }
}

/// How the loading stiffness k1 enters a DEM run. With linear contacts in
/// the quasi-static limit, scaling every stiffness by c scales the stress
/// axis by c (thesis §4.3), so k1 need not be simulated.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(tag = "mode", rename_all = "snake_case", deny_unknown_fields)]
pub enum StiffnessScaling {
    /// Simulate at the job's `k1`.
    #[default]
    Simulated,
    /// Simulate at `reference_k1` and multiply the stresses by k1/reference_k1.
    Rescaled {
        /// The stiffness actually simulated [N/m].
        reference_k1: f64,
    },
    /// Simulate at `reference_k1` and choose k1 so that the uniaxial curve
    /// passes through (`stress_pa`, `void_ratio`); the job's `k1`, if any, is
    /// ignored and the chosen one is reported as the constant series `k1`.
    Anchored {
        /// The stiffness actually simulated [N/m].
        reference_k1: f64,
        /// Void ratio of the anchor point.
        void_ratio: f64,
        /// Stress of the anchor point [Pa].
        stress_pa: f64,
    },
}

fn default_templates() -> usize {
    5
}

fn default_strain_rate_scale() -> f64 {
    1.0
}

fn default_timeout_s() -> u64 {
    600
}

fn default_dem_timeout_s() -> u64 {
    86_400
}

/// A simulated curve posted by a worker: `y(x)` plus optional extra columns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Curve {
    /// Abscissae (for the oedometer: vertical stress, Pa).
    #[serde(deserialize_with = "bounded_vec::<_, _, MAX_CURVE_POINTS>")]
    #[schema(min_items = 1, max_items = 100000)]
    pub x: Vec<f64>,
    /// Ordinates (for the oedometer: void ratio).
    #[serde(deserialize_with = "bounded_vec::<_, _, MAX_CURVE_POINTS>")]
    #[schema(min_items = 1, max_items = 100000)]
    pub y: Vec<f64>,
    /// Extra columns, each as long as `x` (e.g. `e_macro`, `e_micro`).
    #[serde(
        default,
        skip_serializing_if = "BTreeMap::is_empty",
        deserialize_with = "bounded_series::<_, MAX_CURVE_SERIES, MAX_CURVE_POINTS>"
    )]
    #[schema(schema_with = crate::limits::series_schema)]
    pub series: BTreeMap<String, Vec<f64>>,
}

/// Run diagnostics posted with a result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Diagnostics {
    /// Wall time of the run, seconds.
    #[schema(minimum = 0)]
    pub wall_time_s: f64,
    /// DEM throughput, when the model is a DEM run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub particle_steps_per_second: Option<f64>,
    /// Warnings such as a quasi-static criterion that was not met (each at
    /// most 4096 characters).
    #[serde(default, deserialize_with = "bounded_vec::<_, _, MAX_LIST_ITEMS>")]
    #[schema(max_items = 64)]
    pub warnings: Vec<String>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_observable_is_left_out_so_existing_campaigns_read_and_write_unchanged() {
        let old = r#"{"kind":"dem_oedometer","preset":"febex-water","clusters":8,"particles_per_cluster":10}"#;
        let spec: ModelSpec = serde_json::from_str(old).unwrap();
        let ModelSpec::DemOedometer { observable, .. } = &spec else {
            panic!("not a DEM model")
        };
        assert_eq!(observable, &Observable::default());
        assert_eq!(observable.stages, vec!["uniaxial".to_string()]);
        assert!(!serde_json::to_string(&spec).unwrap().contains("observable"));
    }

    #[test]
    fn an_observable_parses_and_is_checked_against_the_protocol_stages() {
        let o: Observable = serde_json::from_str(
            r#"{"stages":["chemical","reloading"],"x":"time_s","y":"volumetric_strain"}"#,
        )
        .unwrap();
        assert_eq!(
            (o.x, o.y),
            (ObservableX::TimeS, ObservableY::VolumetricStrain)
        );
        let stages = ["deposition", "uniaxial", "chemical", "reloading"];
        assert_eq!(o.validate(&stages), Ok(()));
        let err = o.validate(&["uniaxial"]).unwrap_err();
        assert!(
            err.contains("model.observable.stages[0]") && err.contains("chemical"),
            "{err}"
        );
        let twice = Observable {
            stages: vec!["chemical".into(), "chemical".into()],
            ..o.clone()
        };
        assert!(twice.validate(&stages).unwrap_err().contains("stages[1]"));
        let none = Observable {
            stages: vec![],
            ..o
        };
        assert!(
            none.validate(&stages)
                .unwrap_err()
                .contains("model.observable.stages")
        );
        let bad = serde_json::from_str::<Observable>(r#"{"x":"pressure"}"#).unwrap_err();
        assert!(bad.to_string().contains("pressure"), "{bad}");
    }
}
