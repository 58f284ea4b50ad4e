//! The simulation: state, one velocity-Verlet step in MercuryDPM's order
//! (mercurydpm-algorithms §0.7), box control and neighbour-list upkeep.

use crate::Vec3;
use crate::contact::ContactLaws;
use crate::cpu::with_best_features;
use crate::domain::{AxisControl, Domain};
use crate::error::{DemError, require};
use crate::forces::{
    Incidence, PairConstants, PairInputs, PairOutput, PairTorques, image_offsets, pair_constants,
};
use crate::law::ContactModel;
use crate::neighbour::{NeighbourList, Scratch, carry_over};
use crate::pair_loop::{self, PairSlices};
use crate::parallel::{PAIR_CHUNK, PARTICLE_CHUNK, map_chunks};
use crate::particles::Particles;
use crate::settings::Settings;
use nalgebra::Matrix3;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Everything a run needs to continue bit for bit, except the contact laws.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct State {
    pub(crate) particles: Particles,
    pub(crate) domain: Domain,
    pub(crate) controls: [AxisControl; 3],
    pub(crate) settings: Settings,
    pub(crate) step: u64,
    pub(crate) time: f64,
    pub(crate) neighbours: NeighbourList,
    /// Pair results of the last force evaluation, aligned with the list.
    pub(crate) outputs: Vec<PairOutput>,
    /// Strain applied to each box side in the last step.
    pub(crate) last_strain: [f64; 3],
    /// Contact stress of the last force evaluation, kept while a servo runs.
    pub(crate) contact_stress: Matrix3<f64>,
}

/// A DEM simulation of spheres with contact laws `L`.
pub struct Simulation<L = ContactLaws> {
    pub(crate) laws: L,
    pub(crate) state: State,
    /// Shared so that a run can execute on one of its workers (see [`Simulation::run`]).
    pool: Option<Arc<rayon::ThreadPool>>,
    incidence: Incidence,
    /// Per-pair constants, aligned with the list.
    pub(crate) constants: Vec<PairConstants>,
    /// Per-pair torque slots of the parallel force pass.
    torques: Vec<PairTorques>,
    inv_mass: Vec<f64>,
    inv_inertia: Vec<f64>,
    /// Particles were edited: refresh derived data and rebuild the list.
    stale: bool,
    /// Buffers reused by list rebuilds.
    scratch: Scratch,
    /// The pair results' second buffer, reused by list rebuilds.
    spare_outputs: Vec<PairOutput>,
}

/// An affine remap x_a ← c_a + (x_a − c_a) f_a of the axes with `f_a ≠ 1`.
#[derive(Clone, Copy)]
struct Remap {
    centre: Vec3,
    factor: Vec3,
}

impl Remap {
    /// Remaps `x`; sides that keep their length are left bit for bit.
    #[inline]
    fn apply(&self, x: &mut Vec3) {
        for ((x, c), f) in x.iter_mut().zip(self.centre.iter()).zip(self.factor.iter()) {
            if *f != 1.0 {
                *x = c + (*x - c) * f;
            }
        }
    }
}

/// How to measure displacements since the list was built.
#[derive(Clone, Copy)]
enum Frame {
    /// In box fractions: displacement = (s − s⁰) ∘ L.
    Box {
        lower: Vec3,
        lengths: Vec3,
        inv: Vec3,
    },
    /// In metres.
    Open,
}

/// A first pass over the particles: half-kick and drift, box remap and
/// the displacement measure, each where it applies.
struct FirstPass<'a> {
    kick_drift: bool,
    remap: Option<Remap>,
    frame: Frame,
    /// Measure displacements (only in the pass that leaves positions final).
    measure: bool,
    dt: f64,
    /// Positions at the list build.
    reference: &'a [Vec3],
}

