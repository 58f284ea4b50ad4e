//! The chemical-loading tests of thesis ch. 5 as presets, named by its
//! grammar `{DW|NaCl}_{NC|OC}_{Sa|Des}_{Mo|Cy}_{stress in kPa}`, e.g.
//! `DW_NC_Sa_Mo_1600`.
//!
//! Each runs the normally consolidated preparation of its starting fluid
//! (deposition, isotropic compression to the relaxed void ratio: the
//! thesis's compaction and relaxation unload our samples completely, see
//! [`normally_consolidated_protocol_along`]), uniaxial compression (`uniaxial`) to
//! the named stress, for OC an unloading (`unloading`) from twice that
//! stress, the fluid change while the stress is held (`chemical`: one stage
//! for Mo; two stages both named `chemical`, there and back, for Cy) and a
//! uniaxial reloading (`reloading`) to three times the held stress.
//!
//! The named stresses are the thesis's, in its stiffness-rescaled kPa: the
//! simulated stresses were scaled so that σ_zz at e0 = 0.96 (DW; 0.72 for
//! NaCl) on the uniaxial path is σ_ref = 500 kPa (§4.3). The presets keep
//! that map: the first `uniaxial` stage ends at e0, and the second stops at
//! σ_zz = (named / 500 kPa) times the σ_zz it starts from, so the target is
//! met at any stiffness (stresses ∝ k). On a sample too soft to get there
//! within [`LOADING_MAX_STEPS`] the run fails naming the stage, the σ_zz
//! reached and the target in Pa.

use super::curve::{CHEMICAL_STAGE, UNIAXIAL_STAGE};
use super::presets::{
    Preset, THESIS_STRAIN_PER_STEP, VoidRatioPath, normally_consolidated_protocol_along, stage,
    uniaxial,
};
use super::spec::{
    AxisDrive, ChemicalRamp, Protocol, Stage, StopCondition, StressMeasure, THESIS_DELTA0_RATE,
};
use crate::sample::SampleSpec;
use crate::sample::parameters::{DualPorosityParameters, ModelParameters};
use std::fmt;
use std::str::FromStr;

/// The grammar of the chemical-loading preset names.
pub const CHEMICAL_NAME_GRAMMAR: &str = "{DW|NaCl}_{NC|OC}_{Sa|Des}_{Mo|Cy}_{stress in kPa} (Sa starts from DW, Des from NaCl), e.g. DW_NC_Sa_Mo_1600";

/// The thesis's reference stress σ_ref of the stiffness rescaling (§4.3) [kPa].
pub const REFERENCE_STRESS_KPA: f64 = 500.0;

/// Overconsolidation ratio of the OC presets: the thesis does not state how
/// far its OC samples were unloaded. Its NaCl OC test shares λ, κ and N with
/// NaCl_NC_Des_Cy_1800, as if unloaded from 1800 to 1100 kPa (ratio 1.6);
/// 2, a round ratio past that, is our assumption.
pub const OVERCONSOLIDATION_RATIO: f64 = 2.0;

/// The reloading after the fluid change ends at this multiple of the held
/// stress: past the thesis's largest σC'/σ0' (1.79, table 5.3), so the
/// reloading rejoins the virgin line and follows it.
pub const RELOADING_FACTOR: f64 = 3.0;

/// Step limit of the uniaxial loading and unloading stages at the thesis's
/// strain rate (1e-6): the box height may change by a factor e^{±1/2}
/// (e from 1.02 to 0.23 under compression) before the run gives up.
pub const LOADING_MAX_STEPS: u64 = 500_000;

/// K/U below which the sample counts as settled after a fluid change: the
/// quasi-static limit of thesis §3.2.2.
pub const SETTLED_KINETIC_OVER_ELASTIC: f64 = 1e-5;

/// Steps at the target δ0 after which a fluid change ends even if K/U stays
/// above [`SETTLED_KINETIC_OVER_ELASTIC`], as in small samples whose K/U
/// never gets there: a seventh of the thesis's ramp (ln(0.251/0.123)/1e-6
/// ≈ 713 000 steps).
pub const SETTLING_STEPS: u64 = 100_000;

/// Records averaged for the stress a fluid change holds (5 records, 5000
/// steps at the thesis's rate: σ_zz rises by about 1 % meanwhile on the
/// virgin line, while one record of a small sample can be 50 % off).
pub const HELD_STRESS_RECORDS: usize = 5;

/// Strain per step of the held-stress servo at a relative stress error of
/// one: 20 times the loading rate. When the loading stops, the dynamic part
/// of its stress (10–20 % on small samples) goes, and the servo must
/// compress the box to restore it; it closes a relative error e at about
/// g·M·e per step, M = d ln σ/dε ≈ (1 + e) ln 10/κ ≈ 80 near the held
/// state (κ ≈ 0.05). At the loading rate (g = 1e-6) that takes ~1e4 steps
/// and the held σ_zz stayed 8.5 % low on average over the stage (20
/// clusters of 20, `DW_NC_Sa_Mo_1600`, every rate ×10); at 20 times it, 0.8 %
/// (each tenth of the stage within 2.3 %), with the closure time (~600
/// steps at the thesis's rate) still several times the sample's wave
/// crossing time, and the same max K/U over the stage.
pub const HOLD_STRESS_STRAIN_PER_STEP: f64 = 2e-5;

