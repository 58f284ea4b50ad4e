//! The protocol as data: an ordered list of stages, each a per-axis box
//! drive plus stop conditions, serialisable to TOML or JSON so that a
//! protocol file and a preset are the same thing.

use serde::{Deserialize, Serialize};

/// How one box axis moves during a stage.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AxisDrive {
    /// The side length stays as it is.
    Fixed,
    /// Relative length change per step, (L^{n+1} − L^n)/L^n (thesis §3.2.2); negative compresses.
    StrainPerStep(f64),
    /// Length change per step relative to the side at the stage's start,
    /// L^n = L^0 (1 + rate·n): a constant boundary velocity, as LAMMPS and
    /// LIGGGHTS `fix deform ... erate` (rate = erate·dt); negative compresses.
    EngineeringStrainPerStep(f64),
    /// Servo on the normal stress of the axis, compressive positive (mercurydpm-algorithms.md §4.3).
    StressServo {
        /// Target normal stress [Pa].
        target_pa: f64,
        /// Strain rate per unit stress error [1/(Pa s)].
        gain: f64,
    },
    /// Servo holding the axis's normal stress reached before the stage, σ̄
    /// (not known before the run): the mean over the last `records` curve
    /// records, since one record of a small sample can be far off. The
    /// strain per step is `strain_per_step · (σ − σ̄)/σ̄`, so the box expands
    /// under too much compression. A relative error, unlike the thesis's
    /// absolute β(σ − σ̄) (β = 1e-7 in unstated units), makes the gain
    /// independent of the stiffness scale (stresses ∝ k) and keeps the box
    /// speed at the mechanical stages' strain rate while the error is below one.
    HoldStress {
        /// Strain per step at a relative stress error of one.
        strain_per_step: f64,
        /// Records before the stage averaged for σ̄ (at least 1).
        records: usize,
    },
}

/// The thesis's rate of change of δ0 per step (ch. 5).
pub const THESIS_DELTA0_RATE: f64 = 1e-6;

fn thesis_delta0_rate() -> f64 {
    THESIS_DELTA0_RATE
}

/// A chemical change (thesis ch. 5): the penetration depth max δ0 of the
/// intra-cluster law changes geometrically every step,
/// δ_{n+1} = (1 ± α) δ_n, towards `target_delta0`, where it stops.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChemicalRamp {
    /// δ0 of the new pore fluid (0.123 distilled water, 0.251 5.5 M NaCl).
    pub target_delta0: f64,
    /// Relative change α of δ0 per step.
    #[serde(default = "thesis_delta0_rate")]
    pub alpha: f64,
}

impl ChemicalRamp {
    /// δ0 of the next step from that of this one: one factor (1 ± α)
    /// towards the target, clamped at it.
    #[inline]
    pub fn next(&self, delta0: f64) -> f64 {
        if delta0 < self.target_delta0 {
            (delta0 * (1.0 + self.alpha)).min(self.target_delta0)
        } else {
            (delta0 * (1.0 - self.alpha)).max(self.target_delta0)
        }
    }
}

/// A strain rate set from the measured state (quasi-static adaptive rate):
/// at every record the stage's strain per step is multiplied by
/// min(I_max/I, sqrt(K/U_max / K/U))/2, so it settles where the measures
/// are at half their targets and a record's spike of twice that stays
/// under them (I grows with the rate, K/U with its square). The change per
/// record is bounded to ×[1/4, 2], the rate to [`min_strain_per_step`,
/// `max_strain_per_step`]; below `loaded_above_pa` of mean stress, or
/// without compressive contact stress on the straining axis (cohesive
/// clusters can pull), or with an inertia number at or above
/// `unjammed_inertia_number` (an unjammed packing in collisional flow: its
/// stress is dynamic, growing with the square of the rate, so I does not
/// fall when the rate does), the sample carries nothing worth keeping
/// quasi-static and the rate doubles per record up to the maximum. The
/// stage's `StrainPerStep` axes keep their ratios; the fastest of them runs
/// at the adaptive rate.
///
/// [`min_strain_per_step`]: AdaptiveRate::min_strain_per_step
/// [`max_strain_per_step`]: AdaptiveRate::max_strain_per_step
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdaptiveRate {
    /// Inertia number the stage keeps under.
    pub inertia_number_max: f64,
    /// Kinetic over elastic energy the stage keeps under.
    pub kinetic_over_elastic_max: f64,
    /// Smallest strain per step of the fastest axis (magnitude).
    pub min_strain_per_step: f64,
    /// Largest strain per step of the fastest axis (magnitude).
    pub max_strain_per_step: f64,
    /// Mean stress below which the sample counts as unloaded [Pa].
    #[serde(default = "default_loaded_above_pa")]
    pub loaded_above_pa: f64,
    /// Inertia number at or above which the packing counts as unjammed
    /// (+∞ if absent: never).
    #[serde(default = "default_unjammed_inertia_number")]
    pub unjammed_inertia_number: f64,
}

