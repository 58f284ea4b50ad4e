//! The thesis's protocols (§4.2, §4.3) and models as named presets.

use super::curve::UNIAXIAL_STAGE;
use super::spec::{AxisDrive, Protocol, Stage, StopCondition, StressMeasure};
use crate::sample::SampleSpec;
use crate::sample::parameters::{
    DualPorosityParameters, ModelParameters, SinglePorosityParameters,
};

/// Strain per step of every quasi-static stage (thesis §3.2.2).
pub const THESIS_STRAIN_PER_STEP: f64 = 1e-6;
/// Strain per step while the gas is driven to jamming: nothing quasi-static
/// happens before the clusters touch, so it runs ten times faster.
pub const DEPOSITION_STRAIN_PER_STEP: f64 = 1e-5;
/// Mean stress taken as jamming, the end of deposition [Pa].
pub const JAMMING_STRESS_PA: f64 = 1e3;
/// Step limit of every stage; far above what the thesis's path needs.
const MAX_STAGE_STEPS: u64 = 5_000_000;

/// The names accepted by [`preset`].
pub const PRESET_NAMES: [&str; 3] = ["febex-water", "febex-nacl", "single-porosity"];

/// A model, its protocol and the default sample of one thesis simulation.
#[derive(Clone, Debug, PartialEq)]
pub struct Preset {
    /// Contact and particle parameters.
    pub model: ModelParameters,
    /// The loading path.
    pub protocol: Protocol,
    /// Sample size of the thesis.
    pub sample: SampleSpec,
}

/// The preset called `name` (one of [`PRESET_NAMES`]).
pub fn preset(name: &str) -> Option<Preset> {
    let dual = |p: DualPorosityParameters| Preset {
        model: ModelParameters::DualPorosity(p),
        protocol: dual_porosity_protocol(),
        sample: SampleSpec::thesis_dual_porosity(),
    };
    match name {
        "febex-water" => Some(dual(DualPorosityParameters::thesis_water())),
        "febex-nacl" => Some(dual(DualPorosityParameters::thesis_nacl())),
        "single-porosity" => Some(Preset {
            model: ModelParameters::SinglePorosity(SinglePorosityParameters::thesis()),
            protocol: single_porosity_protocol(),
            sample: SampleSpec::thesis_single_porosity(),
        }),
        _ => None,
    }
}

fn isotropic(rate: f64) -> [AxisDrive; 3] {
    [AxisDrive::StrainPerStep(rate); 3]
}

fn uniaxial(rate: f64) -> [AxisDrive; 3] {
    [
        AxisDrive::Fixed,
        AxisDrive::Fixed,
        AxisDrive::StrainPerStep(rate),
    ]
}

fn stage(name: &str, axes: [AxisDrive; 3], until: Vec<StopCondition>, quasi_static: bool) -> Stage {
    Stage {
        name: name.into(),
        axes,
        until,
        max_steps: MAX_STAGE_STEPS,
        quasi_static,
    }
}

/// Deposition: the gas is compressed until it jams (or already reaches the
/// next stage's void ratio `e_next`).
fn deposition(e_next: f64) -> Stage {
    stage(
        "deposition",
        isotropic(-DEPOSITION_STRAIN_PER_STEP),
        vec![
            StopCondition::StressAtLeast {
                measure: StressMeasure::Mean,
                pa: JAMMING_STRESS_PA,
            },
            StopCondition::VoidRatioAtMost(e_next),
        ],
        false,
    )
}

/// Thesis §4.3: deposition, isotropic compression to e = 0.96, compaction to
/// 20 times that mean stress, relaxation to e = 1.02, uniaxial compression to e = 0.85.
pub fn dual_porosity_protocol() -> Protocol {
    let rate = THESIS_STRAIN_PER_STEP;
    Protocol {
        stages: vec![
            deposition(0.96),
            stage(
                "isotropic",
                isotropic(-rate),
                vec![StopCondition::VoidRatioAtMost(0.96)],
                true,
            ),
            stage(
                "compaction",
                isotropic(-rate),
                vec![StopCondition::StressFactorAtLeast {
                    measure: StressMeasure::Mean,
                    factor: 20.0,
                }],
                true,
            ),
            stage(
                "relaxation",
                isotropic(rate),
                vec![StopCondition::VoidRatioAtLeast(1.02)],
                true,
            ),
            stage(
                UNIAXIAL_STAGE,
                uniaxial(-rate),
                vec![StopCondition::VoidRatioAtMost(0.85)],
                true,
            ),
        ],
        sample_every: 1000,
        limits: Default::default(),
    }
}

/// Thesis §4.2: deposition, isotropic compression to e = e_M = 0.35, uniaxial compression to 0.28.
pub fn single_porosity_protocol() -> Protocol {
    let rate = THESIS_STRAIN_PER_STEP;
    Protocol {
        stages: vec![
            deposition(0.35),
            stage(
                "isotropic",
                isotropic(-rate),
                vec![StopCondition::VoidRatioAtMost(0.35)],
                true,
            ),
            stage(
                UNIAXIAL_STAGE,
                uniaxial(-rate),
                vec![StopCondition::VoidRatioAtMost(0.28)],
                true,
            ),
        ],
        sample_every: 1000,
        limits: Default::default(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_is_valid_and_ends_uniaxially() {
        for name in PRESET_NAMES {
            let p = preset(name).unwrap();
            p.protocol.validate().unwrap();
            assert_eq!(
                p.protocol.stages.last().unwrap().name,
                UNIAXIAL_STAGE,
                "{name}"
            );
        }
        assert!(preset("febex").is_none());
    }

    #[test]
    fn protocol_round_trips_through_toml() {
        let protocol = dual_porosity_protocol();
        let text = toml::to_string(&protocol).unwrap();
        let back: Protocol = toml::from_str(&text).unwrap();
        assert_eq!(back, protocol);
    }

    #[test]
    fn scaling_the_rate_keeps_the_path() {
        let fast = dual_porosity_protocol().with_strain_rate_scaled(10.0);
        // 10 × 1e-6 in floating point is within one ulp of 1e-5.
        let AxisDrive::StrainPerStep(rate) = fast.stages[1].axes[0] else {
            panic!("not a strain drive")
        };
        assert!((rate + 1e-5).abs() < 1e-18);
        assert_eq!(fast.stages[1].max_steps, 500_000);
        assert_eq!(
            fast.stages[3].until,
            dual_porosity_protocol().stages[3].until
        );
        fast.validate().unwrap();
    }
}