/// The pore fluid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fluid {
    /// Distilled water, δ0 = 0.123.
    DistilledWater,
    /// 5.5 M NaCl, δ0 = 0.251.
    Nacl,
}

impl Fluid {
    /// The calibrated model of a sample prepared with this fluid (table 4.5).
    pub fn parameters(self) -> DualPorosityParameters {
        match self {
            Fluid::DistilledWater => DualPorosityParameters::thesis_water(),
            Fluid::Nacl => DualPorosityParameters::thesis_nacl(),
        }
    }

    /// The intra-cluster penetration depth max δ0 of this fluid.
    pub fn delta0(self) -> f64 {
        self.parameters().penetration_depth_max
    }

    /// The other fluid.
    pub fn other(self) -> Fluid {
        match self {
            Fluid::DistilledWater => Fluid::Nacl,
            Fluid::Nacl => Fluid::DistilledWater,
        }
    }

    /// The stage void ratios of the §4.3 preparation with this fluid.
    fn path(self) -> VoidRatioPath {
        match self {
            Fluid::DistilledWater => VoidRatioPath::WATER,
            Fluid::Nacl => VoidRatioPath::NACL,
        }
    }
}

/// One chemical-loading test, as its name describes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChemicalTest {
    /// The preparation fluid; the change goes to the other one (Sa from DW, Des from NaCl).
    pub fluid: Fluid,
    /// Over-consolidated (OC) rather than normally consolidated (NC).
    pub overconsolidated: bool,
    /// A cycle there and back (Cy) rather than one change (Mo).
    pub cycle: bool,
    /// Vertical stress at the start of the fluid change, thesis kPa.
    pub stress_kpa: f64,
}

/// A name outside the grammar.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("preset `{name}`: {problem}; expected {CHEMICAL_NAME_GRAMMAR}")]
pub struct ChemicalNameError {
    /// The name.
    pub name: String,
    /// What is wrong with it.
    pub problem: String,
}

impl FromStr for ChemicalTest {
    type Err = ChemicalNameError;

    fn from_str(name: &str) -> Result<Self, ChemicalNameError> {
        let error = |problem: String| ChemicalNameError {
            name: name.into(),
            problem,
        };
        let parts: Vec<&str> = name.split('_').collect();
        let [fluid, consolidation, change, process, stress] = parts[..] else {
            return Err(error(format!(
                "{} underscore-separated fields, expected 5",
                parts.len()
            )));
        };
        let fluid = match fluid {
            "DW" => Fluid::DistilledWater,
            "NaCl" => Fluid::Nacl,
            other => return Err(error(format!("starting fluid `{other}`"))),
        };
        let overconsolidated = match consolidation {
            "NC" => false,
            "OC" => true,
            other => return Err(error(format!("consolidation `{other}`"))),
        };
        match (change, fluid) {
            ("Sa", Fluid::DistilledWater) | ("Des", Fluid::Nacl) => {}
            ("Sa" | "Des", _) => {
                return Err(error(format!(
                    "`{change}` cannot start from the fluid it ends in"
                )));
            }
            (other, _) => return Err(error(format!("fluid change `{other}`"))),
        }
        let cycle = match process {
            "Mo" => false,
            "Cy" => true,
            other => return Err(error(format!("process `{other}`"))),
        };
        let stress_kpa = stress
            .parse::<f64>()
            .ok()
            .filter(|s| s.is_finite() && *s > 0.0)
            .ok_or_else(|| error(format!("stress `{stress}`, expected a positive number")))?;
        Ok(ChemicalTest {
            fluid,
            overconsolidated,
            cycle,
            stress_kpa,
        })
    }
}

impl fmt::Display for ChemicalTest {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (fluid, change) = match self.fluid {
            Fluid::DistilledWater => ("DW", "Sa"),
            Fluid::Nacl => ("NaCl", "Des"),
        };
        let consolidation = if self.overconsolidated { "OC" } else { "NC" };
        let process = if self.cycle { "Cy" } else { "Mo" };
        write!(
            f,
            "{fluid}_{consolidation}_{change}_{process}_{}",
            self.stress_kpa
        )
    }
}