/// The presets' jamming stress (the end of deposition), 1 kPa.
fn default_loaded_above_pa() -> f64 {
    1e3
}

/// No inertia number counts as unjammed.
fn default_unjammed_inertia_number() -> f64 {
    f64::INFINITY
}

/// Largest factor on the rate from one record to the next.
const ADAPTIVE_GROWTH_MAX: f64 = 2.0;
/// Smallest factor on the rate from one record to the next.
const ADAPTIVE_SHRINK_MAX: f64 = 0.25;

impl AdaptiveRate {
    /// The strain per step after a record with mean stress `sigma_mean_pa`,
    /// inertia number `inertia` and K/U `ke_over_ue`, from the current `rate`.
    pub fn next(&self, rate: f64, sigma_mean_pa: f64, inertia: f64, ke_over_ue: f64) -> f64 {
        // Unloaded: too little mean stress, no compressive contact stress on
        // the straining axis (an infinite inertia number), a collisional
        // flow, or no elastic energy (K/U not finite).
        let loaded = sigma_mean_pa >= self.loaded_above_pa
            && inertia < self.unjammed_inertia_number
            && ke_over_ue.is_finite();
        let factor = if loaded {
            let by_inertia = self.inertia_number_max / inertia;
            let by_energy = (self.kinetic_over_elastic_max / ke_over_ue).sqrt();
            (0.5 * by_inertia.min(by_energy)).clamp(ADAPTIVE_SHRINK_MAX, ADAPTIVE_GROWTH_MAX)
        } else {
            ADAPTIVE_GROWTH_MAX
        };
        (rate * factor).clamp(self.min_strain_per_step, self.max_strain_per_step)
    }

    fn validate(&self, at: &str) -> Result<(), SpecError> {
        let positive = |v: f64| v.is_finite() && v > 0.0;
        for (name, v) in [
            ("inertia_number_max", self.inertia_number_max),
            ("kinetic_over_elastic_max", self.kinetic_over_elastic_max),
        ] {
            if !positive(v) {
                return Err(invalid(
                    format!("{at}.{name}"),
                    "a positive finite target",
                    v,
                ));
            }
        }
        if !(positive(self.min_strain_per_step) && self.min_strain_per_step < 0.01) {
            return Err(invalid(
                format!("{at}.min_strain_per_step"),
                "a strain per step in (0, 0.01)",
                self.min_strain_per_step,
            ));
        }
        if !(self.max_strain_per_step >= self.min_strain_per_step
            && self.max_strain_per_step < 0.01)
        {
            return Err(invalid(
                format!("{at}.max_strain_per_step"),
                "a strain per step from min_strain_per_step to below 0.01",
                self.max_strain_per_step,
            ));
        }
        if self.unjammed_inertia_number.is_nan()
            || self.unjammed_inertia_number <= self.inertia_number_max
        {
            return Err(invalid(
                format!("{at}.unjammed_inertia_number"),
                "an inertia number above inertia_number_max (+∞ for none)",
                self.unjammed_inertia_number,
            ));
        }
        if !(self.loaded_above_pa.is_finite() && self.loaded_above_pa >= 0.0) {
            return Err(invalid(
                format!("{at}.loaded_above_pa"),
                "a finite stress ≥ 0",
                self.loaded_above_pa,
            ));
        }
        Ok(())
    }
}

/// Which scalar of the stress tensor a stop condition looks at (compressive positive).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StressMeasure {
    /// tr σ / 3.
    Mean,
    /// σ_xx.
    Xx,
    /// σ_yy.
    Yy,
    /// σ_zz.
    Zz,
}

