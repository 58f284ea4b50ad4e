//! Running a protocol job: assemble the sample, drive the box stage by
//! stage, record the curve, check the quasi-static limits, write snapshots.
//! This is the library entry point of the `dem_oedometer` model kind.

use super::curve::{Curve, CurveRecord};
use super::record::{intra_cluster_delta0, record};
use super::spec::{
    AdaptiveRate, AxisDrive, ChemicalRamp, Protocol, SpecError, Stage, StopCondition, StressMeasure,
};
use crate::contact::{ContactLaws, LawError};
use crate::sample::SampleSpec;
use crate::sample::assemble::{SampleError, assemble, seed_bonds};
use crate::sample::laws::{contact_laws, time_step};
use crate::sample::parameters::ModelParameters;
use crate::{AxisControl, DemError, Domain, PeriodicBox, Settings, Simulation, Vec3};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::time::Instant;

/// Verlet skin as a fraction of the mean particle radius: box strains of
/// 1e-6 per step move particles little, so a thin skin rarely forces a rebuild.
const SKIN_OVER_RADIUS: f64 = 0.2;

/// Everything that defines a run; the same job gives the same curve.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProtocolJob {
    /// The model and its parameters.
    pub parameters: ModelParameters,
    /// The loading path.
    pub protocol: Protocol,
    /// The sample size.
    pub sample: SampleSpec,
    /// Seed of the cluster templates, the radii and the placement.
    pub seed: u64,
}

/// How to run (none of it changes the numbers, except `threads` which
/// changes the summation order of the forces and so the last bits).
#[derive(Clone, Debug, PartialEq)]
pub struct RunOptions {
    /// Engine threads.
    pub threads: usize,
    /// Where to write VTK snapshots at stage ends and restart files; none if absent.
    pub output_dir: Option<PathBuf>,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            threads: 1,
            output_dir: None,
        }
    }
}

/// What a progress callback sees at every sampling point.
#[derive(Clone, Copy, Debug)]
pub struct Progress<'a> {
    /// Index of the stage.
    pub stage_index: usize,
    /// Number of stages.
    pub stage_count: usize,
    /// The record just taken.
    pub record: &'a CurveRecord,
    /// Estimated fraction of the stage done, from its nearest stop condition.
    pub stage_fraction: f64,
    /// Wall time since the stage started [s].
    pub stage_wall_s: f64,
}

/// How one stage went.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StageSummary {
    /// Its name.
    pub name: String,
    /// Steps it ran.
    pub steps: u64,
    /// The condition that ended it.
    pub stopped_by: StopCondition,
    /// Wall time [s].
    pub wall_time_s: f64,
    /// Largest K/U seen while the quasi-static limits applied (0 if they did not).
    pub max_ke_over_ue: f64,
    /// Largest inertia number seen while they applied.
    pub max_inertia_number: f64,
}

/// Diagnostics of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Diagnostics {
    /// Wall time of the whole run, sample assembly included [s].
    pub wall_time_s: f64,
    /// Wall time of assembling the sample (cluster generation and placement) [s].
    pub assembly_wall_time_s: f64,
    /// Particles in the sample.
    pub particles: usize,
    /// Particle-steps of the protocol (particles × steps).
    pub particle_steps: u64,
    /// Quasi-static limits exceeded, one line per stage and limit, then
    /// physically meaningless records (negative e_M or σ_zz), one line per
    /// stage and check.
    pub warnings: Vec<String>,
    /// Per stage.
    pub stages: Vec<StageSummary>,
}

