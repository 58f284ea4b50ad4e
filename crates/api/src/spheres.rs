//! The parts of the `spheres` model kind: the plain-sphere contact law and a
//! protocol of strain-controlled stages ended by stress thresholds, as
//! LAMMPS and LIGGGHTS decks run them. Each type has the serde shape of its
//! engine counterpart (`smectite_dem::spheres::SphereModel`, the subset of
//! `smectite_dem::protocol::Protocol` such decks use), so the `[model]` and
//! `[protocol]` tables of a `smectite simulate` sphere file read as a
//! campaign's `model.law` and `model.protocol`, and [`same_shape`] turns one
//! into the other.

use crate::limits::{MAX_LIST_ITEMS, bounded_vec};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// The normal force of a [`SphereLaw`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum SphereNormal {
    /// f = k_n δ − m_eff γ_n v_n (LAMMPS `gran/hooke/history`, LIGGGHTS
    /// `hooke/stiffness` with `absolute_damping off`).
    #[default]
    Hooke,
    /// f = sqrt(δ R_eff)(k_n δ − m_eff γ_n v_n), tangential stiffness
    /// k_t sqrt(δ R_eff) (LAMMPS `gran/hertz/history`; k_n, k_t in N/m²).
    Hertz,
}

/// LIGGGHTS `rolling_friction cdt`: |M| = μ_r |F_n| R_eff against the relative rolling.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RollingCdtSpec {
    /// Rolling friction coefficient μ_r (calibration name `mu_r`); 0 is no torque.
    #[schema(minimum = 0)]
    pub mu_r: f64,
}

/// LIGGGHTS `cohesion sjkr`: an attraction k_coh A while the spheres overlap.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CohesionSjkrSpec {
    /// Cohesion energy density k_coh [J/m³] (calibration name
    /// `cohesion_energy_density`); 0 is no cohesion.
    #[schema(minimum = 0)]
    pub energy_density: f64,
}

/// The optional effects of a [`SphereLaw`]; an absent one is off.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SphereEffects {
    /// Constant directional rolling torque.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rolling_cdt: Option<RollingCdtSpec>,
    /// Area cohesion.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cohesion_sjkr: Option<CohesionSjkrSpec>,
}

/// The contact law and time step of plain spheres. Each number is the
/// value of its calibration name (`kn`, `kt`, `gamma_n`, `mu`, `dt`, and the
/// effects' `mu_r` and `cohesion_energy_density`); a free or fixed parameter
/// of that name replaces it in each job.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SphereLaw {
    /// The normal force.
    #[serde(default)]
    pub normal: SphereNormal,
    /// Normal stiffness k_n [N/m for Hooke, N/m² for Hertz].
    #[schema(exclusive_minimum = 0)]
    pub kn: f64,
    /// Tangential stiffness k_t [the units of k_n].
    #[schema(exclusive_minimum = 0)]
    pub kt: f64,
    /// Normal damping per effective mass γ_n [1/s] (LAMMPS γ_n).
    #[schema(minimum = 0)]
    pub gamma_n: f64,
    /// Sliding friction coefficient μ (0: frictionless).
    #[schema(minimum = 0)]
    pub mu: f64,
    /// Time step [s].
    #[schema(exclusive_minimum = 0)]
    pub dt: f64,
    /// Verlet skin [m] [default: 0.2 of the mean radius].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(exclusive_minimum = 0)]
    pub skin: Option<f64>,
    /// The effects.
    #[serde(default)]
    pub effects: SphereEffects,
}

/// How one box axis moves during a [`SphereStage`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum SphereAxis {
    /// The side length stays as it is.
    Fixed,
    /// Relative length change per step, (L^{n+1} − L^n)/L^n, below 0.01 in
    /// magnitude; negative compresses.
    StrainPerStep(f64),
    /// Length change per step relative to the side at the stage's start
    /// (LAMMPS `fix deform ... erate` times dt), below 0.01 in magnitude.
    EngineeringStrainPerStep(f64),
}

/// A stress of the sample, compressive positive.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum StressComponent {
    /// tr σ / 3.
    Mean,
    /// σ_xx.
    Xx,
    /// σ_yy.
    Yy,
    /// σ_zz.
    Zz,
}

