//! Kinematics of a test contact between two equal spheres.

use smectite_dem::Vec3;
use smectite_dem::contact::PairKinematics;

/// Two equal spheres of `radius` and `mass` overlapping by `overlap` along
/// `normal`, with relative velocity `v_rel` (also that of the centres) and no spin.
pub fn equal_spheres(
    radius: f64,
    mass: f64,
    overlap: f64,
    normal: Vec3,
    v_rel: Vec3,
) -> PairKinematics {
    PairKinematics {
        overlap,
        normal,
        distance: 2.0 * radius - overlap,
        v_rel,
        v_centres: v_rel,
        w_rel: Vec3::zeros(),
        r_eff: radius / 2.0,
        m_eff: mass / 2.0,
    }
}
