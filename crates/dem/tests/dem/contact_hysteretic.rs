//! Luding's hysteretic normal force (thesis eq. 2.7, `mercurydpm-algorithms.md`
//! §1.4) along prescribed overlap paths, as a pure function of the overlap.

use crate::contact_support;

use contact_support::equal_spheres;
use smectite_dem::Vec3;
use smectite_dem::contact::{
    ContactHistory, ContactLaw, Damping, HystereticNormal, HystereticParams, LawError,
};

// The species of the MercuryDPM plastic unit test (§6.1): two spheres of
// radius 0.5, so 2 R_eff = 0.5 and δ* = k2*/(k2* − k1)·φ·2R_eff = 0.03125.
const RADIUS: f64 = 0.5;
const K1: f64 = 100.0;
const K2: f64 = 500.0;
const KC: f64 = 100.0;
const PHI: f64 = 0.05;
const DSTAR: f64 = K2 / (K2 - K1) * PHI * RADIUS;

fn params(constant_unloading_stiffness: bool) -> HystereticParams {
    HystereticParams {
        k1: K1,
        k2_max: K2,
        kc: KC,
        penetration_depth_max: PHI,
        damping: Damping::NONE,
        constant_unloading_stiffness,
    }
}

fn law(p: HystereticParams) -> ContactLaw {
    ContactLaw::new(HystereticNormal::new(p).unwrap())
}

/// Normal force at overlap δ with the particles at rest (no viscous part).
fn press(law: &ContactLaw, hist: &mut ContactHistory, overlap: f64) -> f64 {
    let kin = equal_spheres(RADIUS, 1.0, overlap, Vec3::z(), Vec3::zeros());
    law.force(&kin, hist, 1e-3).normal_force
}

/// The maximum overlap [m] a contact's history stands for (it is stored over δ*).
fn max_overlap(p: HystereticParams, hist: &ContactHistory) -> f64 {
    HystereticNormal::new(p)
        .unwrap()
        .max_overlap(hist.max_overlap, RADIUS / 2.0)
}

/// δmax is stored over δ* and read back times δ*: two roundings, so it is
/// exact to 2 ulps (4 leaves a margin).
fn assert_length(actual: f64, expected: f64) {
    assert!(
        (actual - expected).abs() <= 4.0 * f64::EPSILON * expected,
        "δmax {actual} differs from {expected}"
    );
}

/// The law evaluates δ0 = (k2−k1)/k2·δmax, δ − δ0 and k2(δ − δ0): a handful of
/// roundings of quantities bounded by k2*·δ*, so the force is exact to a few
/// ulps of k2*·δ* (16 ulps leaves a margin of about 3).
fn assert_force(actual: f64, expected: f64) {
    let tol = 16.0 * f64::EPSILON * K2 * DSTAR;
    assert!(
        (actual - expected).abs() <= tol,
        "force {actual} differs from {expected} by more than {tol}"
    );
}

#[test]
fn thesis_branches_with_constant_unloading_stiffness() {
    // Eq. 2.7 as the thesis writes it: one unloading slope k2*, so
    // δ0 = (1 − k1/k2*)·δmax and δmin = (k2* − k1)·δmax/(k2* + kc).
    let law = law(params(true));
    let mut hist = ContactHistory::default();

    // Virgin loading: k1 δ, and δmax follows δ.
    for overlap in [0.002, 0.006, 0.01] {
        assert_force(press(&law, &mut hist, overlap), K1 * overlap);
        assert_length(max_overlap(params(true), &hist), overlap);
    }
    let dmax = 0.01;
    let d0 = (1.0 - K1 / K2) * dmax;

    // Unloading and reloading below δmax: the reversible line k2*(δ − δ0).
    for overlap in [0.009, 0.0095, 0.0085, d0] {
        assert_force(press(&law, &mut hist, overlap), K2 * (overlap - d0));
        assert_length(max_overlap(params(true), &hist), dmax);
    }
    assert_force(press(&law, &mut hist, d0), 0.0);

    // Tensile part of the line down to δmin, where it meets −kc δ.
    let dmin = (K2 - K1) * dmax / (K2 + KC);
    assert_force(
        press(&law, &mut hist, 0.5 * (d0 + dmin)),
        K2 * (0.5 * (d0 + dmin) - d0),
    );
    assert_force(press(&law, &mut hist, dmin), -KC * dmin);

    // Below δmin: the adhesive branch −kc δ, followed all the way down, with
    // δmax moved so that the un/reloading line passes through the current point.
    for overlap in [0.9 * dmin, 0.004, 0.002] {
        assert_force(press(&law, &mut hist, overlap), -KC * overlap);
        let shifted = (K2 + KC) / (K2 - K1) * overlap;
        assert_length(max_overlap(params(true), &hist), shifted);
    }

    // Reloading from the adhesive branch starts a new, lower line, which
    // meets the virgin line k1 δ at the new δmax; beyond it, virgin loading.
    let dmax_new = (K2 + KC) / (K2 - K1) * 0.002;
    let d0_new = (1.0 - K1 / K2) * dmax_new;
    assert_force(press(&law, &mut hist, 0.0025), K2 * (0.0025 - d0_new));
    assert_force(press(&law, &mut hist, dmax_new), K1 * dmax_new);
    assert_force(press(&law, &mut hist, 0.005), K1 * 0.005);
}