impl<'a> FirstPass<'a> {
    /// The pass in the current box of `domain`, time step `dt`, displacements
    /// from the build positions of `neighbours`.
    fn new(
        domain: &Domain,
        dt: f64,
        neighbours: &'a NeighbourList,
        kick_drift: bool,
        remap: Option<Remap>,
    ) -> Self {
        let frame = match domain {
            Domain::Periodic(b) => Frame::Box {
                lower: b.lower,
                lengths: b.lengths,
                inv: b.lengths.map(|l| 1.0 / l),
            },
            Domain::Open => Frame::Open,
        };
        Self {
            kick_drift,
            remap,
            frame,
            measure: remap.is_some() || matches!(frame, Frame::Open),
            dt,
            reference: neighbours.reference(),
        }
    }

    /// The pass over the particles from index `start` (positions, velocities
    /// and angular velocities; their forces, torques, inverse masses and
    /// inertias); returns the largest squared displacement, 0 if not measured.
    /// Inlined, so that it is compiled with its caller's instruction set.
    #[inline(always)]
    fn chunk(
        &self,
        start: usize,
        (x, v, w): (&mut [Vec3], &mut [Vec3], &mut [Vec3]),
        (force, torque): (&[Vec3], &[Vec3]),
        (inv_mass, inv_inertia): (&[f64], &[f64]),
    ) -> f64 {
        let (dt, half) = (self.dt, 0.5 * self.dt);
        if self.kick_drift {
            let per_particle = x.iter_mut().zip(v.iter_mut()).zip(w.iter_mut());
            let inputs = force.iter().zip(torque);
            let inverses = inv_mass.iter().zip(inv_inertia);
            for (((x, v), w), ((f, t), (&im, &ii))) in per_particle.zip(inputs.zip(inverses)) {
                if im != 0.0 {
                    *v += f * (im * half);
                    *x += *v * dt;
                    *w += t * (ii * half);
                }
            }
        }
        if let Some(r) = self.remap {
            x.iter_mut().for_each(|x| r.apply(x));
        }
        if !self.measure {
            return 0.0;
        }
        let end = (start + x.len()).min(self.reference.len());
        let refs = self.reference.get(start..end).unwrap_or(&[]);
        match self.frame {
            Frame::Box {
                lower,
                lengths,
                inv,
            } => max_displacement_sq(x, refs, |x, r| {
                ((x - lower).component_mul(&inv) - r).component_mul(&lengths)
            }),
            Frame::Open => max_displacement_sq(x, refs, |x, r| x - r),
        }
    }
}

impl<L: ContactModel> Simulation<L> {
    /// A simulation of `particles` under `laws` in `domain`; evaluates the
    /// forces once so that the first step starts from them (MercuryDPM, §0.7).
    pub fn new(
        particles: Particles,
        laws: L,
        domain: Domain,
        settings: Settings,
    ) -> Result<Self, DemError> {
        let state = State {
            particles,
            domain,
            controls: [AxisControl::Fixed; 3],
            settings,
            step: 0,
            time: 0.0,
            neighbours: NeighbourList::default(),
            outputs: Vec::new(),
            last_strain: [0.0; 3],
            contact_stress: Matrix3::zeros(),
        };
        let mut sim = Self::from_state(state, laws)?;
        sim.rebuild()?;
        sim.pair_forces();
        sim.particle_pass(false, None);
        Ok(sim)
    }

    /// Continues from a saved state, exactly where it stopped.
    pub fn from_state(state: State, laws: L) -> Result<Self, DemError> {
        state.particles.validate()?;
        state.settings.validate()?;
        for (a, c) in state.controls.iter().enumerate() {
            c.validate(a)?;
        }
        require(
            || "state.outputs.len()".into(),
            state.outputs.len(),
            "one per listed pair",
            |&l| l == state.neighbours.pairs().len(),
        )?;
        let mut sim = Self {
            laws,
            pool: build_pool(state.settings.threads)?,
            incidence: Incidence::default(),
            constants: Vec::new(),
            torques: Vec::new(),
            inv_mass: Vec::new(),
            inv_inertia: Vec::new(),
            stale: false,
            scratch: Scratch::default(),
            spare_outputs: Vec::new(),
            state,
        };
        sim.refresh_derived();
        sim.refresh_pair_data();
        Ok(sim)
    }