/// The result of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunOutput {
    /// The whole history, one record per sampling interval.
    pub curve: Curve,
    /// How the run went.
    pub diagnostics: Diagnostics,
}

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum ProtocolError {
    /// The protocol is invalid.
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// The parameters give no valid contact law.
    #[error("model parameters: {0}")]
    Law(#[from] LawError),
    /// The sample could not be built.
    #[error(transparent)]
    Sample(#[from] SampleError),
    /// The engine failed.
    #[error(transparent)]
    Engine(#[from] DemError),
    /// A stage reached its step limit with no stop condition met.
    #[error(
        "stage `{stage}` ran its max_steps = {max_steps} without meeting a stop condition (last e = {e:.4}, σ_zz = {sigma_zz_pa:.4e} Pa, mean stress = {sigma_mean_pa:.4e} Pa; targets: {targets})"
    )]
    StageLimit {
        /// The stage.
        stage: String,
        /// Its limit.
        max_steps: u64,
        /// Void ratio at the limit.
        e: f64,
        /// σ_zz at the limit.
        sigma_zz_pa: f64,
        /// Mean stress at the limit.
        sigma_mean_pa: f64,
        /// The stop conditions, relative stresses resolved to pascals.
        targets: String,
    },
    /// A stress-holding axis started from a stress it cannot hold.
    #[error(
        "stage `{stage}`: axes[{axis}] holds the stress reached before the stage, {stress_pa:.4e} Pa; expected a compressive (positive) stress"
    )]
    HoldStress {
        /// The stage.
        stage: String,
        /// The axis (0, 1, 2 for x, y, z).
        axis: usize,
        /// Its normal stress at the stage's start.
        stress_pa: f64,
    },
    /// A stop condition relative to the stage's starting stress has no compressive stress to scale.
    #[error(
        "stage `{stage}`: a stop condition is relative to the {measure:?} stress at the stage's start, {stress_pa:.4e} Pa; expected a compressive (positive) stress"
    )]
    Reference {
        /// The stage.
        stage: String,
        /// The stress measure.
        measure: StressMeasure,
        /// Its value at the stage's start.
        stress_pa: f64,
    },
    /// A chemical ramp cannot start from the intra-cluster law in force.
    #[error(
        "stage `{stage}`: chemical ramp from δ0 = {from} to {to}: expected a positive starting δ0 of a hysteretic intra-cluster law (the dual-porosity model)"
    )]
    Ramp {
        /// The stage.
        stage: String,
        /// δ0 at the stage's start.
        from: f64,
        /// The target.
        to: f64,
    },
    /// The progress callback asked to stop.
    #[error("run cancelled at stage `{0}`")]
    Cancelled(String),
    /// Writing an output file failed.
    #[error("writing {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
}

/// What the progress callback returns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flow {
    /// Go on.
    Continue,
    /// Stop the run with [`ProtocolError::Cancelled`].
    Cancel,
}

fn stress_of(record: &CurveRecord, measure: StressMeasure) -> f64 {
    match measure {
        StressMeasure::Mean => record.sigma_mean_pa,
        StressMeasure::Xx => record.sigma_xx_pa,
        StressMeasure::Yy => record.sigma_yy_pa,
        StressMeasure::Zz => record.sigma_zz_pa,
    }
}

/// Whether `cond` holds for `now`, given the stage's first record `start`,
/// its step count and the steps its chemical ramp has been at its target.
fn holds(
    cond: &StopCondition,
    start: &CurveRecord,
    now: &CurveRecord,
    steps: u64,
    settled_steps: Option<u64>,
) -> bool {
    match *cond {
        StopCondition::VoidRatioAtMost(e) => now.e <= e,
        StopCondition::VoidRatioAtLeast(e) => now.e >= e,
        StopCondition::StressAtLeast { measure, pa } => stress_of(now, measure) >= pa,
        StopCondition::StressAtMost { measure, pa } => stress_of(now, measure) <= pa,
        StopCondition::StressFactorAtLeast { measure, factor } => {
            stress_of(now, measure) >= factor * stress_of(start, measure)
        }
        StopCondition::StressFactorAtMost { measure, factor } => {
            stress_of(now, measure) <= factor * stress_of(start, measure)
        }
        StopCondition::Steps(n) => steps >= n,
        StopCondition::KineticOverElasticAtMost(r) => now.ke_over_ue <= r,
        StopCondition::Delta0ReachedAndKineticOverElasticAtMost(r) => {
            settled_steps.is_some() && now.ke_over_ue <= r
        }
        StopCondition::Delta0ReachedForSteps(n) => settled_steps.is_some_and(|s| s >= n),
    }
}

