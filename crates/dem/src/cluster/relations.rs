//! Analytic relations between a cluster's particle count N, its penetration
//! depth max δ0, its relative radius R̂ = R/r and its solid fraction ζ
//! (thesis eqs. 3.2–3.4 and §3.3). All lengths are relative to the mean
//! particle radius r.
//!
//! Eq. 3.3 is printed with cbrt(N/δ0) in chapter 3 and cbrt(N/ζ0) in
//! chapter 4; only cbrt(N/ζ0) follows from eq. 3.2 and reproduces the
//! thesis's R̂ = 4.10 and 3.77, so that is the form used here.

/// Solid fraction of a cluster in the limit δ0 → 0 (empirical, thesis §3.1).
pub const ZETA0: f64 = 0.58;

/// Solid fraction ζ = ζ0 + 3 ζ0² δ0 of a cluster built with penetration depth max δ0 (eq. 3.4).
pub fn solid_fraction(delta0: f64) -> f64 {
    ZETA0 + 3.0 * ZETA0 * ZETA0 * delta0
}

/// Penetration depth max δ0 = (ζ − ζ0)/(3 ζ0²) that gives the wanted solid fraction ζ (eq. 3.4 inverted, §3.3).
pub fn penetration_depth_for_solid_fraction(zeta: f64) -> f64 {
    (zeta - ZETA0) / (3.0 * ZETA0 * ZETA0)
}

/// Solid fraction ζ = 1/(1 + e_m) of a body with void ratio e_m.
pub fn solid_fraction_from_void_ratio(void_ratio: f64) -> f64 {
    1.0 / (1.0 + void_ratio)
}

/// Void ratio e = 1/ζ − 1 of a body with solid fraction ζ.
pub fn void_ratio_from_solid_fraction(zeta: f64) -> f64 {
    1.0 / zeta - 1.0
}

/// Penetration depth max that gives the wanted micro void ratio e_m (§3.3 with ζ = 1/(1+e_m)).
pub fn penetration_depth_for_micro_void_ratio(micro_void_ratio: f64) -> f64 {
    penetration_depth_for_solid_fraction(solid_fraction_from_void_ratio(micro_void_ratio))
}

/// Relative radius R̂0 = cbrt(N/ζ0) of an N-particle cluster as δ0 → 0 (eq. 3.2 rearranged).
pub fn relative_radius_unloaded(n: usize) -> f64 {
    (n as f64 / ZETA0).cbrt()
}

/// Relative cluster radius R̂ = cbrt(N/ζ0)(1 − ζ0 δ0) (eq. 3.3, chapter-4 form).
pub fn relative_radius(n: usize, delta0: f64) -> f64 {
    relative_radius_unloaded(n) * (1.0 - ZETA0 * delta0)
}

/// Particle count N = round(ζ0 (R̂/(1 − ζ0 δ0))³) giving relative radius R̂ (eq. 3.3 inverted, as MercuryDPM does).
pub fn particle_count(relative_radius: f64, delta0: f64) -> usize {
    (ZETA0 * (relative_radius / (1.0 - ZETA0 * delta0)).powi(3)).round() as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    // The thesis quotes its derived values to two or three significant
    // digits, so they are compared to half a unit of the last digit quoted.

    #[test]
    fn saline_penetration_depth_follows_from_micro_void_ratio() {
        // §4.4: e_m = 0.20 gives ζ = 0.83 and δ0 ≃ 0.251.
        assert!((solid_fraction_from_void_ratio(0.20) - 0.83).abs() < 0.005);
        assert!((penetration_depth_for_micro_void_ratio(0.20) - 0.251).abs() < 0.0005);
    }

    #[test]
    fn water_penetration_depth_formula_differs_from_thesis_value() {
        // §4.3 states δ0 ≃ 0.123 for e_m = 0.45, but eq. 3.4 gives 0.109
        // (calibrated_dual_porosity.json, notes). The formula is what this
        // module implements; the presets use the thesis value explicitly.
        let delta = penetration_depth_for_micro_void_ratio(0.45);
        assert!((delta - 0.109).abs() < 0.0005, "{delta}");
        assert!((delta - 0.123).abs() > 0.01);
    }

    #[test]
    fn relative_radius_reproduces_thesis_values() {
        // §4.3/§4.4: N = 50 gives R̂ = 4.10 (δ0 = 0.123) and 3.77 (δ0 = 0.251).
        assert!((relative_radius(50, 0.123) - 4.10).abs() < 0.005);
        assert!((relative_radius(50, 0.251) - 3.77).abs() < 0.005);
    }

    #[test]
    fn particle_count_inverts_relative_radius() {
        // mercurydpm-algorithms.md §6.3: R/r = 8 and φ = 0.1 give N = 355.
        assert_eq!(particle_count(8.0, 0.1), 355);
        for n in [3, 50, 300] {
            assert_eq!(particle_count(relative_radius(n, 0.2), 0.2), n);
        }
    }

    #[test]
    fn solid_fraction_and_void_ratio_are_inverse() {
        for delta in [0.0, 0.1, 0.251] {
            let zeta = solid_fraction(delta);
            assert!((penetration_depth_for_solid_fraction(zeta) - delta).abs() < 1e-12);
            let e = void_ratio_from_solid_fraction(zeta);
            assert!((solid_fraction_from_void_ratio(e) - zeta).abs() < 1e-12);
        }
    }
}