/// A condition that ends a [`SphereStage`], tested every `sample_every` steps.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum SphereStop {
    /// The stress has risen to `pa` or above (loading).
    StressAtLeast {
        /// Which stress.
        measure: StressComponent,
        /// Threshold [Pa].
        pa: f64,
    },
    /// The stress has fallen to `pa` or below (unloading).
    StressAtMost {
        /// Which stress.
        measure: StressComponent,
        /// Threshold [Pa].
        pa: f64,
    },
    /// This many steps of the stage have run (at least 1).
    Steps(u64),
}

/// One stage: the three axes' drives until a condition holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SphereStage {
    /// Name of the stage, as the observable's `stages` list it.
    #[schema(min_length = 1, max_length = 64, pattern = "[^ \t\r\n]")]
    pub name: String,
    /// Drives of the x, y and z axes.
    #[schema(min_items = 3, max_items = 3)]
    pub axes: [SphereAxis; 3],
    /// The stage ends as soon as any of these holds.
    #[serde(deserialize_with = "bounded_vec::<_, _, MAX_LIST_ITEMS>")]
    #[schema(min_items = 1, max_items = 64)]
    pub until: Vec<SphereStop>,
    /// The run fails if no condition held after this many steps.
    #[schema(minimum = 1, maximum = 1000000000)]
    pub max_steps: u64,
    /// Whether kinetic/elastic energy and inertia-number warnings apply
    /// (turn off for a gas being compacted).
    #[serde(default = "yes")]
    pub quasi_static: bool,
}

fn yes() -> bool {
    true
}

/// The stages of a plain-sphere run, in order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SphereProtocol {
    /// Steps between two curve records and stop-condition tests.
    #[schema(minimum = 1, maximum = 1000000)]
    pub sample_every: u64,
    /// The stages.
    #[serde(deserialize_with = "bounded_vec::<_, _, MAX_LIST_ITEMS>")]
    #[schema(min_items = 1, max_items = 64)]
    pub stages: Vec<SphereStage>,
}

/// Reads `value` as the type of the same serde shape (a part of this module
/// as its engine counterpart); the error says what did not fit.
pub fn same_shape<T: DeserializeOwned>(value: &impl Serialize) -> Result<T, String> {
    serde_json::to_value(value)
        .and_then(serde_json::from_value)
        .map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stage_reads_as_a_sphere_file_writes_it_with_the_engines_defaults() {
        let stage: SphereStage = serde_json::from_str(
            r#"{"name": "unload", "axes": ["fixed", "fixed", {"strain_per_step": 1e-5}],
                "until": [{"stress_at_most": {"measure": "zz", "pa": 1e6}}, {"steps": 500}],
                "max_steps": 1000}"#,
        )
        .unwrap();
        assert_eq!(stage.axes[2], SphereAxis::StrainPerStep(1e-5));
        assert_eq!(
            stage.until,
            vec![
                SphereStop::StressAtMost {
                    measure: StressComponent::Zz,
                    pa: 1e6
                },
                SphereStop::Steps(500)
            ]
        );
        assert!(
            stage.quasi_static,
            "on unless turned off, as in a protocol file"
        );
        let again: SphereStage = same_shape(&stage).unwrap();
        assert_eq!(again, stage);
    }

    #[test]
    fn an_unknown_effect_or_drive_is_refused_naming_the_known_ones() {
        let err = serde_json::from_str::<SphereEffects>(r#"{"rolling_spring": {"mu_r": 0.1}}"#)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("rolling_spring") && err.contains("rolling_cdt"),
            "{err}"
        );
        let err = serde_json::from_str::<SphereAxis>(r#"{"stress_servo": 1.0}"#)
            .unwrap_err()
            .to_string();
        assert!(err.contains("strain_per_step"), "{err}");
        let law = serde_json::from_str::<SphereLaw>(
            r#"{"kn": 1, "kt": 1, "gamma_n": 0, "mu": 0, "dt": 1e-9, "normal": "hertz"}"#,
        )
        .unwrap();
        assert_eq!((law.normal, law.skin), (SphereNormal::Hertz, None));
    }
}
