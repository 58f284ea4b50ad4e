//! Placement of aggregates as a gas in a periodic cube: each aggregate is a
//! randomly rotated copy of a template, placed by random sequential addition
//! so that no two bounding spheres overlap.

use crate::Vec3;
use crate::cluster::geometry::ClusterShape;
use crate::contact::ContactHistory;
use nalgebra::{Quaternion, UnitQuaternion};
use rand::RngExt;
use rand_pcg::Pcg64;

/// An aggregate to copy: particle centres relative to its centre of mass.
#[derive(Clone, Debug, PartialEq)]
pub struct Template {
    /// Centres relative to the centre of mass.
    pub positions: Vec<Vec3>,
    /// Radii.
    pub radii: Vec<f64>,
    /// Its shape as built, the reference of the gyration volume estimate.
    pub shape: ClusterShape,
    /// Its contacts as built, by local indices (a < b) with their histories:
    /// a copy must start with them, or every glued contact would restart
    /// on virgin loading and push its particles apart.
    pub bonds: Vec<(usize, usize, ContactHistory)>,
}

impl Template {
    /// A template from particles in any frame; it is re-centred on its centre of mass.
    pub fn new(positions: &[Vec3], radii: &[f64]) -> Template {
        let shape = ClusterShape::measure(positions, radii);
        let positions = positions.iter().map(|p| p - shape.centre).collect();
        let shape = ClusterShape {
            centre: Vec3::zeros(),
            ..shape
        };
        Template {
            positions,
            radii: radii.to_vec(),
            shape,
            bonds: Vec::new(),
        }
    }

    /// The template with the contacts it was built with.
    pub fn with_bonds(self, bonds: Vec<(usize, usize, ContactHistory)>) -> Template {
        Template { bonds, ..self }
    }

    /// Radius of the smallest origin-centred sphere that holds every particle.
    pub fn bounding_radius(&self) -> f64 {
        self.positions
            .iter()
            .zip(&self.radii)
            .map(|(p, r)| p.norm() + r)
            .fold(0.0, f64::max)
    }
}

/// Particles of an assembled sample.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    /// Centres, inside [0, L)³.
    pub positions: Vec<Vec3>,
    /// Radii.
    pub radii: Vec<f64>,
    /// Aggregate index of every particle.
    pub cluster: Vec<u32>,
    /// Template index of every aggregate.
    pub template_of: Vec<usize>,
    /// Contacts inherited from the templates, by particle index (p < i),
    /// springs rotated with their aggregate.
    pub bonds: Vec<(usize, usize, ContactHistory)>,
    /// Side of the periodic cube.
    pub box_length: f64,
}

/// Why a gas could not be assembled.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum LayoutError {
    /// Random sequential addition found no free place.
    #[error(
        "sample field `gas_fraction` = {gas_fraction}: no free place for aggregate {index} after {attempts} attempts; expected a smaller gas fraction"
    )]
    Crowded {
        /// The fraction asked for.
        gas_fraction: f64,
        /// The aggregate that did not fit.
        index: usize,
        /// Attempts made.
        attempts: usize,
    },
    /// Bad input.
    #[error("sample field `{field}`: expected {expected}")]
    Invalid {
        /// Offending field.
        field: &'static str,
        /// What was expected.
        expected: &'static str,
    },
}

const ATTEMPTS_PER_AGGREGATE: usize = 100_000;

/// A rotation drawn uniformly from SO(3) (Shoemake's method).
pub fn random_rotation(rng: &mut Pcg64) -> UnitQuaternion<f64> {
    let (u1, u2, u3): (f64, f64, f64) = (rng.random(), rng.random(), rng.random());
    let tau = std::f64::consts::TAU;
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    UnitQuaternion::new_unchecked(Quaternion::new(
        b * (tau * u3).cos(),
        a * (tau * u2).sin(),
        a * (tau * u2).cos(),
        b * (tau * u3).sin(),
    ))
}