    /// Advances one time step.
    pub fn step(&mut self) -> Result<(), DemError> {
        self.run(1)
    }

    /// Advances `steps` time steps. Without a servo the pass that ends one
    /// step also makes the next step's first half-kick and drift: the same
    /// operations per particle, one meeting of the threads less per step.
    /// On several threads the loop runs on a worker of the pool, so each
    /// parallel pass is split among workers that are awake, not handed from
    /// a waiting caller to workers it must wake.
    pub fn run(&mut self, steps: u64) -> Result<(), DemError> {
        let steps_in_order = |sim: &mut Self| {
            let mut advanced = None;
            for k in 0..steps {
                advanced = sim.step_fusing(advanced, k + 1 < steps)?;
            }
            Ok(())
        };
        match self.pool.clone() {
            Some(pool) => pool.install(|| steps_in_order(self)),
            None => steps_in_order(self),
        }
    }

    /// One step. `advanced` is the displacement measure of this step's first
    /// pass if the previous step already made it. With `fuse_next` and no
    /// servo, the pass that ends this step also makes the next step's first
    /// pass (box deformed first) and returns its measure.
    fn step_fusing(
        &mut self,
        advanced: Option<f64>,
        fuse_next: bool,
    ) -> Result<Option<f64>, DemError> {
        if self.stale {
            self.state.particles.validate()?;
            self.refresh_derived();
        }
        let servo = self.state.controls.iter().any(AxisControl::needs_stress);
        let max_disp_sq = match advanced {
            Some(measured) => measured,
            None if servo => {
                self.advance(true, None);
                let remap = self.deform_box();
                self.advance(false, remap)
            }
            None => {
                let remap = self.deform_box();
                self.advance(true, remap)
            }
        };
        if max_disp_sq.is_nan() {
            return Err(self.divergence());
        }
        let lengths = self.lengths().unwrap_or(Vec3::repeat(1.0));
        if self.stale || !self.state.neighbours.is_valid(max_disp_sq.sqrt(), lengths) {
            self.rebuild()?;
        }
        self.pair_forces();
        let next = (fuse_next && !servo).then(|| self.deform_box());
        let next_disp_sq = self.particle_pass(true, next);
        if servo {
            self.state.contact_stress = self.contact_stress_sum();
        }
        self.state.time += self.state.settings.dt;
        self.state.step += 1;
        Ok(next_disp_sq)
    }

    /// The particles.
    pub fn particles(&self) -> &Particles {
        &self.state.particles
    }

    /// The particles, for editing between steps (any field, also adding
    /// particles at the end); the neighbour list is rebuilt at the next step.
    /// Contact histories are keyed by index: to remove particles, build a new
    /// simulation.
    pub fn particles_mut(&mut self) -> &mut Particles {
        self.stale = true;
        &mut self.state.particles
    }

    /// The external forces, for setting between steps without a list rebuild.
    pub fn external_force_mut(&mut self) -> &mut [Vec3] {
        &mut self.state.particles.external_force
    }

    /// The velocities, for setting between steps without a list rebuild.
    pub fn velocity_mut(&mut self) -> &mut [Vec3] {
        &mut self.state.particles.velocity
    }

    /// The contact laws.
    pub fn laws(&self) -> &L {
        &self.laws
    }

    /// The contact laws, for changing them between steps (e.g. a δ* ramp).
    pub fn laws_mut(&mut self) -> &mut L {
        &mut self.laws
    }

    /// The domain.
    pub fn domain(&self) -> &Domain {
        &self.state.domain
    }

    /// The controls of the box sides x, y, z.
    pub fn controls(&self) -> &[AxisControl; 3] {
        &self.state.controls
    }