/// The condition as a target, relative stresses resolved against `start`.
fn describe(cond: &StopCondition, start: &CurveRecord) -> String {
    match *cond {
        StopCondition::StressFactorAtLeast { measure, factor } => {
            let s0 = stress_of(start, measure);
            format!(
                "{measure:?} stress ≥ {factor} × {s0:.4e} = {:.4e} Pa",
                factor * s0
            )
        }
        StopCondition::StressFactorAtMost { measure, factor } => {
            let s0 = stress_of(start, measure);
            format!(
                "{measure:?} stress ≤ {factor} × {s0:.4e} = {:.4e} Pa",
                factor * s0
            )
        }
        other => format!("{other:?}"),
    }
}

/// Fraction of the way from `start` to the condition, in [0, 1] (stresses on a log scale).
fn fraction(
    cond: &StopCondition,
    start: &CurveRecord,
    now: &CurveRecord,
    steps: u64,
    stage: &Stage,
) -> f64 {
    let (max_steps, ramp) = (stage.max_steps, stage.chemical);
    let linear = |from: f64, to: f64, at: f64| {
        if to != from {
            (at - from) / (to - from)
        } else {
            1.0
        }
    };
    let log = |from: f64, to: f64, at: f64| {
        if from > 0.0 && to > 0.0 && at > 0.0 {
            linear(from.ln(), to.ln(), at.ln())
        } else {
            0.0
        }
    };
    let f = match *cond {
        StopCondition::VoidRatioAtMost(e) | StopCondition::VoidRatioAtLeast(e) => {
            linear(start.e, e, now.e)
        }
        StopCondition::StressAtLeast { measure, pa }
        | StopCondition::StressAtMost { measure, pa } => {
            log(stress_of(start, measure), pa, stress_of(now, measure))
        }
        StopCondition::StressFactorAtLeast { measure, factor }
        | StopCondition::StressFactorAtMost { measure, factor } => {
            let s0 = stress_of(start, measure);
            log(s0, factor * s0, stress_of(now, measure))
        }
        StopCondition::Steps(n) => steps as f64 / n as f64,
        StopCondition::KineticOverElasticAtMost(_) => steps as f64 / max_steps as f64,
        StopCondition::Delta0ReachedAndKineticOverElasticAtMost(_)
        | StopCondition::Delta0ReachedForSteps(_) => match ramp {
            Some(r) => log(start.delta0, r.target_delta0, now.delta0),
            None => 0.0,
        },
    };
    f.clamp(0.0, 1.0)
}

fn axis_stress(record: &CurveRecord, axis: usize) -> f64 {
    [record.sigma_xx_pa, record.sigma_yy_pa, record.sigma_zz_pa][axis]
}

/// The engine's control of `axis` for `drive`, given the records before the
/// stage (`start` if there are none), the side's length at the stage's
/// start and the time step (a held stress becomes a servo on its mean).
fn control(
    drive: AxisDrive,
    axis: usize,
    (before, start): (&[CurveRecord], &CurveRecord),
    (length, dt): (f64, f64),
    stage: &str,
) -> Result<AxisControl, ProtocolError> {
    Ok(match drive {
        AxisDrive::Fixed => AxisControl::Fixed,
        AxisDrive::StrainPerStep(e) => AxisControl::StrainPerStep(e),
        AxisDrive::EngineeringStrainPerStep(e) => AxisControl::LengthPerStep(e * length),
        AxisDrive::StressServo { target_pa, gain } => AxisControl::StressServo { target_pa, gain },
        AxisDrive::HoldStress {
            strain_per_step,
            records,
        } => {
            let window = &before[before.len().saturating_sub(records)..];
            let target_pa = if window.is_empty() {
                axis_stress(start, axis)
            } else {
                window.iter().map(|r| axis_stress(r, axis)).sum::<f64>() / window.len() as f64
            };
            if target_pa.is_nan() || target_pa <= 0.0 {
                return Err(ProtocolError::HoldStress {
                    stage: stage.into(),
                    axis,
                    stress_pa: target_pa,
                });
            }
            // The engine's servo strains by gain·(σ − σ̄)·dt per step.
            AxisControl::StressServo {
                target_pa,
                gain: strain_per_step / (target_pa * dt),
            }
        }
    })
}