/// A condition that ends a stage when it holds at a sampling point.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopCondition {
    /// The total void ratio has fallen to this value or below.
    VoidRatioAtMost(f64),
    /// The total void ratio has risen to this value or above.
    VoidRatioAtLeast(f64),
    /// The stress measure has reached this value [Pa].
    StressAtLeast {
        /// Which stress.
        measure: StressMeasure,
        /// Threshold [Pa].
        pa: f64,
    },
    /// The stress measure has fallen to this value [Pa] (unloading).
    StressAtMost {
        /// Which stress.
        measure: StressMeasure,
        /// Threshold [Pa].
        pa: f64,
    },
    /// The stress measure has reached `factor` times its value at the start of the stage.
    StressFactorAtLeast {
        /// Which stress.
        measure: StressMeasure,
        /// Multiple of the stage's initial stress.
        factor: f64,
    },
    /// The stress measure has fallen to `factor` times its value at the start of the stage.
    StressFactorAtMost {
        /// Which stress.
        measure: StressMeasure,
        /// Multiple of the stage's initial stress.
        factor: f64,
    },
    /// This many steps of the stage have run.
    Steps(u64),
    /// Kinetic over elastic energy has dropped to this value (and some contacts carry load).
    KineticOverElasticAtMost(f64),
    /// The stage's chemical ramp has reached its target δ0 and K/U has then
    /// dropped to this value: the end of a chemical change (thesis ch. 5).
    Delta0ReachedAndKineticOverElasticAtMost(f64),
    /// The stage's chemical ramp has been at its target δ0 for this many
    /// steps (checked at records): a settling time for samples whose K/U
    /// stays above the limit. Scaled with the rates, like `max_steps`.
    Delta0ReachedForSteps(u64),
}

impl std::fmt::Display for StressMeasure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Mean => "mean stress",
            Self::Xx => "σ_xx",
            Self::Yy => "σ_yy",
            Self::Zz => "σ_zz",
        })
    }
}

/// In words, for logs and summaries ("mean stress reached 1 kPa").
impl std::fmt::Display for StopCondition {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::VoidRatioAtMost(e) => write!(f, "void ratio fell to {e}"),
            Self::VoidRatioAtLeast(e) => write!(f, "void ratio rose to {e}"),
            Self::StressAtLeast { measure, pa } => {
                write!(f, "{measure} reached {} kPa", pa / 1e3)
            }
            Self::StressAtMost { measure, pa } => {
                write!(f, "{measure} fell to {} kPa", pa / 1e3)
            }
            Self::StressFactorAtLeast { measure, factor } => {
                write!(
                    f,
                    "{measure} reached {factor} × its value at the stage start"
                )
            }
            Self::StressFactorAtMost { measure, factor } => {
                write!(
                    f,
                    "{measure} fell to {factor} × its value at the stage start"
                )
            }
            Self::Steps(n) => write!(f, "{n} steps ran"),
            Self::KineticOverElasticAtMost(r) => {
                write!(f, "kinetic/elastic energy fell to {r}")
            }
            Self::Delta0ReachedAndKineticOverElasticAtMost(r) => {
                write!(
                    f,
                    "δ0 reached its target and kinetic/elastic energy fell to {r}"
                )
            }
            Self::Delta0ReachedForSteps(n) => {
                write!(f, "δ0 held at its target for {n} steps")
            }
        }
    }
}

/// One stage of a protocol.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Stage {
    /// Name written in the curve's `stage` column.
    pub name: String,
    /// Drives of the x, y and z axes.
    pub axes: [AxisDrive; 3],
    /// The stage ends as soon as any of these holds.
    pub until: Vec<StopCondition>,
    /// Steps after which the stage fails if no condition held.
    pub max_steps: u64,
    /// Whether the quasi-static limits apply (off for a gas being compacted).
    #[serde(default = "default_true")]
    pub quasi_static: bool,
    /// A change of pore fluid during the stage (none if absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chemical: Option<ChemicalRamp>,
    /// A strain rate set from the measured state (the fixed rates of
    /// `axes` if absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adaptive_rate: Option<AdaptiveRate>,
}

fn default_true() -> bool {
    true
}