    /// Sets the control of box side `axis` (0, 1, 2 for x, y, z) from the next step on.
    pub fn set_control(&mut self, axis: usize, control: AxisControl) -> Result<(), DemError> {
        require(|| "axis".into(), axis, "0, 1 or 2", |&a| a < 3)?;
        control.validate(axis)?;
        if control != AxisControl::Fixed && self.state.domain.periodic_box().is_none() {
            return Err(DemError::Invalid {
                field: format!("controls[{axis}]"),
                expected: "Fixed in open space (there is no box to deform)",
                got: format!("{control:?}"),
            });
        }
        self.state.controls[axis] = control;
        if control.needs_stress() {
            self.state.contact_stress = self.contact_stress_sum();
        }
        Ok(())
    }

    /// The settings.
    pub fn settings(&self) -> &Settings {
        &self.state.settings
    }

    /// Replaces the settings from the next step on.
    pub fn set_settings(&mut self, settings: Settings) -> Result<(), DemError> {
        settings.validate()?;
        if settings.threads != self.state.settings.threads {
            self.pool = build_pool(settings.threads)?;
        }
        if settings.skin != self.state.settings.skin {
            self.stale = true;
        }
        self.state.settings = settings;
        Ok(())
    }

    /// Steps done.
    pub fn step_count(&self) -> u64 {
        self.state.step
    }

    /// Simulated time [s], accumulated as Σ dt.
    pub fn time(&self) -> f64 {
        self.state.time
    }

    /// The neighbour list with its contact histories.
    pub fn neighbours(&self) -> &NeighbourList {
        &self.state.neighbours
    }

    /// The complete state (write it with `io::restart`).
    pub fn state(&self) -> &State {
        &self.state
    }

    /// Box sides, if periodic.
    pub(crate) fn lengths(&self) -> Option<Vec3> {
        self.state.domain.periodic_box().map(|b| b.lengths)
    }