/// The adaptive rate of a stage and its current strain per step: the
/// stage's `StrainPerStep` axes scaled so that the fastest runs at `rate`.
struct AdaptiveState {
    settings: AdaptiveRate,
    rate: f64,
    fastest: f64,
}

impl AdaptiveState {
    /// Starts at the stage's own fastest rate, clamped to the bounds.
    fn new(stage: &Stage) -> Option<Self> {
        let settings = stage.adaptive_rate?;
        let fastest = stage
            .axes
            .iter()
            .map(|a| match a {
                AxisDrive::StrainPerStep(r) => r.abs(),
                _ => 0.0,
            })
            .fold(0.0, f64::max);
        let rate = fastest.clamp(settings.min_strain_per_step, settings.max_strain_per_step);
        Some(Self {
            settings,
            rate,
            fastest,
        })
    }

    /// Sets every `StrainPerStep` axis of `stage` at the current rate.
    fn apply(&self, sim: &mut Simulation<ContactLaws>, stage: &Stage) -> Result<(), DemError> {
        for (axis, drive) in stage.axes.iter().enumerate() {
            if let AxisDrive::StrainPerStep(r) = *drive {
                sim.set_control(
                    axis,
                    AxisControl::StrainPerStep(r * self.rate / self.fastest),
                )?;
            }
        }
        Ok(())
    }

    /// The rate for the next records after `now`.
    fn update(&mut self, now: &CurveRecord) {
        self.rate = self.settings.next(
            self.rate,
            now.sigma_mean_pa,
            now.inertia_number,
            now.ke_over_ue,
        );
    }
}

/// Sets δ0 of every intra-cluster law. In place, without the copy that
/// `ContactLaws::set_intra_cluster_penetration_depth_max` makes to stay
/// unchanged on an error: this runs every step, and [`check_ramp`] has
/// checked the laws and both ends of the ramp.
fn set_intra_cluster_delta0(laws: &mut ContactLaws, delta0: f64) -> Result<(), LawError> {
    for (_, intra, law) in laws.iter_mut() {
        if intra {
            law.set_penetration_depth_max(delta0)?;
        }
    }
    Ok(())
}

/// Checks that `ramp` can run on `laws`: hysteretic intra-cluster laws (the
/// target is accepted by all of them) and a positive δ0 to grow or shrink.
fn check_ramp(laws: &ContactLaws, ramp: &ChemicalRamp, stage: &str) -> Result<(), ProtocolError> {
    let from = intra_cluster_delta0(laws);
    let mut trial = laws.clone();
    if from.is_nan()
        || from <= 0.0
        || trial
            .set_intra_cluster_penetration_depth_max(ramp.target_delta0)
            .is_err()
    {
        return Err(ProtocolError::Ramp {
            stage: stage.into(),
            from,
            to: ramp.target_delta0,
        });
    }
    Ok(())
}

/// Runs `steps` steps, moving δ0 one ramp step before each; returns δ0.
fn advance(
    sim: &mut Simulation<ContactLaws>,
    ramp: Option<&ChemicalRamp>,
    mut delta0: f64,
    steps: u64,
) -> Result<f64, ProtocolError> {
    let Some(ramp) = ramp else {
        sim.run(steps)?;
        return Ok(delta0);
    };
    for _ in 0..steps {
        if delta0 != ramp.target_delta0 {
            delta0 = ramp.next(delta0);
            set_intra_cluster_delta0(sim.laws_mut(), delta0)?;
        }
        sim.step()?;
    }
    Ok(delta0)
}