/// A fluid change to `to`, the stress held on every axis (thesis ch. 5: the
/// servo acts in all three directions), ended once settled.
fn chemical_stage(to: Fluid) -> Stage {
    Stage {
        chemical: Some(ChemicalRamp {
            target_delta0: to.delta0(),
            alpha: THESIS_DELTA0_RATE,
        }),
        ..stage(
            CHEMICAL_STAGE,
            [AxisDrive::HoldStress {
                strain_per_step: HOLD_STRESS_STRAIN_PER_STEP,
                records: HELD_STRESS_RECORDS,
            }; 3],
            vec![
                StopCondition::Delta0ReachedAndKineticOverElasticAtMost(
                    SETTLED_KINETIC_OVER_ELASTIC,
                ),
                StopCondition::Delta0ReachedForSteps(SETTLING_STEPS),
            ],
            true,
        )
    }
}

/// A uniaxial stage at the thesis's rate (negative compresses) with the loading step limit.
fn uniaxial_stage(name: &str, rate: f64, until: StopCondition) -> Stage {
    Stage {
        max_steps: LOADING_MAX_STEPS,
        ..stage(name, uniaxial(rate), vec![until], true)
    }
}

fn sigma_zz_factor(factor: f64, at_least: bool) -> StopCondition {
    let measure = StressMeasure::Zz;
    if at_least {
        StopCondition::StressFactorAtLeast { measure, factor }
    } else {
        StopCondition::StressFactorAtMost { measure, factor }
    }
}

impl ChemicalTest {
    /// The loading path (see the module documentation).
    pub fn protocol(&self) -> Protocol {
        let path = self.fluid.path();
        let rate = THESIS_STRAIN_PER_STEP;
        let mut protocol = normally_consolidated_protocol_along(path);
        // Keep the preparation; its uniaxial stage is replaced by the test's.
        protocol.stages.retain(|s| s.name != UNIAXIAL_STAGE);
        let peak_kpa = if self.overconsolidated {
            OVERCONSOLIDATION_RATIO * self.stress_kpa
        } else {
            self.stress_kpa
        };
        protocol.stages.extend([
            uniaxial_stage(
                UNIAXIAL_STAGE,
                -rate,
                StopCondition::VoidRatioAtMost(path.isotropic),
            ),
            uniaxial_stage(
                UNIAXIAL_STAGE,
                -rate,
                sigma_zz_factor(peak_kpa / REFERENCE_STRESS_KPA, true),
            ),
        ]);
        if self.overconsolidated {
            protocol.stages.push(uniaxial_stage(
                "unloading",
                rate,
                sigma_zz_factor(1.0 / OVERCONSOLIDATION_RATIO, false),
            ));
        }
        protocol.stages.push(chemical_stage(self.fluid.other()));
        if self.cycle {
            protocol.stages.push(chemical_stage(self.fluid));
        }
        protocol.stages.push(uniaxial_stage(
            "reloading",
            -rate,
            sigma_zz_factor(RELOADING_FACTOR, true),
        ));
        protocol
    }

    /// The model of the preparation fluid, the loading path and the thesis's sample.
    pub fn preset(&self) -> Preset {
        Preset {
            model: ModelParameters::DualPorosity(self.fluid.parameters()),
            protocol: self.protocol(),
            sample: SampleSpec::thesis_dual_porosity(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_bad_names_are_rejected_with_the_grammar() {
        let test: ChemicalTest = "NaCl_OC_Des_Cy_1100".parse().unwrap();
        assert_eq!(
            test,
            ChemicalTest {
                fluid: Fluid::Nacl,
                overconsolidated: true,
                cycle: true,
                stress_kpa: 1100.0
            }
        );
        assert_eq!(test.to_string(), "NaCl_OC_Des_Cy_1100");
        for bad in [
            "DW_NC_Des_Mo_1600",
            "DW_N_Sa_Cy_1100",
            "DW_NC_Sa_Mo",
            "DW_NC_Sa_Mo_-5",
            "H2O_NC_Sa_Mo_1600",
            "DW_NC_Sa_Twice_1600",
        ] {
            let err = bad.parse::<ChemicalTest>().unwrap_err().to_string();
            assert!(
                err.contains(bad) && err.contains(CHEMICAL_NAME_GRAMMAR),
                "{err}"
            );
        }
    }

    #[test]
    fn a_cycle_changes_the_fluid_there_and_back_after_unloading() {
        let protocol = "DW_OC_Sa_Cy_1100"
            .parse::<ChemicalTest>()
            .unwrap()
            .protocol();
        protocol.validate().unwrap();
        let names: Vec<&str> = protocol.stages.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "deposition",
                "isotropic",
                "uniaxial",
                "uniaxial",
                "unloading",
                "chemical",
                "chemical",
                "reloading"
            ]
        );
        let targets: Vec<f64> = protocol
            .stages
            .iter()
            .filter_map(|s| s.chemical.map(|r| r.target_delta0))
            .collect();
        assert_eq!(targets, [0.251, 0.123]);
        // Loaded to 2 × 1100 kPa = 4.4 σ_ref, unloaded to half of it.
        assert_eq!(protocol.stages[3].until, [sigma_zz_factor(4.4, true)]);
        assert_eq!(protocol.stages[4].until, [sigma_zz_factor(0.5, false)]);
    }
}