    /// The pair kernel's view of the particles.
    pub(crate) fn pair_inputs(&self) -> PairInputs<'_> {
        pair_inputs(
            &self.state.particles,
            &self.state.domain,
            self.state.settings.dt,
        )
    }

    /// Σ_c f ⊗ l over the contacts of the last evaluation, unnormalised.
    pub(crate) fn contact_stress_sum(&self) -> Matrix3<f64> {
        let input = self.pair_inputs();
        let pairs = self.state.neighbours.pairs();
        let chunks: Vec<_> = pairs
            .chunks(PAIR_CHUNK)
            .zip(self.state.outputs.chunks(PAIR_CHUNK))
            .collect();
        let partial = map_chunks(self.pool.as_deref(), chunks, |(pairs, outputs)| {
            let mut s = Matrix3::zeros();
            for (pair, out) in pairs.iter().zip(outputs) {
                if out.in_contact {
                    s += out.force * input.branch(pair).transpose();
                }
            }
            s
        });
        partial.into_iter().fold(Matrix3::zeros(), |a, b| a + b)
    }

    /// Σ m v⊗v − (Σ m v)⊗(Σ m v)/Σ m, unnormalised (mean flow removed).
    pub(crate) fn kinetic_stress_sum(&self) -> Matrix3<f64> {
        let p = &self.state.particles;
        let mut s = Matrix3::zeros();
        let mut momentum = Vec3::zeros();
        let mut mass = 0.0;
        for k in 0..p.len() {
            s += p.velocity[k] * p.velocity[k].transpose() * p.mass[k];
            momentum += p.velocity[k] * p.mass[k];
            mass += p.mass[k];
        }
        if mass > 0.0 {
            s -= momentum * momentum.transpose() / mass;
        }
        s
    }

    /// Applies the axis controls to the box and returns the matching remap.
    fn deform_box(&mut self) -> Option<Remap> {
        let b = *self.state.domain.periodic_box()?;
        let dt = self.state.settings.dt;
        let stress = if self.state.controls.iter().any(AxisControl::needs_stress) {
            (self.state.contact_stress + self.kinetic_stress_sum()) / b.volume()
        } else {
            Matrix3::zeros()
        };
        let mut strain = [0.0; 3];
        for a in 0..3 {
            strain[a] = self.state.controls[a].strain(b.lengths[a], stress[(a, a)], dt);
        }
        self.state.last_strain = strain;
        let Domain::Periodic(bx) = &mut self.state.domain else {
            unreachable!("checked above")
        };
        bx.deform(strain);
        Some(Remap {
            centre: b.centre(),
            factor: Vec3::new(1.0 + strain[0], 1.0 + strain[1], 1.0 + strain[2]),
        })
    }

    /// First half-kick and drift (if `kick_drift`), the box remap (if any),
    /// and the largest squared non-affine displacement since the list build
    /// (measured only in the pass that leaves positions final).
    fn advance(&mut self, kick_drift: bool, remap: Option<Remap>) -> f64 {
        let (domain, dt, neighbours) = (
            &self.state.domain,
            self.state.settings.dt,
            &self.state.neighbours,
        );
        let first = FirstPass::new(domain, dt, neighbours, kick_drift, remap);
        let p = &mut self.state.particles;
        let (inv_mass, inv_inertia) = (&self.inv_mass, &self.inv_inertia);
        let (force, torque) = (&p.force, &p.torque);
        let chunks: Vec<_> = p
            .position
            .chunks_mut(PARTICLE_CHUNK)
            .zip(p.velocity.chunks_mut(PARTICLE_CHUNK))
            .zip(p.angular_velocity.chunks_mut(PARTICLE_CHUNK))
            .enumerate()
            .collect();
        let partial = map_chunks(self.pool.as_deref(), chunks, |(c, ((x, v), w))| {
            let range = c * PARTICLE_CHUNK..c * PARTICLE_CHUNK + x.len();
            let (f, t) = (&force[range.clone()], &torque[range.clone()]);
            let inverses = (&inv_mass[range.clone()], &inv_inertia[range.clone()]);
            with_best_features!(
                advance_avx2,
                first.chunk(range.start, (x, v, w), (f, t), inverses)
            )
        });
        partial.into_iter().fold(0.0, max_or_nan)
    }

    /// Pair forces; on one thread also their sums per particle.
    fn pair_forces(&mut self) {
        let settings = &self.state.settings;
        let p = &mut self.state.particles;
        // Contact sums: straight into force/torque on one thread, via per-pair slots on several.
        let mut contact_force = std::mem::take(&mut p.force);
        let mut contact_torque = std::mem::take(&mut p.torque);
        let input = pair_inputs(p, &self.state.domain, settings.dt);
        let constants = &self.constants;
        let (pairs, history) = self.state.neighbours.pairs_and_history_mut();
        let outputs = &mut self.state.outputs;
        let laws = &self.laws;
        match self.pool.as_deref() {
            None => {
                let data = PairSlices {
                    pairs,
                    constants,
                    history,
                    outputs,
                };
                pair_loop::summed(laws, &input, data, &mut contact_force, &mut contact_torque);
            }
            Some(pool) => {
                self.torques.resize(pairs.len(), [Vec3::zeros(); 2]);
                let chunks: Vec<_> = pairs
                    .chunks(PAIR_CHUNK)
                    .zip(constants.chunks(PAIR_CHUNK))
                    .zip(history.chunks_mut(PAIR_CHUNK))
                    .zip(outputs.chunks_mut(PAIR_CHUNK))
                    .zip(self.torques.chunks_mut(PAIR_CHUNK))
                    .collect();
                map_chunks(
                    Some(pool),
                    chunks,
                    |((((pairs, constants), history), outputs), torques)| {
                        let data = PairSlices {
                            pairs,
                            constants,
                            history,
                            outputs,
                        };
                        pair_loop::slotted(laws, &input, data, torques);
                    },
                );
            }
        }
        p.force = contact_force;
        p.torque = contact_torque;
    }

    /// Per particle: contact + external + gravity force and torque; with
    /// `kick`, the velocity damping and the second half-kick; with `next`
    /// (the next step's remap), that step's first pass too, returning its
    /// displacement measure.
    fn particle_pass(&mut self, kick: bool, next: Option<Option<Remap>>) -> Option<f64> {
        let settings = &self.state.settings;
        let (domain, neighbours) = (&self.state.domain, &self.state.neighbours);
        let first = next.map(|remap| FirstPass::new(domain, settings.dt, neighbours, true, remap));
        let p = &mut self.state.particles;
        // With slots, each particle first gathers its contact sums.
        let gather =
            self.pool
                .is_some()
                .then_some((&self.incidence, &self.state.outputs, &self.torques));
        let (inv_mass, inv_inertia) = (&self.inv_mass, &self.inv_inertia);
        let (external, mass) = (&p.external_force, &p.mass);
        let (gravity, damping, half) = (
            settings.gravity,
            settings.velocity_damping,
            0.5 * settings.dt,
        );
        let chunks: Vec<_> = p
            .force
            .chunks_mut(PARTICLE_CHUNK)
            .zip(p.torque.chunks_mut(PARTICLE_CHUNK))
            .zip(p.velocity.chunks_mut(PARTICLE_CHUNK))
            .zip(p.angular_velocity.chunks_mut(PARTICLE_CHUNK))
            .zip(p.position.chunks_mut(PARTICLE_CHUNK))
            .enumerate()
            .collect();
        let partial = map_chunks(
            self.pool.as_deref(),
            chunks,
            |(c, ((((f, t), v), w), x))| {
                with_best_features!(particle_pass_avx2, {
                    let range = c * PARTICLE_CHUNK..c * PARTICLE_CHUNK + f.len();
                    if let Some((incidence, outputs, torques)) = gather {
                        for ((f, t), g) in f.iter_mut().zip(t.iter_mut()).zip(range.clone()) {
                            (*f, *t) = incidence.gather(g, outputs, torques);
                        }
                    }
                    let per_particle = f
                        .iter_mut()
                        .zip(t.iter())
                        .zip(v.iter_mut())
                        .zip(w.iter_mut());
                    let masses = mass[range.clone()].iter().zip(&inv_mass[range.clone()]);
                    let inputs = external[range.clone()]
                        .iter()
                        .zip(masses.zip(&inv_inertia[range.clone()]));
                    for ((((f, t), v), w), (e, ((&m, &im), &ii))) in per_particle.zip(inputs) {
                        let free = im != 0.0;
                        *f = if free { *f + e + gravity * m } else { *f + e };
                        if kick && free {
                            if damping != 1.0 {
                                *v *= damping;
                            }
                            *v += *f * (im * half);
                            *w += t * (ii * half);
                        }
                    }
                    first.as_ref().map(|first| {
                        let inverses = (&inv_mass[range.clone()], &inv_inertia[range.clone()]);
                        first.chunk(range.start, (x, v, w), (f, t), inverses)
                    })
                })
            },
        );
        first.map(|_| partial.into_iter().flatten().fold(0.0, max_or_nan))
    }

    /// Rebuilds the neighbour list (keeping histories) and its incidence.
    fn rebuild(&mut self) -> Result<(), DemError> {
        let p = &mut self.state.particles;
        self.state.neighbours.rebuild(
            &mut p.position,
            &p.radius,
            &self.state.domain,
            self.state.settings.skin,
            self.pool.as_deref(),
            &mut self.scratch,
        )?;
        carry_over(
            &self.scratch.old_pairs,
            &self.state.outputs,
            self.state.neighbours.pairs(),
            &mut self.spare_outputs,
        );
        std::mem::swap(&mut self.state.outputs, &mut self.spare_outputs);
        self.refresh_pair_data();
        self.stale = false;
        Ok(())
    }

    /// The incidence and constants of the listed pairs.
    fn refresh_pair_data(&mut self) {
        let p = &self.state.particles;
        let pairs = self.state.neighbours.pairs();
        self.incidence.rebuild(pairs, p.len());
        pair_constants(
            pairs,
            &p.radius,
            &self.inv_mass,
            &p.species,
            &p.cluster,
            &mut self.constants,
        );
    }

    /// Inverse masses and inertias (0 for fixed particles).
    fn refresh_derived(&mut self) {
        let p = &self.state.particles;
        self.inv_mass = (0..p.len())
            .map(|k| if p.fixed[k] { 0.0 } else { 1.0 / p.mass[k] })
            .collect();
        self.inv_inertia = (0..p.len())
            .map(|k| if p.fixed[k] { 0.0 } else { 1.0 / p.inertia[k] })
            .collect();
    }

    /// The error for a run whose positions became non-finite.
    fn divergence(&self) -> DemError {
        let particle = self
            .state
            .particles
            .position
            .iter()
            .position(|x| !x.iter().all(|c| c.is_finite()))
            .unwrap_or(0);
        DemError::Diverged {
            particle,
            step: self.state.step,
        }
    }
}