fn io_error(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> ProtocolError + '_ {
    move |source| ProtocolError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// Runs `job`; `progress` is called at every sampling point and may cancel.
pub fn run(
    job: &ProtocolJob,
    options: &RunOptions,
    progress: &mut dyn FnMut(&Progress) -> Flow,
) -> Result<RunOutput, ProtocolError> {
    let started = Instant::now();
    job.protocol.validate()?;
    let laws = contact_laws(&job.parameters)?;
    let dt = time_step(&job.parameters)?;
    let sample = assemble(&job.parameters, &job.sample, job.seed, options.threads)?;
    let assembly_wall_time_s = started.elapsed().as_secs_f64();
    let n = sample.particles.len();
    let mean_radius = sample.particles.radius.iter().sum::<f64>() / n as f64;
    let mut settings = Settings::new(dt, SKIN_OVER_RADIUS * mean_radius);
    settings.threads = options.threads;
    let domain = Domain::Periodic(PeriodicBox::new(
        Vec3::zeros(),
        Vec3::repeat(sample.box_length),
    )?);
    let mut sim = Simulation::new(sample.particles.clone(), laws, domain, settings)?;
    seed_bonds(&mut sim, &sample.bonds);
    run_stages(
        &mut sim,
        &sample,
        &job.protocol,
        options,
        progress,
        (started, assembly_wall_time_s),
    )
}

/// Runs the stages of `protocol` on a simulation set up with its sample
/// (`sample` describes its aggregates), writing stage files where
/// `options` asks; `started` is when the run began and how long assembling
/// the sample took [s].
pub(crate) fn run_stages(
    sim: &mut Simulation<ContactLaws>,
    sample: &crate::sample::assemble::Sample,
    protocol: &Protocol,
    options: &RunOptions,
    progress: &mut dyn FnMut(&Progress) -> Flow,
    (started, assembly_wall_time_s): (Instant, f64),
) -> Result<RunOutput, ProtocolError> {
    protocol.validate()?;
    if let Some(dir) = &options.output_dir {
        std::fs::create_dir_all(dir).map_err(io_error(dir))?;
    }
    let n = sim.particles().len();
    let mut curve = Curve::default();
    let mut diagnostics = Diagnostics {
        wall_time_s: 0.0,
        assembly_wall_time_s,
        particles: n,
        particle_steps: 0,
        warnings: Vec::new(),
        stages: Vec::new(),
    };
    let stage_count = protocol.stages.len();
    for (index, stage) in protocol.stages.iter().enumerate() {
        let summary = run_stage(
            sim,
            sample,
            protocol,
            stage,
            index,
            stage_count,
            &mut curve,
            progress,
        )?;
        quasi_static_warnings(protocol, &summary, &mut diagnostics.warnings);
        diagnostics.particle_steps += summary.steps * n as u64;
        diagnostics.stages.push(summary);
        if let Some(dir) = &options.output_dir {
            write_stage_files(sim, dir, index, &stage.name)?;
        }
    }
    diagnostics
        .warnings
        .extend(curve.meaningless_record_warnings());
    diagnostics.wall_time_s = started.elapsed().as_secs_f64();
    Ok(RunOutput { curve, diagnostics })
}

#[allow(clippy::too_many_arguments)]
fn run_stage(
    sim: &mut Simulation<ContactLaws>,
    sample: &crate::sample::assemble::Sample,
    protocol: &Protocol,
    stage: &Stage,
    index: usize,
    stage_count: usize,
    curve: &mut Curve,
    progress: &mut dyn FnMut(&Progress) -> Flow,
) -> Result<StageSummary, ProtocolError> {
    let stage_started = Instant::now();
    let start = record(sim, sample, &stage.name);
    let dt = sim.settings().dt;
    let lengths = sim
        .domain()
        .periodic_box()
        .map(|b| b.lengths)
        .unwrap_or_default();
    for (axis, drive) in stage.axes.iter().enumerate() {
        let history = (curve.records.as_slice(), &start);
        let drive = control(*drive, axis, history, (lengths[axis], dt), &stage.name)?;
        sim.set_control(axis, drive)?;
    }
    if let Some(ramp) = &stage.chemical {
        check_ramp(sim.laws(), ramp, &stage.name)?;
    }
    let mut adaptive = AdaptiveState::new(stage);
    if let Some(a) = &adaptive {
        a.apply(sim, stage)?;
    }
    for cond in &stage.until {
        if let StopCondition::StressFactorAtLeast { measure, .. }
        | StopCondition::StressFactorAtMost { measure, .. } = *cond
        {
            let stress_pa = stress_of(&start, measure);
            if stress_pa.is_nan() || stress_pa <= 0.0 {
                return Err(ProtocolError::Reference {
                    stage: stage.name.clone(),
                    measure,
                    stress_pa,
                });
            }
        }
    }
    let mut delta0 = start.delta0;
    // Steps of the stage when its ramp reached the target (at a record).
    let mut reached_at = None;
    let (mut max_ke_over_ue, mut max_inertia_number) = (0.0f64, 0.0f64);
    let mut steps = 0;
    loop {
        let chunk = protocol.sample_every.min(stage.max_steps - steps);
        delta0 = advance(sim, stage.chemical.as_ref(), delta0, chunk)?;
        steps += chunk;
        if stage
            .chemical
            .is_some_and(|ramp| delta0 == ramp.target_delta0)
        {
            reached_at.get_or_insert(steps);
        }
        let settled_steps = reached_at.map(|at| steps - at);
        let now = record(sim, sample, &stage.name);
        // The limits concern a loaded packing: a gas or a box opened past
        // the last contact has no elastic energy to compare with.
        if stage.quasi_static && now.sigma_mean_pa > 0.0 {
            max_ke_over_ue = max_ke_over_ue.max(now.ke_over_ue);
            max_inertia_number = max_inertia_number.max(now.inertia_number);
        }
        let stopped_by = stage
            .until
            .iter()
            .find(|c| holds(c, &start, &now, steps, settled_steps))
            .copied();
        let stage_fraction = stage
            .until
            .iter()
            .map(|c| fraction(c, &start, &now, steps, stage))
            .fold(0.0, f64::max);
        let flow = progress(&Progress {
            stage_index: index,
            stage_count,
            record: &now,
            stage_fraction,
            stage_wall_s: stage_started.elapsed().as_secs_f64(),
        });
        let (e, sigma_zz_pa, sigma_mean_pa) = (now.e, now.sigma_zz_pa, now.sigma_mean_pa);
        curve.records.push(now);
        if flow == Flow::Cancel {
            return Err(ProtocolError::Cancelled(stage.name.clone()));
        }
        if let Some(stopped_by) = stopped_by {
            return Ok(StageSummary {
                name: stage.name.clone(),
                steps,
                stopped_by,
                wall_time_s: stage_started.elapsed().as_secs_f64(),
                max_ke_over_ue,
                max_inertia_number,
            });
        }
        if let Some(a) = &mut adaptive {
            a.update(curve.records.last().expect("just pushed"));
            a.apply(sim, stage)?;
        }
        if steps >= stage.max_steps {
            return Err(ProtocolError::StageLimit {
                stage: stage.name.clone(),
                max_steps: stage.max_steps,
                e,
                sigma_zz_pa,
                sigma_mean_pa,
                targets: stage
                    .until
                    .iter()
                    .map(|c| describe(c, &start))
                    .collect::<Vec<_>>()
                    .join(", "),
            });
        }
    }
}

fn quasi_static_warnings(protocol: &Protocol, s: &StageSummary, warnings: &mut Vec<String>) {
    let limits = protocol.limits;
    if s.max_ke_over_ue > limits.kinetic_over_elastic_max {
        warnings.push(format!(
            "stage `{}`: K/U reached {:.3e}, above the quasi-static limit {:.0e}",
            s.name, s.max_ke_over_ue, limits.kinetic_over_elastic_max
        ));
    }
    if s.max_inertia_number > limits.inertia_number_max {
        warnings.push(format!(
            "stage `{}`: inertia number reached {:.3e}, above the quasi-static limit {:.0e}",
            s.name, s.max_inertia_number, limits.inertia_number_max
        ));
    }
}

/// VTK particles and box, and a restart state, named `<index>_<stage>`.
fn write_stage_files(
    sim: &Simulation<ContactLaws>,
    dir: &std::path::Path,
    index: usize,
    name: &str,
) -> Result<(), ProtocolError> {
    let stem = format!("{index}_{name}");
    crate::io::vtk::write_particles(sim.particles(), &dir.join(format!("particles_{stem}.vtp")))?;
    if let Some(b) = sim.domain().periodic_box() {
        crate::io::vtk::write_box(b, &dir.join(format!("box_{stem}.vtp")))?;
    }
    crate::io::restart::write_state(sim.state(), &dir.join(format!("restart_{stem}.json")))?;
    Ok(())
}
