//! The thesis's protocols (§4.2, §4.3) and models as named presets.

use super::chemical::{CHEMICAL_NAME_GRAMMAR, ChemicalNameError, ChemicalTest};
use super::curve::UNIAXIAL_STAGE;
use super::spec::{AdaptiveRate, AxisDrive, Protocol, Stage, StopCondition, StressMeasure};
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
/// An adaptive rate for the cluster samples' quasi-static stages
/// (`Protocol::with_adaptive_rate`; the presets keep the thesis's fixed
/// rates). The inertia number is held near half of 1e-2, about what the
/// thesis's rate gives in a loaded uniaxial stage; K/U is not a target (1):
/// its U is mostly the bonds' rest energy ½ k1 δ², which does not carry the
/// load. Up to the deposition's rate where the packing is unjammed (I ≥ 0.1,
/// collisional flow, or below the jamming stress), down to 1e-8 per step.
pub const CLUSTER_ADAPTIVE_RATE: AdaptiveRate = AdaptiveRate {
    inertia_number_max: 1e-2,
    kinetic_over_elastic_max: 1.0,
    min_strain_per_step: 1e-8,
    max_strain_per_step: DEPOSITION_STRAIN_PER_STEP,
    loaded_above_pa: JAMMING_STRESS_PA,
    unjammed_inertia_number: 0.1,
};
/// Step limit of every stage; far above what the thesis's path needs.
const MAX_STAGE_STEPS: u64 = 5_000_000;

/// The mechanical presets' names; [`preset`] also accepts every name of the
/// chemical-loading grammar [`CHEMICAL_NAME_GRAMMAR`].
pub const PRESET_NAMES: [&str; 5] = [
    "febex-water",
    "febex-nacl",
    "febex-water-nc",
    "febex-nacl-nc",
    "single-porosity",
];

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

/// The preset called `name` (one of [`PRESET_NAMES`] or a chemical-loading name).
pub fn preset(name: &str) -> Option<Preset> {
    lookup(name).ok()
}

/// Why [`lookup`] found no preset.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PresetError {
    /// Neither a mechanical preset nor a chemical-loading name.
    #[error(
        "unknown preset `{0}`: expected one of {names} or a chemical-loading name {CHEMICAL_NAME_GRAMMAR}",
        names = PRESET_NAMES.join(", ")
    )]
    Unknown(String),
    /// A chemical-loading name outside the grammar.
    #[error(transparent)]
    Chemical(#[from] ChemicalNameError),
}

/// The preset called `name`; a name with underscores must follow the
/// chemical-loading grammar, and the error says where it does not.
pub fn lookup(name: &str) -> Result<Preset, PresetError> {
    if let Some(p) = mechanical_preset(name) {
        return Ok(p);
    }
    if name.contains('_') {
        return Ok(name.parse::<ChemicalTest>()?.preset());
    }
    Err(PresetError::Unknown(name.into()))
}