/// Quasi-static limits of thesis §3.2.2.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct QuasiStaticLimits {
    /// Largest acceptable kinetic over elastic energy.
    pub kinetic_over_elastic_max: f64,
    /// Largest acceptable inertia number.
    pub inertia_number_max: f64,
}

impl Default for QuasiStaticLimits {
    fn default() -> Self {
        Self {
            kinetic_over_elastic_max: 1e-5,
            inertia_number_max: 1e-3,
        }
    }
}

/// A whole loading protocol.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Protocol {
    /// The stages, run in order.
    pub stages: Vec<Stage>,
    /// Steps between two curve records (and stop-condition checks).
    pub sample_every: u64,
    /// Limits that trigger quasi-static warnings.
    #[serde(default)]
    pub limits: QuasiStaticLimits,
}

/// Why a protocol is not runnable.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SpecError {
    /// A field has an unusable value.
    #[error("protocol field `{field}`: expected {expected}, got {got}")]
    Invalid {
        /// Path of the field, e.g. `stages[2].max_steps`.
        field: String,
        /// What was expected.
        expected: &'static str,
        /// The offending value.
        got: String,
    },
}

fn invalid(field: String, expected: &'static str, got: impl ToString) -> SpecError {
    SpecError::Invalid {
        field,
        expected,
        got: got.to_string(),
    }
}

impl Protocol {
    /// Checks every field; a protocol that passes can be run.
    pub fn validate(&self) -> Result<(), SpecError> {
        if self.sample_every == 0 {
            return Err(invalid("sample_every".into(), "at least 1", 0));
        }
        if self.stages.is_empty() {
            return Err(invalid("stages".into(), "at least one stage", "none"));
        }
        for (i, stage) in self.stages.iter().enumerate() {
            stage.validate(&format!("stages[{i}]"))?;
        }
        Ok(())
    }

    /// A copy with every loading rate (strain per step, the servo's
    /// strain per step, the chemical α) multiplied by `factor` and the step
    /// limits and the record spacing `sample_every` divided by it, for short
    /// runs of the same loading path: each stage keeps as many records, and
    /// stop checks, per unit strain as at the protocol's own rate.
    pub fn with_strain_rate_scaled(&self, factor: f64) -> Protocol {
        let mut scaled = self.clone();
        scaled.sample_every = ((self.sample_every as f64 / factor).round() as u64).max(1);
        for stage in &mut scaled.stages {
            for axis in &mut stage.axes {
                match axis {
                    AxisDrive::StrainPerStep(rate)
                    | AxisDrive::EngineeringStrainPerStep(rate)
                    | AxisDrive::HoldStress {
                        strain_per_step: rate,
                        ..
                    } => *rate *= factor,
                    AxisDrive::Fixed | AxisDrive::StressServo { .. } => {}
                }
            }
            if let Some(ramp) = &mut stage.chemical {
                ramp.alpha *= factor;
            }
            if let Some(adaptive) = &mut stage.adaptive_rate {
                adaptive.min_strain_per_step *= factor;
                adaptive.max_strain_per_step *= factor;
            }
            let steps = |n: u64| ((n as f64 / factor).ceil() as u64).max(1);
            stage.max_steps = steps(stage.max_steps);
            for cond in &mut stage.until {
                if let StopCondition::Delta0ReachedForSteps(n) = cond {
                    *n = steps(*n);
                }
            }
        }
        scaled
    }
}

impl Protocol {
    /// A copy whose quasi-static strain-driven stages (axes `fixed` or
    /// `strain_per_step`) set their rate by `adaptive`; the other stages
    /// (deposition, held stresses) keep theirs.
    pub fn with_adaptive_rate(&self, adaptive: AdaptiveRate) -> Protocol {
        let mut out = self.clone();
        for stage in &mut out.stages {
            if stage.quasi_static && stage.is_strain_driven() {
                stage.adaptive_rate = Some(adaptive);
            }
        }
        out
    }
}