/// Places `count` aggregates, aggregate k a rotated copy of template k mod T,
/// in a cube whose volume makes the bounding spheres fill `gas_fraction` of it.
pub fn place_gas(
    templates: &[Template],
    count: usize,
    gas_fraction: f64,
    rng: &mut Pcg64,
) -> Result<Layout, LayoutError> {
    if templates.is_empty() || count == 0 {
        return Err(LayoutError::Invalid {
            field: "clusters",
            expected: "at least one aggregate and one template",
        });
    }
    if !(gas_fraction > 0.0 && gas_fraction < 0.5) {
        return Err(LayoutError::Invalid {
            field: "gas_fraction",
            expected: "a fraction in (0, 0.5)",
        });
    }
    let template_of: Vec<usize> = (0..count).map(|k| k % templates.len()).collect();
    let bounds: Vec<f64> = template_of
        .iter()
        .map(|&t| templates[t].bounding_radius())
        .collect();
    let spheres: f64 = bounds
        .iter()
        .map(|&r| crate::cluster::geometry::sphere_volume(r))
        .sum();
    let box_length = (spheres / gas_fraction).cbrt();
    let min_image = |d: Vec3| d.map(|x| x - box_length * (x / box_length).round());

    let mut centres: Vec<Vec3> = Vec::with_capacity(count);
    // Largest first: they are the hardest to fit.
    let mut order: Vec<usize> = (0..count).collect();
    order.sort_by(|&a, &b| bounds[b].total_cmp(&bounds[a]).then(a.cmp(&b)));
    let mut placed = vec![Vec3::zeros(); count];
    for &k in &order {
        let mut attempts = 0;
        let centre = loop {
            if attempts == ATTEMPTS_PER_AGGREGATE {
                return Err(LayoutError::Crowded {
                    gas_fraction,
                    index: k,
                    attempts,
                });
            }
            attempts += 1;
            let c = Vec3::from_fn(|_, _| rng.random::<f64>() * box_length);
            let free = centres
                .iter()
                .zip(order.iter())
                .all(|(other, &j)| min_image(c - other).norm() > bounds[k] + bounds[j]);
            if free {
                break c;
            }
        };
        centres.push(centre);
        placed[k] = centre;
    }

    let mut layout = Layout {
        positions: Vec::new(),
        radii: Vec::new(),
        cluster: Vec::new(),
        template_of,
        bonds: Vec::new(),
        box_length,
    };
    for (k, centre) in placed.iter().enumerate() {
        let template = &templates[layout.template_of[k]];
        let rotation = random_rotation(rng);
        let offset = layout.positions.len();
        layout.bonds.extend(template.bonds.iter().map(|&(a, b, h)| {
            let history = ContactHistory {
                sliding_spring: rotation * h.sliding_spring,
                rolling_spring: rotation * h.rolling_spring,
                ..h
            };
            (offset + a, offset + b, history)
        }));
        for (p, &r) in template.positions.iter().zip(&template.radii) {
            let x = centre + rotation * p;
            layout.positions.push(x.map(|v| v.rem_euclid(box_length)));
            layout.radii.push(r);
            layout.cluster.push(k as u32);
        }
    }
    Ok(layout)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn dumbbell() -> Template {
        Template::new(
            &[Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.8, 0.0, 0.0)],
            &[1.0, 1.0],
        )
    }

    #[test]
    fn gas_has_no_overlap_between_aggregates_and_keeps_their_shape() {
        let mut rng = Pcg64::seed_from_u64(7);
        let layout = place_gas(&[dumbbell()], 40, 0.3, &mut rng).unwrap();
        let l = layout.box_length;
        let n = layout.positions.len();
        assert_eq!(n, 80);
        let dist = |a: Vec3, b: Vec3| (a - b).map(|x| x - l * (x / l).round()).norm();
        for i in 0..n {
            for j in i + 1..n {
                let d = dist(layout.positions[i], layout.positions[j]);
                if layout.cluster[i] == layout.cluster[j] {
                    // Rigid rotation keeps the intra-aggregate distance (rounding only).
                    assert!((d - 1.8).abs() < 1e-9);
                } else {
                    assert!(
                        d > 2.0,
                        "aggregates {} and {} overlap",
                        layout.cluster[i],
                        layout.cluster[j]
                    );
                }
            }
        }
        // The bounding spheres fill the asked fraction of the cube by construction.
        let r = dumbbell().bounding_radius();
        let fraction = 40.0 * crate::cluster::geometry::sphere_volume(r) / l.powi(3);
        assert!((fraction - 0.3).abs() < 1e-12);
    }

    #[test]
    fn random_rotations_are_isotropic() {
        // The mean of R e_z over uniform rotations is 0; with 20000 draws
        // each component's standard error is 1/sqrt(3·20000) ≈ 0.004, so 0.02 is 5σ.
        let mut rng = Pcg64::seed_from_u64(1);
        let n = 20_000;
        let mean: Vec3 = (0..n)
            .map(|_| random_rotation(&mut rng) * Vec3::z())
            .sum::<Vec3>()
            / n as f64;
        assert!(mean.norm() < 0.02, "{mean}");
    }

    #[test]
    fn overcrowding_is_reported() {
        // Random sequential addition of equal spheres jams at a filled
        // fraction of about 0.38, so 0.49 cannot be reached.
        let mut rng = Pcg64::seed_from_u64(3);
        let err = place_gas(&[dumbbell()], 200, 0.49, &mut rng);
        assert!(matches!(err, Err(LayoutError::Crowded { .. })), "{err:?}");
        assert!(matches!(
            place_gas(&[dumbbell()], 10, 0.7, &mut rng),
            Err(LayoutError::Invalid {
                field: "gas_fraction",
                ..
            })
        ));
    }
}
