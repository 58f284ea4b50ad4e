//! Size and shape of one cluster from its particles' centres and radii.
//!
//! Two volume estimates are kept:
//! * eq. 3.1, as in the thesis: R is the mean centre distance of the outer
//!   shell (particles farther than d̄ − r from the centre of mass) plus the
//!   mean particle radius r, the body radius that R̂ = cbrt(N/ζ0)(1 − ζ0 δ0)
//!   describes (MercuryDPM's `getMeanClusterRadius` adds r the same way);
//!   V = 4/3 π R³. It sees only the outermost particles and assumes a sphere,
//!   so a flattened cluster whose equator stays put keeps its volume.
//! * the gyration ellipsoid: the volume scales with sqrt(det G) of the
//!   volume-weighted gyration tensor G of the centres, anchored to eq. 3.1 at
//!   a reference shape (the cluster as generated). It uses every particle and
//!   follows anisotropic deformation, exact for an affinely deformed body.

use crate::Vec3;
use nalgebra::Matrix3;

/// Shape measures of a cluster.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClusterShape {
    /// Volume-weighted centre of mass.
    pub centre: Vec3,
    /// Radius by eq. 3.1 plus the mean particle radius.
    pub radius: f64,
    /// Total volume of the particles (overlaps counted twice, as eq. 3.2 does).
    pub solid_volume: f64,
    /// Determinant of the volume-weighted gyration tensor of the centres.
    pub gyration_det: f64,
}

/// Volume of a sphere of radius `r`.
pub fn sphere_volume(r: f64) -> f64 {
    4.0 / 3.0 * std::f64::consts::PI * r * r * r
}

impl ClusterShape {
    /// Measures a cluster whose centres are already unwrapped (no periodic jumps).
    pub fn measure(positions: &[Vec3], radii: &[f64]) -> ClusterShape {
        assert_eq!(positions.len(), radii.len(), "one radius per position");
        assert!(!positions.is_empty(), "a cluster needs particles");
        let volumes: Vec<f64> = radii.iter().map(|&r| sphere_volume(r)).collect();
        let solid_volume: f64 = volumes.iter().sum();
        let centre = positions
            .iter()
            .zip(&volumes)
            .fold(Vec3::zeros(), |acc, (p, v)| acc + p * *v)
            / solid_volume;
        let mean_radius = radii.iter().sum::<f64>() / radii.len() as f64;
        let distances: Vec<f64> = positions.iter().map(|p| (p - centre).norm()).collect();
        let farthest = distances.iter().cloned().fold(0.0, f64::max);
        let shell: Vec<f64> = distances
            .iter()
            .cloned()
            .filter(|&d| d > farthest - mean_radius)
            .collect();
        let radius = shell.iter().sum::<f64>() / shell.len() as f64 + mean_radius;
        let gyration = positions
            .iter()
            .zip(&volumes)
            .fold(Matrix3::zeros(), |acc, (p, v)| {
                let d = p - centre;
                acc + d * d.transpose() * *v
            })
            / solid_volume;
        ClusterShape {
            centre,
            radius,
            solid_volume,
            gyration_det: gyration.determinant(),
        }
    }

    /// Volume by eq. 3.1.
    pub fn volume(&self) -> f64 {
        sphere_volume(self.radius)
    }

    /// Solid fraction ζ = solid volume / eq.-3.1 volume (eq. 3.2's definition).
    pub fn solid_fraction(&self) -> f64 {
        self.solid_volume / self.volume()
    }

    /// Volume by the gyration ellipsoid, anchored to `reference` (same particles, undeformed).
    pub fn gyration_volume(&self, reference: &ClusterShape) -> f64 {
        reference.volume() * (self.gyration_det / reference.gyration_det).sqrt()
    }
}

/// Solid fraction of the cluster's interior: the share of the points of a
/// cubic lattice (spacing `spacing`) inside the ball of radius `radius`
/// about `centre` that lie inside some particle. Unlike ζ over the eq.-3.1
/// volume it sees neither the rough surface nor overlaps twice; it is
/// MercuryDPM's internal-structure measure (sampled there at random, on a
/// lattice here so it is deterministic), taken in the ball R − r.
pub fn interior_solid_fraction(
    positions: &[Vec3],
    radii: &[f64],
    centre: Vec3,
    radius: f64,
    spacing: f64,
) -> f64 {
    assert!(radius > 0.0 && spacing > 0.0, "a positive ball and spacing");
    let n = (radius / spacing).ceil() as i64;
    let (mut inside_ball, mut inside_solid) = (0u64, 0u64);
    for i in -n..=n {
        for j in -n..=n {
            for k in -n..=n {
                let offset = Vec3::new(i as f64, j as f64, k as f64) * spacing;
                if offset.norm() > radius {
                    continue;
                }
                inside_ball += 1;
                let point = centre + offset;
                if positions
                    .iter()
                    .zip(radii)
                    .any(|(p, &r)| (point - p).norm_squared() <= r * r)
                {
                    inside_solid += 1;
                }
            }
        }
    }
    inside_solid as f64 / inside_ball as f64
}