fn mechanical_preset(name: &str) -> Option<Preset> {
    let dual = |p: DualPorosityParameters, path: VoidRatioPath| Preset {
        model: ModelParameters::DualPorosity(p),
        protocol: dual_porosity_protocol_along(path),
        sample: SampleSpec::thesis_dual_porosity(),
    };
    match name {
        "febex-water" => Some(dual(
            DualPorosityParameters::thesis_water(),
            VoidRatioPath::WATER,
        )),
        "febex-nacl" => Some(dual(
            DualPorosityParameters::thesis_nacl(),
            VoidRatioPath::NACL,
        )),
        "febex-water-nc" | "febex-nacl-nc" => {
            let (p, path) = if name == "febex-water-nc" {
                (DualPorosityParameters::thesis_water(), VoidRatioPath::WATER)
            } else {
                (DualPorosityParameters::thesis_nacl(), VoidRatioPath::NACL)
            };
            Some(Preset {
                protocol: normally_consolidated_protocol_along(path),
                ..dual(p, path)
            })
        }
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

pub(super) fn uniaxial(rate: f64) -> [AxisDrive; 3] {
    [
        AxisDrive::Fixed,
        AxisDrive::Fixed,
        AxisDrive::StrainPerStep(rate),
    ]
}

pub(super) fn stage(
    name: &str,
    axes: [AxisDrive; 3],
    until: Vec<StopCondition>,
    quasi_static: bool,
) -> Stage {
    Stage {
        name: name.into(),
        axes,
        until,
        max_steps: MAX_STAGE_STEPS,
        quasi_static,
        chemical: None,
        adaptive_rate: None,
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

/// Void ratios that end the isotropic, relaxation and uniaxial stages.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VoidRatioPath {
    /// End of the first isotropic compression (the first oedometer point).
    pub isotropic: f64,
    /// End of the relaxation.
    pub relaxed: f64,
    /// End of the uniaxial compression (the last oedometer point).
    pub uniaxial: f64,
}

impl VoidRatioPath {
    /// Thesis §4.3 (distilled water): 0.96, 1.02, 0.85.
    pub const WATER: Self = Self {
        isotropic: 0.96,
        relaxed: 1.02,
        uniaxial: 0.85,
    };
    /// 5.5 M NaCl: the thesis gives no stage targets, so the path spans its
    /// data (e = 0.72 at 500 kPa to 0.60 at 2000 kPa) with the water path's
    /// relaxation offset (+0.06). An assumption, stated here.
    pub const NACL: Self = Self {
        isotropic: 0.72,
        relaxed: 0.78,
        uniaxial: 0.60,
    };
}

/// Thesis §4.3 (distilled water): deposition, isotropic compression to
/// e = 0.96, compaction to 20 times that mean stress, relaxation to
/// e = 1.02, uniaxial compression to e = 0.85.
pub fn dual_porosity_protocol() -> Protocol {
    dual_porosity_protocol_along(VoidRatioPath::WATER)
}

/// The §4.3 protocol with the stage void ratios of `path`.
pub fn dual_porosity_protocol_along(path: VoidRatioPath) -> Protocol {
    let rate = THESIS_STRAIN_PER_STEP;
    at_thesis_sampling(vec![
        deposition(path.isotropic),
        isotropic_to(path.isotropic),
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
            vec![StopCondition::VoidRatioAtLeast(path.relaxed)],
            true,
        ),
        uniaxial_to(path.uniaxial),
    ])
}

/// The §4.3 path without its compaction and relaxation: deposition,
/// isotropic compression to the relaxed void ratio of `path`, then uniaxial
/// compression. The thesis's relaxation unloads our samples completely (the
/// stress is gone by e ≈ 0.6, with an unloading index κ ≈ 0.05 near the
/// thesis's 0.076), so its uniaxial stage reloads a loose packing from zero;
/// this normally consolidated path keeps the packing loaded from the start
/// of the uniaxial stage, which gives the curve a calibration can fit.
pub fn normally_consolidated_protocol_along(path: VoidRatioPath) -> Protocol {
    isotropic_then_uniaxial(path.relaxed, path.uniaxial)
}

/// Thesis §4.2: deposition, isotropic compression to e = e_M = 0.35, uniaxial compression to 0.28.
pub fn single_porosity_protocol() -> Protocol {
    isotropic_then_uniaxial(0.35, 0.28)
}

/// Deposition, isotropic compression to `e_isotropic`, uniaxial compression to `e_end`.
fn isotropic_then_uniaxial(e_isotropic: f64, e_end: f64) -> Protocol {
    at_thesis_sampling(vec![
        deposition(e_isotropic),
        isotropic_to(e_isotropic),
        uniaxial_to(e_end),
    ])
}

/// Isotropic compression at the thesis's rate until e falls to `e`.
fn isotropic_to(e: f64) -> Stage {
    stage(
        "isotropic",
        isotropic(-THESIS_STRAIN_PER_STEP),
        vec![StopCondition::VoidRatioAtMost(e)],
        true,
    )
}

/// Uniaxial compression along z at the thesis's rate until e falls to `e`.
fn uniaxial_to(e: f64) -> Stage {
    stage(
        UNIAXIAL_STAGE,
        uniaxial(-THESIS_STRAIN_PER_STEP),
        vec![StopCondition::VoidRatioAtMost(e)],
        true,
    )
}

/// A protocol of `stages` recorded every 1000 steps (1e-3 strain at the thesis's rate).
fn at_thesis_sampling(stages: Vec<Stage>) -> Protocol {
    Protocol {
        stages,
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
        // The saline path spans the NaCl data (0.72 → 0.60).
        let nacl = preset("febex-nacl").unwrap().protocol;
        assert_eq!(
            nacl.stages[4].until,
            vec![StopCondition::VoidRatioAtMost(0.60)]
        );
    }

    #[test]
    fn normally_consolidated_presets_skip_compaction_and_relaxation() {
        // Same model as the thesis presets; the isotropic stage ends at the
        // relaxed void ratio and the uniaxial stage follows it directly.
        for (name, thesis, path) in [
            ("febex-water-nc", "febex-water", VoidRatioPath::WATER),
            ("febex-nacl-nc", "febex-nacl", VoidRatioPath::NACL),
        ] {
            let (nc, full) = (preset(name).unwrap(), preset(thesis).unwrap());
            assert_eq!(nc.model, full.model);
            let names: Vec<&str> = nc.protocol.stages.iter().map(|s| s.name.as_str()).collect();
            assert_eq!(names, ["deposition", "isotropic", UNIAXIAL_STAGE]);
            assert_eq!(
                nc.protocol.stages[1].until,
                vec![StopCondition::VoidRatioAtMost(path.relaxed)]
            );
            assert_eq!(nc.protocol.stages[2].until, full.protocol.stages[4].until);
        }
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
        assert_eq!(fast.sample_every, 100, "records keep their strain spacing");
        assert_eq!(
            fast.stages[3].until,
            dual_porosity_protocol().stages[3].until
        );
        fast.validate().unwrap();
    }

    /// Uniaxial strain per record of `protocol`'s uniaxial stage.
    fn strain_per_record(protocol: &Protocol) -> f64 {
        let stage = protocol.stages.last().unwrap();
        let AxisDrive::StrainPerStep(rate) = stage.axes[2] else {
            panic!("not a strain drive")
        };
        rate.abs() * protocol.sample_every as f64
    }

    #[test]
    fn every_uniaxial_stage_has_enough_records_for_the_anchor_window_at_any_rate() {
        // The uniaxial stage runs from the previous stage's void ratio to its
        // own, at constant lateral size: Δε = ln((1 + e0)/(1 + e1)). The
        // stiffness-rescaling anchor (`compare`, ±0.02 in e around the first
        // measured point) needs several records in its window: at least 5.
        for name in PRESET_NAMES {
            let p = preset(name).unwrap().protocol;
            let stop_e = |s: &Stage| {
                s.until.iter().find_map(|c| match c {
                    StopCondition::VoidRatioAtMost(e) | StopCondition::VoidRatioAtLeast(e) => {
                        Some(*e)
                    }
                    _ => None,
                })
            };
            let n = p.stages.len();
            let (e0, e1) = (
                stop_e(&p.stages[n - 2]).unwrap(),
                stop_e(&p.stages[n - 1]).unwrap(),
            );
            for scale in [1.0, 10.0, 100.0] {
                let scaled = p.with_strain_rate_scaled(scale);
                let per_record = strain_per_record(&scaled);
                let records = ((1.0 + e0) / (1.0 + e1)).ln() / per_record;
                assert!(records >= 50.0, "{name} ×{scale}: {records:.0} records");
                let in_window = (1.0 + 0.04 / (1.0 + e0)).ln() / per_record;
                assert!(
                    in_window >= 5.0,
                    "{name} ×{scale}: {in_window:.1} in the window"
                );
            }
        }
    }
}
