//! The space particles live in: open, or a fully periodic orthorhombic box
//! whose sides follow a per-axis control every step.

use crate::Vec3;
use crate::error::{DemError, require};
use serde::{Deserialize, Serialize};

/// A fully periodic orthorhombic box `[lower, lower + lengths)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PeriodicBox {
    /// The lower corner [m].
    pub lower: Vec3,
    /// The side lengths [m].
    pub lengths: Vec3,
}

impl PeriodicBox {
    /// A box from its lower corner and positive side lengths.
    pub fn new(lower: Vec3, lengths: Vec3) -> Result<Self, DemError> {
        for a in 0..3 {
            require(
                || format!("box.lengths[{a}]"),
                lengths[a],
                "a finite number > 0",
                |l| l.is_finite() && *l > 0.0,
            )?;
            require(
                || format!("box.lower[{a}]"),
                lower[a],
                "finite",
                |x| x.is_finite(),
            )?;
        }
        Ok(Self { lower, lengths })
    }

    /// Volume L_x L_y L_z [m³].
    pub fn volume(&self) -> f64 {
        self.lengths.x * self.lengths.y * self.lengths.z
    }

    /// Centre of the box, the fixed point of its deformation.
    pub fn centre(&self) -> Vec3 {
        self.lower + self.lengths * 0.5
    }

    /// Stretches each side a by the factor `1 + strain[a]` about the centre.
    pub(crate) fn deform(&mut self, strain: [f64; 3]) {
        let centre = self.centre();
        for a in 0..3 {
            self.lengths[a] *= 1.0 + strain[a];
            self.lower[a] = centre[a] - 0.5 * self.lengths[a];
        }
    }

    /// `x` wrapped into `[lower, lower + lengths)`.
    pub fn wrap(&self, x: Vec3) -> Vec3 {
        let mut w = x;
        for a in 0..3 {
            let mut t = (x[a] - self.lower[a]).rem_euclid(self.lengths[a]);
            // rem_euclid may round up to the length itself for tiny negatives.
            if t >= self.lengths[a] {
                t = 0.0;
            }
            w[a] = self.lower[a] + t;
        }
        w
    }

    /// The shortest periodic image of the separation `d`.
    pub fn minimum_image(&self, d: Vec3) -> Vec3 {
        let mut m = d;
        for a in 0..3 {
            m[a] -= self.lengths[a] * (d[a] / self.lengths[a]).round();
        }
        m
    }
}

/// Where the particles move.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Domain {
    /// Unbounded space without walls (two-particle tests, cluster generation).
    Open,
    /// A fully periodic orthorhombic box.
    Periodic(PeriodicBox),
}

impl Domain {
    /// The periodic box, if any.
    pub fn periodic_box(&self) -> Option<&PeriodicBox> {
        match self {
            Domain::Open => None,
            Domain::Periodic(b) => Some(b),
        }
    }
}

/// How one side of the periodic box changes every step. Positions are
/// remapped affinely with the box; velocities are left unchanged, so they are
/// fluctuations about the affine field (as in MercuryDPM and LAMMPS `remap x`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum AxisControl {
    /// The side keeps its length.
    #[default]
    Fixed,
    /// Strain per step ε = (L^{n+1} − L^n)/L^n (thesis §3.2.2; negative compresses).
    StrainPerStep(f64),
    /// A constant change of length per step [m] (LAMMPS `fix deform … erate`:
    /// L^n = L^0 (1 + ε̇ t), i.e. a constant boundary velocity).
    LengthPerStep(f64),
    /// Stress servo ε̇ = gain·(σ_aa − target) with compression positive: too
    /// much stress expands the box (mercurydpm-algorithms §4.3).
    StressServo {
        /// Target normal stress σ̄_aa [Pa].
        target_pa: f64,
        /// Gain β [1/(Pa s)].
        gain: f64,
    },
}

impl AxisControl {
    /// The strain of this step for a side of `length` under normal stress
    /// `stress` (contact + kinetic, compression positive) with time step `dt`.
    pub(crate) fn strain(&self, length: f64, stress: f64, dt: f64) -> f64 {
        match *self {
            AxisControl::Fixed => 0.0,
            AxisControl::StrainPerStep(e) => e,
            AxisControl::LengthPerStep(dl) => dl / length,
            AxisControl::StressServo { target_pa, gain } => gain * (stress - target_pa) * dt,
        }
    }

    /// True for the servo, which needs the stress every step.
    pub(crate) fn needs_stress(&self) -> bool {
        matches!(self, AxisControl::StressServo { .. })
    }

    /// Checks that the parameters are finite and that the side cannot vanish in one step.
    pub(crate) fn validate(&self, axis: usize) -> Result<(), DemError> {
        let field = |name: &str| format!("controls[{axis}].{name}");
        match *self {
            AxisControl::Fixed => Ok(()),
            AxisControl::StrainPerStep(e) => require(
                || field("strain_per_step"),
                e,
                "a finite number > -1",
                |e| e.is_finite() && *e > -1.0,
            )
            .map(|_| ()),
            AxisControl::LengthPerStep(dl) => {
                require(|| field("length_per_step"), dl, "finite", |d| d.is_finite()).map(|_| ())
            }
            AxisControl::StressServo { target_pa, gain } => {
                require(
                    || field("target_pa"),
                    target_pa,
                    "finite",
                    |t| t.is_finite(),
                )?;
                require(
                    || field("gain"),
                    gain,
                    "a finite number >= 0",
                    |g| g.is_finite() && *g >= 0.0,
                )
                .map(|_| ())
            }
        }
    }
}