#[test]
fn unloading_stiffness_grows_with_the_maximum_overlap() {
    // MercuryDPM's law: k2 = k1 + (k2* − k1)·δmax/δ*, δ0 = (1 − k1/k2)·δmax.
    let law = law(params(false));
    let mut hist = ContactHistory::default();
    let dmax = 0.01;
    assert_force(press(&law, &mut hist, dmax), K1 * dmax);
    let k2 = K1 + (K2 - K1) * dmax / DSTAR;
    let d0 = (1.0 - K1 / k2) * dmax;
    assert!(k2 > K1 && k2 < K2);
    assert_force(press(&law, &mut hist, 0.008), k2 * (0.008 - d0));
    assert_force(press(&law, &mut hist, d0), 0.0);
    let normal = HystereticNormal::new(params(false)).unwrap();
    let reported = normal.plastic_overlap(hist.max_overlap, RADIUS / 2.0);
    assert!((reported - d0).abs() <= 4.0 * f64::EPSILON * d0);
    let dmin = (k2 - K1) * dmax / (k2 + KC);
    assert_force(press(&law, &mut hist, dmin), -KC * dmin);

    // The switch onto the adhesive branch: f = −kc δ, δmax lowered with the
    // k2 of the old δmax (MercuryDPM's QUIRK, kept).
    let overlap = 0.002;
    assert_force(press(&law, &mut hist, overlap), -KC * overlap);
    let dmax_new = (k2 + KC) / (k2 - K1) * overlap;
    assert_length(max_overlap(params(false), &hist), dmax_new);

    // The next call recomputes k2 from the lowered δmax: its line is softer,
    // so at a slightly smaller overlap the force lies on it, above −kc δ.
    let k2_new = K1 + (K2 - K1) * dmax_new / DSTAR;
    let d0_new = (1.0 - K1 / k2_new) * dmax_new;
    let f = press(&law, &mut hist, 0.0018);
    assert_force(f, k2_new * (0.0018 - d0_new));
    assert!(f > -KC * 0.0018);
}

#[test]
fn beyond_the_fluid_overlap_the_plastic_overlap_is_capped() {
    let law = law(params(false));
    let mut hist = ContactHistory::default();
    // Loading crosses δ*: k1 δ up to δ*, then k2*(δ − φ 2R_eff), continuous at δ*.
    assert_force(press(&law, &mut hist, 0.02), K1 * 0.02);
    assert_force(press(&law, &mut hist, DSTAR), K1 * DSTAR);
    let plastic = PHI * RADIUS;
    assert_force(K2 * (DSTAR - plastic), K1 * DSTAR);
    for overlap in [0.035, 0.04, 0.03, plastic] {
        assert_force(press(&law, &mut hist, overlap), K2 * (overlap - plastic));
        assert_eq!(hist.max_overlap, 1.0, "δmax = δ*");
    }
}

#[test]
fn lowering_the_penetration_depth_moves_the_plastic_overlap_back() {
    let mut law = law(params(false));
    let mut hist = ContactHistory::default();
    press(&law, &mut hist, 0.04);
    // Chemical loading halves φ: δ* and the plastic overlap φ 2R_eff halve,
    // so the contact now pushes with k2*(δ − φ' 2R_eff).
    let phi = PHI / 2.0;
    law.set_penetration_depth_max(phi).unwrap();
    assert_force(press(&law, &mut hist, 0.03), K2 * (0.03 - phi * RADIUS));
    assert_eq!(hist.max_overlap, 1.0, "δmax = the new δ*");
}