impl Stage {
    /// An engineering strain per step r < 0 shrinks its side to zero length
    /// at 1/|r| steps: a step limit that far asks for a box past zero volume.
    fn check_box_survives(&self, at: &str) -> Result<(), SpecError> {
        for drive in &self.axes {
            if let AxisDrive::EngineeringStrainPerStep(r) = *drive
                && r < 0.0
                && self.max_steps as f64 * -r >= 1.0
            {
                return Err(invalid(
                    format!("{at}.max_steps"),
                    "fewer steps than 1/|r| of its engineering strain per step r < 0 (the side reaches zero length there)",
                    self.max_steps,
                ));
            }
        }
        Ok(())
    }

    /// A stage that only extends (or only compresses) its box, whose every
    /// stop condition asks a stress to rise (fall), is refused: extension
    /// opens contacts and lowers the stress of the mean and of the extended
    /// axes (compression raises it), so such a threshold could hold only at
    /// the stage's first record, with the stage's own strain not yet done.
    /// A fixed axis's stress, and relative thresholds, are left alone.
    fn check_direction(&self, at: &str) -> Result<(), SpecError> {
        let rate = |a: &AxisDrive| match *a {
            AxisDrive::StrainPerStep(r) | AxisDrive::EngineeringStrainPerStep(r) => Some(r),
            AxisDrive::Fixed => Some(0.0),
            AxisDrive::StressServo { .. } | AxisDrive::HoldStress { .. } => None,
        };
        let Some(rates) = self.axes.iter().map(rate).collect::<Option<Vec<f64>>>() else {
            return Ok(());
        };
        let extends = rates.iter().all(|r| *r >= 0.0) && rates.iter().any(|r| *r > 0.0);
        let compresses = rates.iter().all(|r| *r <= 0.0) && rates.iter().any(|r| *r < 0.0);
        let strained = |m: StressMeasure| match m {
            StressMeasure::Mean => true,
            StressMeasure::Xx => rates[0] != 0.0,
            StressMeasure::Yy => rates[1] != 0.0,
            StressMeasure::Zz => rates[2] != 0.0,
        };
        let against = |c: &StopCondition| match *c {
            StopCondition::StressAtLeast { measure, .. } => extends && strained(measure),
            StopCondition::StressAtMost { measure, .. } => compresses && strained(measure),
            _ => false,
        };
        if (extends || compresses) && self.chemical.is_none() && self.until.iter().all(against) {
            return Err(invalid(
                format!("{at}.until[0]"),
                if extends {
                    "a threshold an extension can reach (`stress_at_most`, a void ratio or steps): extension lowers the stress"
                } else {
                    "a threshold a compression can reach (`stress_at_least`, a void ratio or steps): compression raises the stress"
                },
                format!("{:?}", self.until[0]),
            ));
        }
        Ok(())
    }

    /// Whether every axis is `fixed` or `strain_per_step`, at least one
    /// straining: the stages an adaptive rate can drive.
    fn is_strain_driven(&self) -> bool {
        let strained = self
            .axes
            .iter()
            .any(|a| matches!(a, AxisDrive::StrainPerStep(r) if *r != 0.0));
        strained
            && self
                .axes
                .iter()
                .all(|a| matches!(a, AxisDrive::StrainPerStep(_) | AxisDrive::Fixed))
    }

