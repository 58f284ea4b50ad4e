//! Verlet neighbour list: every pair closer than r_P + r_I + skin, built with
//! linked cells and kept until some particle could have entered a pair that is
//! not listed. Each entry carries the pair's contact history, which survives
//! rebuilds (merged by pair) and is cleared when the contact opens.

mod grid;

use crate::Vec3;
use crate::contact::ContactHistory;
use crate::cpu::with_best_features;
use crate::domain::Domain;
use crate::error::DemError;
use crate::parallel::{PARTICLE_CHUNK, map_chunks};
use grid::Grid;
use serde::{Deserialize, Serialize};

/// A listed pair: P = `p` < I = `i`; the separation x_P − x_I is
/// `x[p] − x[i] + image ∘ L` with L the current box sides (0 in open space).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Pair {
    /// Index of P, the lower index.
    pub p: u32,
    /// Index of I.
    pub i: u32,
    /// Periodic image of I relative to P, in box lengths per axis.
    pub image: [i8; 3],
}

/// Buffers a rebuild writes into, kept between rebuilds so that the large
/// per-pair arrays are reused instead of reallocated (fragmentation of the
/// heap otherwise grows the resident memory with every rebuild).
#[derive(Debug, Default)]
pub(crate) struct Scratch {
    /// After a rebuild: the pairs of the previous list.
    pub old_pairs: Vec<Pair>,
    history: Vec<ContactHistory>,
}

/// The half neighbour list and the contact histories of its pairs.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct NeighbourList {
    pairs: Vec<Pair>,
    history: Vec<ContactHistory>,
    /// Positions at the build: box fractions in a periodic box, metres in open space.
    reference: Vec<Vec3>,
    /// Box sides at the build (ones in open space).
    build_lengths: Vec3,
    /// The skin the list was built with [m].
    skin: f64,
    /// Largest radius at the build [m].
    max_radius: f64,
    /// Number of builds so far.
    builds: u64,
}

impl NeighbourList {
    /// The listed pairs, sorted by (P, I).
    pub fn pairs(&self) -> &[Pair] {
        &self.pairs
    }

    /// The contact histories, one per pair.
    pub fn history(&self) -> &[ContactHistory] {
        &self.history
    }

    /// Number of builds so far.
    pub fn builds(&self) -> u64 {
        self.builds
    }

    pub(crate) fn pairs_and_history_mut(&mut self) -> (&[Pair], &mut [ContactHistory]) {
        (&self.pairs, &mut self.history)
    }

    pub(crate) fn reference(&self) -> &[Vec3] {
        &self.reference
    }

    /// True while no unlisted pair can be in contact, given the largest
    /// non-affine displacement since the build (`max_displacement`) and the
    /// current box sides. A shrinking box brings every pair closer by the
    /// factor λ = min_a L_a/L_a⁰, so the skin left is λ(r_P + r_I + s) − (r_P + r_I).
    pub(crate) fn is_valid(&self, max_displacement: f64, lengths: Vec3) -> bool {
        if self.reference.is_empty() {
            return false;
        }
        let lambda = (0..3)
            .map(|a| lengths[a] / self.build_lengths[a])
            .fold(1.0f64, f64::min);
        let margin = lambda * self.skin - (1.0 - lambda) * 2.0 * self.max_radius;
        2.0 * max_displacement < margin
    }

