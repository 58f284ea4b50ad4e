//! Sliding friction (thesis eq. 2.6, `mercurydpm-algorithms.md` §2.3) and
//! rolling resistance (§2.4) as pure functions of prescribed kinematics.

use crate::contact_support;

use contact_support::equal_spheres;
use smectite_dem::Vec3;
use smectite_dem::contact::{
    ContactHistory, ContactLaw, Damping, HystereticNormal, HystereticParams, LawError,
    LinearNormal, PairKinematics, RollingResistance, SlidingFriction, SlidingParams,
    SpringRotation,
};

const RADIUS: f64 = 1e-3;
const MASS: f64 = 1e-5;
const K: f64 = 1e4;
const OVERLAP: f64 = 1e-5;
const FN: f64 = K * OVERLAP;
const KT: f64 = 5e3;
const MU: f64 = 0.5;
const V: f64 = 1e-3;
const DT: f64 = 1e-5;
/// Steps for the elastic spring to reach the Coulomb limit μ f_n = k_t n v dt.
const STICK_STEPS: f64 = MU * FN / (KT * V * DT);

/// The spring is a sum of n equal increments and the force one product of it:
/// n roundings of relative size ε at most, 1e-12 covers n up to ~4000.
const SUMMATION: f64 = 1e-12;

fn normal() -> LinearNormal {
    LinearNormal::new(K, Damping::NONE).unwrap()
}

fn sliding(params: SlidingParams) -> SlidingFriction {
    SlidingFriction::try_from(params).unwrap()
}

fn params() -> SlidingParams {
    SlidingParams {
        stiffness: KT,
        damping: Damping::NONE,
        friction: MU,
        static_friction: None,
    }
}

/// The contact point of P slides along +x at speed `v` over a fixed normal z.
/// The centres do not move (the slip comes from spin), so the normal does
/// not turn and the first-order rotation term vanishes.
fn slipping(v: f64) -> PairKinematics {
    PairKinematics {
        v_centres: Vec3::zeros(),
        ..equal_spheres(RADIUS, MASS, OVERLAP, Vec3::z(), Vec3::x() * v)
    }
}

fn assert_rel(actual: f64, expected: f64, tol: f64) {
    assert!(
        (actual - expected).abs() <= tol * expected.abs(),
        "{actual} differs from {expected} by more than {tol} relative"
    );
}

#[test]
fn block_pushed_sideways_sticks_then_slides_at_the_coulomb_limit() {
    for rotation in [
        SpringRotation::FirstOrder,
        SpringRotation::Projection,
        SpringRotation::RotationKeepingLength,
    ] {
        let law = ContactLaw::new(normal())
            .with_sliding(sliding(params()))
            .with_spring_rotation(rotation);
        let mut hist = ContactHistory::default();
        let kin = slipping(V);
        let stick = STICK_STEPS.floor() as usize;
        // Sticking: the spring stretches by v dt per step, F_t = −k_t n v dt.
        for n in 1..=stick {
            let f = law.force(&kin, &mut hist, DT);
            assert_rel(f.normal_force, FN, 1e-15);
            assert_rel(-f.force.x, KT * n as f64 * V * DT, SUMMATION);
            assert_eq!((f.force.y, f.force.z), (0.0, FN));
            let energy =
                0.5 * K * OVERLAP * OVERLAP + 0.5 * KT * hist.sliding_spring.norm_squared();
            assert_rel(f.elastic_energy, energy, 1e-15);
        }
        // Sliding: |F_t| stays at μ f_n and the spring at μ f_n / k_t.
        for _ in 0..2 * stick {
            let f = law.force(&kin, &mut hist, DT);
            assert_rel(-f.force.x, MU * FN, 1e-15);
            assert_rel(hist.sliding_spring.x, MU * FN / KT, 1e-15);
        }
        // Reversing the push unloads the spring elastically at once.
        let back = slipping(-V);
        for n in 1..=stick {
            let f = law.force(&back, &mut hist, DT);
            // Absolute tolerance: the force passes through 0 here.
            let expected = -MU * FN + KT * n as f64 * V * DT;
            assert!((f.force.x - expected).abs() <= SUMMATION * MU * FN);
        }
    }
}

#[test]
fn tangential_dissipation_adds_to_the_spring_while_sticking() {
    let gamma = 2.0;
    let law = ContactLaw::new(normal()).with_sliding(sliding(SlidingParams {
        damping: Damping::Absolute(gamma),
        ..params()
    }));
    let mut hist = ContactHistory::default();
    let f = law.force(&slipping(V), &mut hist, DT);
    // Eq. 2.6: f_t = −k_t ξ − γ_t v_t with ξ = v dt after one step.
    assert_rel(-f.force.x, KT * V * DT + gamma * V, 1e-15);
}