/// The pair kernel's view of `p`.
fn pair_inputs<'a>(p: &'a Particles, domain: &Domain, dt: f64) -> PairInputs<'a> {
    PairInputs {
        position: &p.position,
        velocity: &p.velocity,
        angular_velocity: &p.angular_velocity,
        radius: &p.radius,
        offsets: image_offsets(
            domain
                .periodic_box()
                .map_or_else(Vec3::zeros, |b| b.lengths),
        ),
        dt,
    }
}

/// The largest squared displacement `displacement(x, reference)` of the
/// particles `x`; +∞ if some have no reference (added since the list build),
/// NaN if any is NaN (a diverged run).
#[inline]
fn max_displacement_sq(
    x: &[Vec3],
    reference: &[Vec3],
    displacement: impl Fn(&Vec3, &Vec3) -> Vec3,
) -> f64 {
    let unlisted = if reference.len() < x.len() {
        f64::INFINITY
    } else {
        0.0
    };
    x.iter().zip(reference).fold(unlisted, |max, (x, r)| {
        max_or_nan(max, displacement(x, r).norm_squared())
    })
}

/// The larger of two squared displacements; NaN if either is NaN (a diverged run).
fn max_or_nan(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// A pool of `threads` workers, or none for one thread.
fn build_pool(threads: usize) -> Result<Option<Arc<rayon::ThreadPool>>, DemError> {
    if threads <= 1 {
        return Ok(None);
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map(|pool| Some(Arc::new(pool)))
        .map_err(|e| DemError::Invalid {
            field: "settings.threads".into(),
            expected: "a thread count the system can start",
            got: format!("{threads} ({e})"),
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::{
        ContactLaw, Damping, HystereticNormal, HystereticParams, LinearNormal, SlidingFriction,
    };
    use crate::io::dense::read_packing;
    use crate::peers;

    /// The protocol's contact mix on the peers' dense packing: runs of 50
    /// particles along a Morton order share a cluster (hysteretic bonds with
    /// friction, first-order spring rotation), other contacts are linear;
    /// 300 steps of isotropic compression at 1e-5 per step.
    fn clustered(threads: usize) -> Simulation {
        let packing = read_packing(std::path::Path::new("tests/data/dense_N1000.txt")).unwrap();
        let mut particles = Particles::new();
        for (x, r) in packing.position.iter().zip(&packing.radius) {
            particles.push_sphere(*x, *r, peers::DENSITY, 0);
        }
        particles.sort_spatially(4.0 * packing.radius[0]);
        for (k, c) in particles.cluster.iter_mut().enumerate() {
            *c = (k / 50) as u32;
        }
        let damping = Damping::PerEffectiveMass(peers::NORMAL_DAMPING);
        let bond = HystereticNormal::new(HystereticParams {
            k1: peers::NORMAL_STIFFNESS,
            k2_max: 5.0 * peers::NORMAL_STIFFNESS,
            kc: 0.1 * peers::NORMAL_STIFFNESS,
            penetration_depth_max: 0.05,
            damping,
            constant_unloading_stiffness: false,
        })
        .unwrap();
        let friction =
            SlidingFriction::new(peers::TANGENTIAL_STIFFNESS, Damping::NONE, 0.3).unwrap();
        let laws = ContactLaws::clustered(
            ContactLaw::new(LinearNormal::new(peers::NORMAL_STIFFNESS, damping).unwrap()),
            ContactLaw::new(bond).with_sliding(friction),
        );
        // k2* = 5 k1 shortens the collision time by √5: a third of the peers' step.
        let settings = Settings {
            threads,
            ..Settings::new(peers::TIME_STEP / 3.0, peers::SKIN)
        };
        let domain = Domain::Periodic(packing.periodic_box);
        let mut sim = Simulation::new(particles, laws, domain, settings).unwrap();
        for axis in 0..3 {
            sim.set_control(axis, AxisControl::StrainPerStep(-1e-5))
                .unwrap();
        }
        sim.run(300).unwrap();
        sim
    }

    fn bits(v: &[Vec3]) -> Vec<u64> {
        v.iter()
            .flat_map(|x| x.iter().map(|c| c.to_bits()))
            .collect()
    }

    /// The AVX2 and the baseline compilation of the hot loops give the same
    /// bits (bonds, friction, linear contacts, list rebuilds under a
    /// shrinking box). On a CPU without AVX2 both runs take the baseline.
    #[test]
    fn the_avx2_and_baseline_loops_give_the_same_bits() {
        let fast = clustered(1);
        crate::cpu::BASELINE_ONLY.with(|b| b.set(true));
        #[cfg(target_arch = "x86_64")]
        assert!(!crate::cpu::avx2_available(), "the baseline is forced");
        let baseline = clustered(1);
        crate::cpu::BASELINE_ONLY.with(|b| b.set(false));
        assert!(baseline.neighbours().builds() > 1, "the list was rebuilt");
        let (p1, p2) = (fast.particles(), baseline.particles());
        assert_eq!(bits(&p1.position), bits(&p2.position));
        assert_eq!(bits(&p1.velocity), bits(&p2.velocity));
        assert_eq!(bits(&p1.angular_velocity), bits(&p2.angular_velocity));
        assert_eq!(fast.neighbours(), baseline.neighbours());
    }

    /// Bonds, friction and linear contacts give the same bits on one and two
    /// threads, and the lazily computed elastic energy is the contacts' sum.
    #[test]
    fn the_protocols_contact_mix_is_the_same_on_one_and_two_threads() {
        let (one, two) = (clustered(1), clustered(2));
        let h = one.neighbours().history();
        assert!(h.iter().any(|h| h.max_overlap > 0.0), "bonds were loaded");
        assert!(
            h.iter().any(|h| h.sliding_spring.norm() > 0.0),
            "friction acted"
        );
        let (p1, p2) = (one.particles(), two.particles());
        assert_eq!(bits(&p1.position), bits(&p2.position));
        assert_eq!(bits(&p1.velocity), bits(&p2.velocity));
        assert_eq!(bits(&p1.angular_velocity), bits(&p2.angular_velocity));
        let m = one.measures();
        assert_eq!(m, two.measures());
        assert!(m.elastic_energy > 0.0);
        let summed: f64 = one.contacts().map(|c| c.elastic_energy).sum();
        // Both add the same terms in pair order.
        assert_eq!(summed.to_bits(), m.elastic_energy.to_bits());
    }
}
