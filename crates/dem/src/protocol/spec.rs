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
    /// Servo on the normal stress of the axis, compressive positive (mercurydpm-algorithms.md §4.3).
    StressServo {
        /// Target normal stress [Pa].
        target_pa: f64,
        /// Strain rate per unit stress error [1/(Pa s)].
        gain: f64,
    },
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
    /// The stress measure has reached `factor` times its value at the start of the stage.
    StressFactorAtLeast {
        /// Which stress.
        measure: StressMeasure,
        /// Multiple of the stage's initial stress.
        factor: f64,
    },
    /// This many steps of the stage have run.
    Steps(u64),
    /// Kinetic over elastic energy has dropped to this value (and some contacts carry load).
    KineticOverElasticAtMost(f64),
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

    /// A copy with every strain per step multiplied by `factor` and the step
    /// limits divided by it, for short runs of the same loading path.
    pub fn with_strain_rate_scaled(&self, factor: f64) -> Protocol {
        let mut scaled = self.clone();
        for stage in &mut scaled.stages {
            for axis in &mut stage.axes {
                if let AxisDrive::StrainPerStep(rate) = axis {
                    *rate *= factor;
                }
            }
            stage.max_steps = ((stage.max_steps as f64 / factor).ceil() as u64).max(1);
        }
        scaled
    }
}

impl Stage {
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
                AxisDrive::StrainPerStep(rate) => {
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
            }
        }
        for (c, cond) in self.until.iter().enumerate() {
            let field = format!("{at}.until[{c}]");
            let ok = match *cond {
                StopCondition::VoidRatioAtMost(e) | StopCondition::VoidRatioAtLeast(e) => {
                    e.is_finite() && e > 0.0
                }
                StopCondition::StressAtLeast { pa, .. } => pa.is_finite(),
                StopCondition::StressFactorAtLeast { factor, .. } => {
                    factor.is_finite() && factor > 0.0
                }
                StopCondition::Steps(n) => n > 0,
                StopCondition::KineticOverElasticAtMost(r) => r.is_finite() && r > 0.0,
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