    /// Rebuilds the list for the current positions (wrapped into the box
    /// first), keeping the history of every pair that stays listed; leaves
    /// the old pairs in `scratch.old_pairs` for the caller's per-pair data.
    pub(crate) fn rebuild(
        &mut self,
        position: &mut [Vec3],
        radius: &[f64],
        domain: &Domain,
        skin: f64,
        pool: Option<&rayon::ThreadPool>,
        scratch: &mut Scratch,
    ) -> Result<(), DemError> {
        let n = position.len();
        let max_radius = radius.iter().copied().fold(0.0, f64::max);
        let (lower, extent, lengths) = match domain {
            Domain::Periodic(b) => {
                for a in 0..3 {
                    let range = 2.0 * (2.0 * max_radius + skin);
                    if b.lengths[a] <= range {
                        return Err(DemError::BoxTooSmall {
                            axis: a,
                            length: b.lengths[a],
                            range: range / 2.0,
                        });
                    }
                }
                for x in position.iter_mut() {
                    *x = b.wrap(*x);
                }
                (b.lower, b.lengths, Some(b.lengths))
            }
            Domain::Open => {
                let (lo, hi) = bounds(position);
                (
                    lo,
                    (hi - lo).map(|e| e.max(f64::MIN_POSITIVE)) * (1.0 + 1e-9),
                    None,
                )
            }
        };
        let new_pairs = &mut scratch.old_pairs;
        new_pairs.clear();
        if n > 0 {
            let cell = grid::choose_cell_size(radius, skin, extent);
            let grid = Grid::build(position, lower, extent, cell, lengths.is_some());
            // One list per block of particles: few allocations, little slack.
            let blocks: Vec<usize> = (0..n).step_by(PARTICLE_CHUNK).collect();
            let lists = map_chunks(pool, blocks, |start| {
                let mut found = Vec::new();
                with_best_features!(search_avx2, {
                    for i in start..(start + PARTICLE_CHUNK).min(n) {
                        search_partners(i, position, radius, skin, &grid, lengths, &mut found);
                    }
                });
                found
            });
            lists.iter().for_each(|l| new_pairs.extend_from_slice(l));
        }
        new_pairs.sort_unstable();
        carry_over(&self.pairs, &self.history, new_pairs, &mut scratch.history);
        std::mem::swap(&mut self.history, &mut scratch.history);
        std::mem::swap(&mut self.pairs, new_pairs);
        self.reference.clear();
        match lengths {
            Some(l) => self
                .reference
                .extend(position.iter().map(|x| (x - lower).component_div(&l))),
            None => self.reference.extend_from_slice(position),
        }
        self.build_lengths = lengths.unwrap_or(Vec3::repeat(1.0));
        self.skin = skin;
        self.max_radius = max_radius;
        self.builds += 1;
        Ok(())
    }
}

/// Appends the pairs particle i owns: partners j ordered below it by (radius,
/// index) within r_i + r_j + skin, as (P, I) with the image that makes them nearest.
/// Inlined, so that it is compiled with its caller's instruction set.
#[inline(always)]
fn search_partners(
    i: usize,
    position: &[Vec3],
    radius: &[f64],
    skin: f64,
    grid: &Grid,
    lengths: Option<Vec3>,
    found: &mut Vec<Pair>,
) {
    let (xi, ri) = (position[i], radius[i]);
    grid.for_each_near(&xi, 2.0 * ri + skin, |j| {
        let rj = radius[j];
        if !(rj < ri || (rj == ri && j < i)) {
            return;
        }
        let (p, q) = if i < j { (i, j) } else { (j, i) };
        let raw = position[p] - position[q];
        let mut image = [0i8; 3];
        let mut d = raw;
        if let Some(l) = lengths {
            for a in 0..3 {
                let k = -(raw[a] / l[a]).round();
                image[a] = k as i8;
                d[a] += k * l[a];
            }
        }
        let cut = ri + rj + skin;
        if d.norm_squared() < cut * cut {
            found.push(Pair {
                p: p as u32,
                i: q as u32,
                image,
            });
        }
    });
}

/// Per-pair values for `new` pairs into `out`: the old value where the pair
/// was listed before, else the default.
pub(crate) fn carry_over<T: Copy + Default>(
    old: &[Pair],
    old_values: &[T],
    new: &[Pair],
    out: &mut Vec<T>,
) {
    out.clear();
    let mut k = 0;
    for pair in new {
        while k < old.len() && (old[k].p, old[k].i) < (pair.p, pair.i) {
            k += 1;
        }
        let kept = k < old.len() && (old[k].p, old[k].i) == (pair.p, pair.i);
        out.push(if kept { old_values[k] } else { T::default() });
    }
}

/// Component-wise minimum and maximum of the positions.
fn bounds(position: &[Vec3]) -> (Vec3, Vec3) {
    position.iter().fold(
        (Vec3::repeat(f64::INFINITY), Vec3::repeat(f64::NEG_INFINITY)),
        |(lo, hi), x| (lo.inf(x), hi.sup(x)),
    )
}