#[test]
fn static_friction_holds_until_its_own_limit() {
    let mu_s = 0.8;
    let law = ContactLaw::new(normal()).with_sliding(sliding(SlidingParams {
        static_friction: Some(mu_s),
        ..params()
    }));
    let mut hist = ContactHistory::default();
    let kin = slipping(V);
    let mut peak: f64 = 0.0;
    for _ in 0..(mu_s * FN / (KT * V * DT)).floor() as usize {
        peak = peak.max(-law.force(&kin, &mut hist, DT).force.x);
    }
    // Past μ f_n but not past μ_s f_n the contact still sticks...
    assert!(peak > MU * FN && peak <= mu_s * FN);
    // ...and the first step beyond μ_s f_n drops the force to μ f_n.
    let f = law.force(&kin, &mut hist, DT);
    assert_rel(-f.force.x, MU * FN, 1e-15);
}

#[test]
fn adhesive_contact_has_a_friction_cone_of_its_tensile_force() {
    // A hysteretic contact loaded, then pulled onto its adhesive branch.
    let hyst = HystereticNormal::new(HystereticParams {
        k1: K,
        k2_max: 5.0 * K,
        kc: K,
        penetration_depth_max: 0.05,
        damping: Damping::NONE,
        constant_unloading_stiffness: true,
    })
    .unwrap();
    let law = ContactLaw::new(hyst).with_sliding(sliding(params()));
    let mut hist = ContactHistory::default();
    let at = |overlap: f64, v: f64, hist: &mut ContactHistory| {
        let kin = PairKinematics {
            overlap,
            ..slipping(v)
        };
        law.force(&kin, hist, DT)
    };
    at(1e-5, 0.0, &mut hist);
    hist.sliding_spring = Vec3::zeros();
    let pulled = 1e-6;
    let f = at(pulled, 0.0, &mut hist);
    assert_rel(f.normal_force, -K * pulled, 1e-12);
    // Push sideways far beyond the limit in one step: truncated to μ|f_n|.
    let f = at(pulled, 1.0, &mut hist);
    assert!(f.normal_force < 0.0);
    assert_rel(f.force.x.abs(), MU * f.normal_force.abs(), 1e-15);
}

#[test]
fn viscous_friction_without_a_spring_is_coulomb_limited() {
    let gamma = 20.0;
    let law = ContactLaw::new(normal()).with_sliding(sliding(SlidingParams {
        stiffness: 0.0,
        damping: Damping::Absolute(gamma),
        ..params()
    }));
    let slow = MU * FN / gamma / 2.0;
    let f = law.force(&slipping(slow), &mut ContactHistory::default(), DT);
    assert_rel(-f.force.x, gamma * slow, 1e-15);
    let f = law.force(&slipping(4.0 * slow), &mut ContactHistory::default(), DT);
    assert_rel(-f.force.x, MU * FN, 1e-15);
}

#[test]
fn springs_follow_a_rigidly_turning_contact() {
    // The pair turns as a rigid body at rate Ω about y: v_rel = 0 at the
    // contact, the centres move with v_P − v_I = Ω × (d n). A spring set
    // along x must turn with the pair, n → (sin θ, 0, cos θ), ξ → |ξ|(cos θ, 0, −sin θ).
    let (omega, steps, dt) = (10.0, 10_000, 5e-6);
    let theta = omega * steps as f64 * dt;
    let xi0 = 1e-6;
    for rotation in [
        SpringRotation::FirstOrder,
        SpringRotation::Projection,
        SpringRotation::RotationKeepingLength,
    ] {
        let mut xi = Vec3::x() * xi0;
        let law = ContactLaw::new(normal())
            .with_sliding(sliding(SlidingParams {
                friction: 1e20,
                ..params()
            }))
            .with_spring_rotation(rotation);
        for s in 1..=steps {
            let angle = omega * s as f64 * dt;
            let n = Vec3::new(angle.sin(), 0.0, angle.cos());
            let mut kin = equal_spheres(RADIUS, MASS, OVERLAP, n, Vec3::zeros());
            kin.v_centres = (Vec3::y() * omega).cross(&(n * kin.distance));
            let mut hist = ContactHistory {
                sliding_spring: xi,
                ..Default::default()
            };
            law.force(&kin, &mut hist, dt);
            xi = hist.sliding_spring;
            if rotation != SpringRotation::FirstOrder {
                // Projection keeps ξ in the tangent plane to rounding.
                assert!(xi.dot(&n).abs() <= 4.0 * f64::EPSILON * xi0);
            }
            if rotation == SpringRotation::RotationKeepingLength {
                // ...and the rescaling keeps its length, to a few roundings per step.
                assert!((xi.norm() / xi0 - 1.0).abs() <= 8.0 * f64::EPSILON * s as f64);
            }
        }
        let exact = Vec3::new(theta.cos(), 0.0, -theta.sin()) * xi0;
        // All schemes are first order: per step the length changes by a
        // factor 1 ± (Ω dt)²/2 (explicit Euler rotation grows it, projection
        // shrinks it, the rescaling keeps it), so over θ/(Ω dt) steps by
        // θ Ω dt/2 relative; and the projections lag by one step, Ω dt.
        // Bound: 2 θ Ω dt.
        let tol = 2.0 * theta * omega * dt * xi0;
        assert!(
            (xi - exact).norm() <= tol,
            "{rotation:?}: {xi:?} vs {exact:?}"
        );
    }
}

