//! Particle storage: one array per property (structure of arrays), SI units.

use crate::Vec3;
use crate::error::{DemError, require};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The cluster id of a particle that belongs to no cluster.
pub const NO_CLUSTER: u32 = u32::MAX;

/// All particles of a simulation, one array per property, indexed alike.
///
/// The index is the particle's identity: of two particles in contact the one
/// with the lower index is the contact's P (`crate::contact`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Particles {
    /// Centre positions [m].
    pub position: Vec<Vec3>,
    /// Translational velocities [m/s].
    pub velocity: Vec<Vec3>,
    /// Angular velocities [rad/s].
    pub angular_velocity: Vec<Vec3>,
    /// Total force of the last force evaluation [N] (contacts, external, gravity).
    pub force: Vec<Vec3>,
    /// Total torque of the last force evaluation [N m].
    pub torque: Vec<Vec3>,
    /// Forces added to the contact forces at every evaluation [N], e.g. the
    /// centripetal pull of cluster generation; set them between steps.
    pub external_force: Vec<Vec3>,
    /// Radii [m].
    pub radius: Vec<f64>,
    /// Masses [kg].
    pub mass: Vec<f64>,
    /// Moments of inertia about the centre [kg m²].
    pub inertia: Vec<f64>,
    /// Species (class) used to choose the contact law of a pair.
    pub species: Vec<u16>,
    /// Cluster id, or [`NO_CLUSTER`].
    pub cluster: Vec<u32>,
    /// Fixed particles never move and act as if of infinite mass.
    pub fixed: Vec<bool>,
}

impl Particles {
    /// No particles.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// True if there are no particles.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Appends a solid sphere of `radius` [m] and `density` [kg/m³] at rest,
    /// with mass ρ·4/3·π r³ and inertia 2/5·m r²; returns its index.
    pub fn push_sphere(
        &mut self,
        position: Vec3,
        radius: f64,
        density: f64,
        species: u16,
    ) -> usize {
        let mass = density * 4.0 / 3.0 * PI * radius.powi(3);
        self.position.push(position);
        self.velocity.push(Vec3::zeros());
        self.angular_velocity.push(Vec3::zeros());
        self.force.push(Vec3::zeros());
        self.torque.push(Vec3::zeros());
        self.external_force.push(Vec3::zeros());
        self.radius.push(radius);
        self.mass.push(mass);
        self.inertia.push(0.4 * mass * radius * radius);
        self.species.push(species);
        self.cluster.push(NO_CLUSTER);
        self.fixed.push(false);
        self.len() - 1
    }

    /// Total solid volume Σ 4/3 π r³ [m³] (overlaps counted twice).
    pub fn solids_volume(&self) -> f64 {
        self.radius.iter().map(|r| 4.0 / 3.0 * PI * r.powi(3)).sum()
    }

    /// Reorders the particles along a Morton (Z-order) curve through cells of
    /// `cell_size` [m], so that neighbours in space are near in memory. Call
    /// it before building a simulation: it changes every particle's index.
    pub fn sort_spatially(&mut self, cell_size: f64) {
        let lower = self
            .position
            .iter()
            .fold(Vec3::repeat(f64::INFINITY), |lo, x| lo.inf(x));
        let key = |x: &Vec3| {
            let c = (x - lower) / cell_size;
            (0..3).fold(0u64, |code, a| code | spread_bits(c[a] as u64) << a)
        };
        let mut order: Vec<usize> = (0..self.len()).collect();
        order.sort_by_key(|&k| (key(&self.position[k]), k));
        fn permute<T: Clone>(v: &mut Vec<T>, order: &[usize]) {
            *v = order.iter().map(|&k| v[k].clone()).collect();
        }
        permute(&mut self.position, &order);
        permute(&mut self.velocity, &order);
        permute(&mut self.angular_velocity, &order);
        permute(&mut self.force, &order);
        permute(&mut self.torque, &order);
        permute(&mut self.external_force, &order);
        permute(&mut self.radius, &order);
        permute(&mut self.mass, &order);
        permute(&mut self.inertia, &order);
        permute(&mut self.species, &order);
        permute(&mut self.cluster, &order);
        permute(&mut self.fixed, &order);
    }

    /// Checks that every array has the same length and every value is usable.
    pub fn validate(&self) -> Result<(), DemError> {
        let n = self.len();
        let lengths = [
            ("velocity", self.velocity.len()),
            ("angular_velocity", self.angular_velocity.len()),
            ("force", self.force.len()),
            ("torque", self.torque.len()),
            ("external_force", self.external_force.len()),
            ("radius", self.radius.len()),
            ("mass", self.mass.len()),
            ("inertia", self.inertia.len()),
            ("species", self.species.len()),
            ("cluster", self.cluster.len()),
            ("fixed", self.fixed.len()),
        ];
        for (name, len) in lengths {
            require(
                || format!("particles.{name}.len()"),
                len,
                "equal to particles.position.len()",
                |&l| l == n,
            )?;
        }
        let positive = |v: &f64| v.is_finite() && *v > 0.0;
        for i in 0..n {
            require(
                || format!("particles.radius[{i}]"),
                self.radius[i],
                "a finite number > 0",
                positive,
            )?;
            require(
                || format!("particles.mass[{i}]"),
                self.mass[i],
                "a finite number > 0",
                positive,
            )?;
            require(
                || format!("particles.inertia[{i}]"),
                self.inertia[i],
                "a finite number > 0",
                positive,
            )?;
            let finite = |v: &Vec3| v.iter().all(|c| c.is_finite());
            require(
                || format!("particles.position[{i}]"),
                self.position[i],
                "finite",
                finite,
            )?;
            require(
                || format!("particles.velocity[{i}]"),
                self.velocity[i],
                "finite",
                finite,
            )?;
            require(
                || format!("particles.angular_velocity[{i}]"),
                self.angular_velocity[i],
                "finite",
                finite,
            )?;
            require(
                || format!("particles.external_force[{i}]"),
                self.external_force[i],
                "finite",
                finite,
            )?;
        }
        Ok(())
    }
}

/// The low 21 bits of `v` spread to every third bit (for a 3-D Morton code).
fn spread_bits(v: u64) -> u64 {
    let mut x = v.min((1 << 21) - 1);
    x = (x | x << 32) & 0x1f00000000ffff;
    x = (x | x << 16) & 0x1f0000ff0000ff;
    x = (x | x << 8) & 0x100f00f00f00f00f;
    x = (x | x << 4) & 0x10c30c30c30c30c3;
    (x | x << 2) & 0x1249249249249249
}