#[test]
fn raising_the_penetration_depth_carries_the_plastic_overlap_with_it() {
    // A bond past the fluid limit keeps its place on the law when the pore
    // fluid changes: doubling φ doubles δ* and its rest overlap φ·2R_eff, so
    // at an overlap between the old and the new rest overlap it now pulls
    // (k2*(δ − 2φ·2R_eff) < 0, above the adhesive limit −kc δ) instead of
    // pushing, and the pair closes in. With δmax kept in metres it would sit
    // below the new δ*, on a softer line with a smaller rest overlap, and
    // push the pair apart.
    let mut law = law(params(false));
    let mut hist = ContactHistory::default();
    press(&law, &mut hist, 0.04);
    law.set_penetration_depth_max(2.0 * PHI).unwrap();
    let overlap = 0.045;
    let f = press(&law, &mut hist, overlap);
    assert_force(f, K2 * (overlap - 2.0 * PHI * RADIUS));
    assert!(f < 0.0 && f > -KC * overlap, "{f}");
    assert_eq!(hist.max_overlap, 1.0);
}

#[test]
fn degenerate_parameters_give_plain_elasticity() {
    // φ = 0: δ* = 0, the limit φ → 0 of the law, elastic with k2*.
    let law_phi0 = law(HystereticParams {
        penetration_depth_max: 0.0,
        ..params(false)
    });
    // k2* = k1: δ* = +∞, elastic with k1.
    let law_k1 = law(HystereticParams {
        k2_max: K1,
        ..params(false)
    });
    for (law, k) in [(law_phi0, K2), (law_k1, K1)] {
        let mut hist = ContactHistory::default();
        for overlap in [1e-6, 0.01, 0.05, 0.02, 1e-6] {
            let f = press(&law, &mut hist, overlap);
            assert!(f.is_finite());
            assert_force(f, k * overlap);
        }
    }
}

#[test]
fn viscous_term_in_both_damping_conventions() {
    let (gamma, m, v_n) = (3.0, 2.0, -0.4);
    for (damping, c) in [
        (Damping::Absolute(gamma), gamma),
        (Damping::PerEffectiveMass(gamma), gamma * m / 2.0),
    ] {
        let law = law(HystereticParams {
            damping,
            ..params(false)
        });
        let kin = equal_spheres(RADIUS, m, 0.01, Vec3::x(), Vec3::x() * v_n);
        let f = law.force(&kin, &mut ContactHistory::default(), 1e-3);
        // Approaching (v_n < 0) adds repulsion c|v_n| to the elastic k1 δ.
        assert_force(f.normal_force, K1 * 0.01 - c * v_n);
        assert_eq!(f.force, Vec3::x() * f.normal_force);
    }
}

#[test]
fn no_force_and_no_history_change_without_overlap() {
    let law = law(params(false));
    let mut hist = ContactHistory {
        max_overlap: 0.01,
        ..Default::default()
    };
    for overlap in [0.0, -1e-3] {
        let f = press(&law, &mut hist, overlap);
        assert_eq!(f, 0.0);
        assert_eq!(hist.max_overlap, 0.01);
    }
}

#[test]
fn invalid_parameters_are_rejected_by_name() {
    let cases = [
        (
            "normal.k1",
            HystereticParams {
                k1: 0.0,
                ..params(false)
            },
        ),
        (
            "normal.k2_max",
            HystereticParams {
                k2_max: 50.0,
                ..params(false)
            },
        ),
        (
            "normal.kc",
            HystereticParams {
                kc: -1.0,
                ..params(false)
            },
        ),
        (
            "normal.penetration_depth_max",
            HystereticParams {
                penetration_depth_max: 1.5,
                ..params(false)
            },
        ),
        (
            "normal.penetration_depth_max",
            HystereticParams {
                penetration_depth_max: f64::NAN,
                ..params(false)
            },
        ),
        (
            "normal.damping",
            HystereticParams {
                damping: Damping::Absolute(-1.0),
                ..params(false)
            },
        ),
    ];
    for (name, p) in cases {
        match HystereticNormal::new(p) {
            Err(e @ LawError::Parameter { name: got, .. }) => {
                assert_eq!(got, name);
                assert!(e.to_string().contains(name));
            }
            other => panic!("expected an error on {name}, got {other:?}"),
        }
    }
    let mut law = law(params(false));
    assert!(law.set_penetration_depth_max(-0.1).is_err());
    assert_eq!(
        law,
        self::law(params(false)),
        "a rejected φ leaves the law unchanged"
    );
}