/// Positions of one cluster with periodic images resolved: each particle is
/// moved to its image nearest the cluster's running centre. `box_lengths`
/// are the sides of the orthorhombic periodic box (0 or ∞ for open axes).
pub fn unwrap(positions: &[Vec3], box_lengths: Vec3) -> Vec<Vec3> {
    let image = |d: Vec3| {
        Vec3::from_fn(|k, _| {
            let l = box_lengths[k];
            if l.is_finite() && l > 0.0 {
                d[k] - l * (d[k] / l).round()
            } else {
                d[k]
            }
        })
    };
    // Two passes: the first centres on particle 0, the second on the mean of
    // the first, so clusters spanning up to half a box resolve correctly.
    let mut anchor = positions[0];
    let mut out: Vec<Vec3> = Vec::with_capacity(positions.len());
    for _ in 0..2 {
        out.clear();
        out.extend(positions.iter().map(|p| anchor + image(p - anchor)));
        anchor = out.iter().sum::<Vec3>() / out.len() as f64;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lattice_ball(radius: f64, spacing: f64) -> Vec<Vec3> {
        let n = (radius / spacing).ceil() as i32;
        let mut out = Vec::new();
        for i in -n..=n {
            for j in -n..=n {
                for k in -n..=n {
                    let p = Vec3::new(i as f64, j as f64, k as f64) * spacing;
                    if p.norm() <= radius {
                        out.push(p);
                    }
                }
            }
        }
        out
    }

    #[test]
    fn affine_flattening_changes_gyration_volume_by_the_determinant() {
        // An affine map x → F x scales sqrt(det G) by |det F| exactly.
        let ball = lattice_ball(5.0, 1.0);
        let radii = vec![0.5; ball.len()];
        let reference = ClusterShape::measure(&ball, &radii);
        let squashed: Vec<Vec3> = ball
            .iter()
            .map(|p| Vec3::new(p.x * 1.1, p.y * 1.1, p.z * 0.7))
            .collect();
        let shape = ClusterShape::measure(&squashed, &radii);
        let expected = reference.volume() * 1.1 * 1.1 * 0.7;
        assert!((shape.gyration_volume(&reference) / expected - 1.0).abs() < 1e-12);
        // Eq. 3.1 only sees the outer shell, which the wider equator dominates:
        // it reports a volume at least as large as the undeformed one here.
        assert!(shape.volume() > 0.95 * reference.volume());
    }

    #[test]
    fn eq_3_1_radius_of_a_dense_ball_is_near_its_outer_radius() {
        // Centres fill a ball of radius 6; the outer shell (width r = 0.5)
        // sits between 5.5 and 6, so R lies within r of 6 + r.
        let ball = lattice_ball(6.0, 0.5);
        let radii = vec![0.5; ball.len()];
        let shape = ClusterShape::measure(&ball, &radii);
        assert!(
            shape.radius > 6.0 && shape.radius <= 6.5,
            "{}",
            shape.radius
        );
        assert!(shape.centre.norm() < 1e-12);
    }

    #[test]
    fn interior_solid_fraction_of_concentric_spheres_is_their_volume_ratio() {
        // One sphere of radius 0.5 inside a ball of radius 1: 0.125 exactly;
        // a lattice of spacing 0.02 resolves the boundary to well under 1 %.
        let centre = Vec3::new(0.3, -0.2, 0.1);
        let f = interior_solid_fraction(&[centre], &[0.5], centre, 1.0, 0.02);
        assert!((f / 0.125 - 1.0).abs() < 0.01, "{f}");
        // A sphere covering the whole ball fills it.
        let full = interior_solid_fraction(&[centre], &[1.5], centre, 1.0, 0.1);
        assert_eq!(full, 1.0);
    }

    #[test]
    fn unwrap_rejoins_a_cluster_split_by_the_boundary() {
        let l = 10.0;
        let whole = [
            Vec3::new(9.5, 5.0, 5.0),
            Vec3::new(10.5, 5.0, 5.0),
            Vec3::new(11.0, 5.5, 5.0),
        ];
        let wrapped: Vec<Vec3> = whole
            .iter()
            .map(|p| Vec3::from_fn(|k, _| p[k].rem_euclid(l)))
            .collect();
        let out = unwrap(&wrapped, Vec3::new(l, l, l));
        for (a, b) in out.iter().zip(&whole) {
            let d = a - b;
            // Equal up to one whole-cluster shift by a box vector.
            assert!((d - (out[0] - whole[0])).norm() < 1e-12);
        }
        assert!((out[1] - out[0]).norm() < 1.01);
    }
}