#[test]
fn no_friction_and_no_spring_change_without_normal_force() {
    // A damped contact can have f_n = 0 exactly while receding: k δ = c v_n.
    let c = 1.0;
    let law = ContactLaw::new(LinearNormal::new(K, Damping::Absolute(c)).unwrap())
        .with_sliding(sliding(params()));
    let mut kin = slipping(V);
    kin.v_rel.z = K * OVERLAP / c;
    let mut hist = ContactHistory {
        sliding_spring: Vec3::x() * 1e-7,
        ..Default::default()
    };
    let f = law.force(&kin, &mut hist, DT);
    assert_eq!(f.normal_force, 0.0);
    assert_eq!(f.force, Vec3::zeros());
    assert_eq!(hist.sliding_spring, Vec3::x() * 1e-7);
}

#[test]
fn rolling_torque_grows_elastically_then_is_limited() {
    let (kr, mu_r, omega) = (2e3, 0.1, 0.5);
    let law = ContactLaw::new(normal())
        .with_rolling(RollingResistance::new(kr, Damping::NONE, mu_r).unwrap());
    let mut kin = equal_spheres(RADIUS, MASS, OVERLAP, Vec3::z(), Vec3::zeros());
    kin.w_rel = Vec3::y() * omega;
    let diameter = 2.0 * kin.r_eff;
    // Rolling velocity v_r = −2R_eff n × ω = 2R_eff ω x; torque 2R_eff n × (−k_r ξ_r).
    let per_step = kr * diameter * omega * DT;
    let limit = mu_r * FN;
    let stick = (limit / per_step).floor() as usize;
    let mut hist = ContactHistory::default();
    for n in 1..=stick {
        let f = law.force(&kin, &mut hist, DT);
        // The torque opposes the relative rotation.
        assert_rel(-f.torque.y, diameter * per_step * n as f64, SUMMATION);
        assert_eq!((f.torque.x, f.torque.z), (0.0, 0.0));
        // Rolling resistance adds no force.
        assert_eq!(f.force, Vec3::z() * FN);
    }
    for _ in 0..stick {
        let f = law.force(&kin, &mut hist, DT);
        assert_rel(-f.torque.y, diameter * limit, 1e-15);
    }
    // Off by default: the same spin without rolling resistance gives no torque.
    let plain = ContactLaw::new(normal());
    assert_eq!(
        plain.force(&kin, &mut ContactHistory::default(), DT).torque,
        Vec3::zeros()
    );
}

#[test]
fn invalid_friction_parameters_are_rejected_by_name() {
    let cases = [
        (
            "sliding.stiffness",
            SlidingParams {
                stiffness: -1.0,
                ..params()
            },
        ),
        (
            "sliding.friction",
            SlidingParams {
                friction: 0.0,
                ..params()
            },
        ),
        (
            "sliding.static_friction",
            SlidingParams {
                static_friction: Some(0.1),
                ..params()
            },
        ),
        (
            "sliding.damping",
            SlidingParams {
                stiffness: 0.0,
                ..params()
            },
        ),
    ];
    for (name, p) in cases {
        match SlidingFriction::try_from(p) {
            Err(LawError::Parameter { name: got, .. }) => assert_eq!(got, name),
            other => panic!("expected an error on {name}, got {other:?}"),
        }
    }
    assert!(matches!(
        RollingResistance::new(0.0, Damping::NONE, 0.1),
        Err(LawError::Parameter {
            name: "rolling.stiffness",
            ..
        })
    ));
    assert!(matches!(
        RollingResistance::new(1.0, Damping::NONE, -0.1),
        Err(LawError::Parameter {
            name: "rolling.friction",
            ..
        })
    ));
}