    fn validate(&self, at: &str) -> Result<(), SpecError> {
        if self.name.is_empty() {
            return Err(invalid(format!("{at}.name"), "a non-empty name", "\"\""));
        }
        if self.until.is_empty() {
            return Err(invalid(
                format!("{at}.until"),
                "at least one stop condition",
                "none",
            ));
        }
        if self.max_steps == 0 {
            return Err(invalid(format!("{at}.max_steps"), "at least 1", 0));
        }
        for (a, axis) in self.axes.iter().enumerate() {
            let field = format!("{at}.axes[{a}]");
            match *axis {
                AxisDrive::Fixed => {}
                AxisDrive::StrainPerStep(rate) | AxisDrive::EngineeringStrainPerStep(rate) => {
                    if !rate.is_finite() || rate.abs() >= 0.01 {
                        return Err(invalid(
                            field,
                            "a finite strain per step below 0.01 in magnitude",
                            rate,
                        ));
                    }
                }
                AxisDrive::StressServo { target_pa, gain } => {
                    if !(target_pa.is_finite() && gain.is_finite() && gain > 0.0) {
                        return Err(invalid(
                            field,
                            "a finite target and a positive gain",
                            format!("target {target_pa}, gain {gain}"),
                        ));
                    }
                }
                AxisDrive::HoldStress {
                    strain_per_step,
                    records,
                } => {
                    if !(strain_per_step > 0.0 && strain_per_step < 0.01) {
                        return Err(invalid(
                            format!("{field}.hold_stress.strain_per_step"),
                            "a strain per step in (0, 0.01)",
                            strain_per_step,
                        ));
                    }
                    if records == 0 {
                        return Err(invalid(
                            format!("{field}.hold_stress.records"),
                            "at least 1",
                            0,
                        ));
                    }
                }
            }
        }
        if let Some(adaptive) = &self.adaptive_rate {
            let field = format!("{at}.adaptive_rate");
            adaptive.validate(&field)?;
            if !self.is_strain_driven() {
                return Err(invalid(
                    field,
                    "a stage whose axes are `fixed` or `strain_per_step`, at least one non-zero",
                    format!("{:?}", self.axes),
                ));
            }
        }
        if let Some(ramp) = &self.chemical {
            if !(ramp.target_delta0 > 0.0 && ramp.target_delta0 <= 1.0) {
                return Err(invalid(
                    format!("{at}.chemical.target_delta0"),
                    "a penetration depth max in (0, 1]",
                    ramp.target_delta0,
                ));
            }
            if !(ramp.alpha > 0.0 && ramp.alpha <= 0.01) {
                return Err(invalid(
                    format!("{at}.chemical.alpha"),
                    "a relative change per step in (0, 0.01]",
                    ramp.alpha,
                ));
            }
        }
        self.check_box_survives(at)?;
        self.check_direction(at)?;
        for (c, cond) in self.until.iter().enumerate() {
            let field = format!("{at}.until[{c}]");
            let ok = match *cond {
                StopCondition::VoidRatioAtMost(e) | StopCondition::VoidRatioAtLeast(e) => {
                    e.is_finite() && e > 0.0
                }
                StopCondition::StressAtLeast { pa, .. }
                | StopCondition::StressAtMost { pa, .. } => pa.is_finite(),
                StopCondition::StressFactorAtLeast { factor, .. }
                | StopCondition::StressFactorAtMost { factor, .. } => {
                    factor.is_finite() && factor > 0.0
                }
                StopCondition::Steps(n) => n > 0,
                StopCondition::KineticOverElasticAtMost(r) => r.is_finite() && r > 0.0,
                StopCondition::Delta0ReachedAndKineticOverElasticAtMost(_)
                | StopCondition::Delta0ReachedForSteps(_)
                    if self.chemical.is_none() =>
                {
                    return Err(invalid(
                        field,
                        "a stage with a `chemical` ramp for a δ0 target",
                        "a stage without one",
                    ));
                }
                StopCondition::Delta0ReachedAndKineticOverElasticAtMost(r) => {
                    r.is_finite() && r > 0.0
                }
                StopCondition::Delta0ReachedForSteps(_) => true,
            };
            if !ok {
                return Err(invalid(
                    field,
                    "a positive finite threshold",
                    format!("{cond:?}"),
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stop_conditions_read_as_words_with_stresses_in_kpa() {
        let stop = StopCondition::StressAtLeast {
            measure: StressMeasure::Mean,
            pa: 1000.0,
        };
        assert_eq!(stop.to_string(), "mean stress reached 1 kPa");
        let unload = StopCondition::StressAtMost {
            measure: StressMeasure::Zz,
            pa: 500.0,
        };
        assert_eq!(unload.to_string(), "σ_zz fell to 0.5 kPa");
        assert_eq!(StopCondition::Steps(20).to_string(), "20 steps ran");
    }

    const ADAPTIVE: AdaptiveRate = AdaptiveRate {
        inertia_number_max: 1e-3,
        kinetic_over_elastic_max: 1e-5,
        min_strain_per_step: 1e-8,
        max_strain_per_step: 1e-4,
        loaded_above_pa: 1e3,
        unjammed_inertia_number: f64::INFINITY,
    };

    #[test]
    fn the_adaptive_rate_settles_where_the_measures_are_at_half_their_targets() {
        let a = ADAPTIVE;
        // I at half its target and K/U at a quarter of its (so sqrt: half): unchanged.
        assert_eq!(a.next(1e-6, 1e5, 5e-4, 2.5e-6), 1e-6);
        // I at a tenth of its target: the rate may grow 5×, capped at 2×.
        assert_eq!(a.next(1e-6, 1e5, 1e-4, 1e-9), 2e-6);
        // K/U at 4 × its target: sqrt(1/4)/2 = 1/4 of the rate.
        assert_eq!(a.next(1e-6, 1e5, 1e-5, 4e-5), 2.5e-7);
        // Far over: at most a quarter per record, and never below the minimum.
        assert_eq!(a.next(1e-6, 1e5, 1.0, 1.0), 2.5e-7);
        assert_eq!(a.next(2e-8, 1e5, 1.0, 1.0), 1e-8);
        // Unloaded (little mean stress, no compressive contact stress, no
        // elastic energy): doubles, up to the maximum.
        assert_eq!(a.next(1e-6, 10.0, 1.0, 1.0), 2e-6);
        assert_eq!(a.next(1e-6, 1e5, f64::INFINITY, 1e-6), 2e-6);
        assert_eq!(a.next(1e-6, 1e5, 1e-4, f64::NAN), 2e-6);
        assert_eq!(a.next(8e-5, 10.0, 1.0, 1.0), 1e-4);
        // Without an unjammed threshold every finite I is controlled; with
        // one, a collisional flow (I at the threshold) counts as unloaded.
        assert_eq!(a.next(1e-6, 1e5, 0.1, 1e-9), 2.5e-7);
        let unjammed = AdaptiveRate {
            unjammed_inertia_number: 0.1,
            ..a
        };
        assert_eq!(unjammed.next(1e-6, 1e5, 0.1, 1e-9), 2e-6);
        assert_eq!(unjammed.next(1e-6, 1e5, 0.099, 1e-9), 2.5e-7);
    }

    fn strain_stage() -> Stage {
        Stage {
            name: "uniaxial".into(),
            axes: [
                AxisDrive::Fixed,
                AxisDrive::Fixed,
                AxisDrive::StrainPerStep(-1e-6),
            ],
            until: vec![StopCondition::VoidRatioAtMost(0.8)],
            max_steps: 1000,
            quasi_static: true,
            chemical: None,
            adaptive_rate: Some(ADAPTIVE),
        }
    }

    fn error_field(stage: Stage) -> String {
        let protocol = Protocol {
            stages: vec![stage],
            sample_every: 10,
            limits: Default::default(),
        };
        match protocol.validate() {
            Err(SpecError::Invalid { field, .. }) => field,
            Ok(()) => panic!("accepted"),
        }
    }

    #[test]
    fn bad_adaptive_settings_are_refused_naming_the_field() {
        let with = |f: fn(&mut AdaptiveRate)| {
            let mut s = strain_stage();
            f(s.adaptive_rate.as_mut().unwrap());
            error_field(s)
        };
        let at = "stages[0].adaptive_rate";
        assert_eq!(
            with(|a| a.inertia_number_max = 0.0),
            format!("{at}.inertia_number_max")
        );
        assert_eq!(
            with(|a| a.kinetic_over_elastic_max = f64::NAN),
            format!("{at}.kinetic_over_elastic_max")
        );
        assert_eq!(
            with(|a| a.min_strain_per_step = -1e-6),
            format!("{at}.min_strain_per_step")
        );
        assert_eq!(
            with(|a| a.max_strain_per_step = 1e-9),
            format!("{at}.max_strain_per_step")
        );
        assert_eq!(
            with(|a| a.max_strain_per_step = 0.02),
            format!("{at}.max_strain_per_step")
        );
        assert_eq!(
            with(|a| a.unjammed_inertia_number = 1e-4),
            format!("{at}.unjammed_inertia_number")
        );
        assert_eq!(
            with(|a| a.loaded_above_pa = -1.0),
            format!("{at}.loaded_above_pa")
        );
        // A held stress has no strain rate to adapt.
        let mut held = strain_stage();
        held.axes[0] = AxisDrive::HoldStress {
            strain_per_step: 1e-6,
            records: 5,
        };
        assert_eq!(error_field(held), at);
        let mut still = strain_stage();
        still.axes[2] = AxisDrive::Fixed;
        assert_eq!(error_field(still), at);
    }
}
