//! The criterion's parts against known answers: the calibrator's evidence against a
//! closed-form Gaussian integral, absorbability on effects the base can and cannot
//! mimic, and the refusals of bad input.

use smectite_calib::{Parameter, SimCurve, Target};
use smectite_discover::absorb::{EstimatedAt, Reference, absorbability, prior_centre};
use smectite_discover::candidate::{ANALYTIC, analytic_catalogue, select};
use smectite_discover::testbed::{AnalyticBed, TRUTH, base_parameters, noise, target};
use smectite_discover::{
    Calibrator, DiscoverySettings, FilterCalibrator, LaplaceImportance, NoiseModel, Point, Problem,
    Simulator, Variant, discover,
};

/// A straight line `y = a + b t` at `t = 1..=8`, deterministic (no seed dependence).
struct Line;

const T: [f64; 8] = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0];

impl Simulator for Line {
    fn simulate(&self, _: Variant<'_>, p: Point<'_>, _: u64) -> Option<SimCurve> {
        let (a, b) = (p.get("a")?, p.get("b")?);
        Some(SimCurve {
            x: T.to_vec(),
            y: T.iter().map(|t| a + b * t).collect(),
        })
    }
}

/// A line fit with its exact evidence under `noise`. With a model linear in its
/// parameters, relative residuals are linear too, so the likelihood is exactly Gaussian in
/// the unit cube: `Z = L_max (2π)^{d/2} det(H)^{-1/2}` (H = JᵀΣ⁻¹J, J the Jacobian of the
/// relative residuals in unit coordinates, Σ their covariance built here as a dense
/// matrix), the prior being 1 on the cube and the posterior far inside it (its std is
/// under 1 % of the box, so the mass outside is below 1e-20). Returns the parameters,
/// target, exact ln Z and the exact posterior mean of `a` with its std.
fn line_problem(noise: &NoiseModel) -> (Vec<Parameter>, Target, f64, (f64, f64)) {
    let params = vec![
        Parameter::linear("a", 0.0, 2.0),
        Parameter::linear("b", 0.0, 1.0),
    ];
    let (a0, b0) = (1.0, 0.3);
    // Data off the line by a fixed pattern, so the best fit is not exact.
    let y: Vec<f64> = T
        .iter()
        .enumerate()
        .map(|(i, t)| (a0 + b0 * t) * (1.0 + 0.004 * if i % 2 == 0 { 1.0 } else { -1.0 }))
        .collect();
    let target = Target {
        x: T.to_vec(),
        y: y.clone(),
        y_err: None,
    };
    // Σ = (observation² + simulator² − common²) I + common² 1 1ᵀ.
    let common2 = noise.common.powi(2);
    let independent2 = noise.total().powi(2) - common2;
    let sigma = nalgebra::DMatrix::from_fn(8, 8, |i, k| {
        common2 + if i == k { independent2 } else { 0.0 }
    });
    let sigma_inv = sigma.clone().try_inverse().unwrap();
    // Jacobian of r_i = (a + b t − y_i)/|y_i| in unit coordinates (a = 2u, b = v).
    let j = nalgebra::DMatrix::from_fn(8, 2, |i, k| if k == 0 { 2.0 } else { T[i] } / y[i].abs());
    let h = j.transpose() * &sigma_inv * &j;
    let r = nalgebra::DVector::from_fn(8, |i, _| -y[i] / y[i].abs());
    // Generalised least squares: H u* = −JᵀΣ⁻¹r0, r0 the residuals at u = 0.
    let u_star = h
        .clone()
        .lu()
        .solve(&(-(j.transpose() * &sigma_inv * &r)))
        .unwrap();
    let res = &j * &u_star + &r;
    let norm: f64 = y.iter().map(|v| v.abs().ln()).sum::<f64>()
        + 0.5 * sigma.determinant().ln()
        + 4.0 * (2.0 * std::f64::consts::PI).ln();
    let ln_l_max = -0.5 * (res.transpose() * &sigma_inv * &res)[(0, 0)] - norm;
    let exact = ln_l_max + (2.0 * std::f64::consts::PI).ln() - 0.5 * h.determinant().ln();
    let cov = h.try_inverse().unwrap();
    (
        params,
        target,
        exact,
        (2.0 * u_star[0], 2.0 * cov[(0, 0)].sqrt()),
    )
}

/// The line's independent noise.
fn independent() -> NoiseModel {
    NoiseModel::independent(0.004, 0.0)
}

/// A common mode of 0.95 % in a 1 % simulator scatter, with 0.4 % measurement noise: the
/// curve's whole scale is five times freer than its shape.
fn common_mode() -> NoiseModel {
    NoiseModel {
        common: 0.0095,
        ..NoiseModel::independent(0.004, 0.01)
    }
}

/// Checks one calibrator on the line: ln Z within 3 of its own standard errors plus
/// `slack`, the draws' mean of `a` within `z_max` posterior stds of the exact mean.
fn check_line(cal: &dyn Calibrator, noise: &NoiseModel, slack: f64, z_max: f64) {
    let (params, target, exact, (mean_a, std_a)) = line_problem(noise);
    let c = cal
        .calibrate(
            &Line,
            Variant {
                kind: "line",
                effect: None,
            },
            &params,
            &target,
            noise,
            3,
        )
        .unwrap();
    let err = (c.log_evidence.value - exact).abs();
    assert!(
        err < 3.0 * c.log_evidence.se + slack,
        "ln Z {} vs exact {exact} (se {})",
        c.log_evidence.value,
        c.log_evidence.se
    );
    let got: f64 = c.draws.iter().map(|d| d[0]).sum::<f64>() / c.draws.len() as f64;
    eprintln!(
        "ln Z error {err:.3} (se {:.3}), mean z {:.2}, ESS {:.0}, runs {}",
        c.log_evidence.se,
        (got - mean_a) / std_a,
        c.ess,
        c.runs
    );
    assert!(
        (got - mean_a).abs() < z_max * std_a,
        "{got} vs {mean_a} ± {std_a}"
    );
}

/// The Laplace proposal is exact here; 0.05 covers the 0.1 defensive share's excess
/// variance on 600 samples; 400 draws put the mean within 0.05 std by chance, 0.3 leaves
/// room for the resampling.
#[test]
fn laplace_importance_evidence_matches_the_gaussian_integral() {
    check_line(&LaplaceImportance::default(), &independent(), 0.05, 0.3);
    check_line(&LaplaceImportance::default(), &common_mode(), 0.05, 0.3);
}

/// The filter's evidence (at most 8 × 40 runs, σ fixed to the noise model) on the same integral:
/// 0.5 is the filter issue's own bound on |ln Z − exact|; its goal for the mean is a
/// median |z| ≤ 0.3 over seeds, and one seed may sit further out, so 1 std here.
#[test]
fn filter_evidence_matches_the_gaussian_integral() {
    check_line(&FilterCalibrator::default(), &independent(), 0.5, 1.0);
}

/// The same bounds under a common mode: the filter scores whitened residuals at σ = 1,
/// and its ln Z must still be the correlated Gaussian's integral, log-determinant included.
#[test]
fn filter_evidence_matches_the_gaussian_integral_under_a_common_mode() {
    check_line(&FilterCalibrator::default(), &common_mode(), 0.5, 1.0);
}

fn absorb(name: &str) -> f64 {
    let c = analytic_catalogue()
        .into_iter()
        .find(|c| c.name == name)
        .unwrap();
    let t = target(None, 0);
    let centre = prior_centre(&c);
    let reference = Reference {
        at: EstimatedAt::PriorCentre,
        base: &TRUTH,
        effect: &centre,
    };
    absorbability(
        &AnalyticBed,
        ANALYTIC,
        &base_parameters(),
        reference,
        &c,
        &t,
        &noise(),
        &[1, 2],
        80,
        6.0,
    )
    .unwrap()
    .delta_chi2
}

/// `bond_stress` is exactly a larger p_c: the re-fit reaches it (Δχ² ≪ 1). `hardening`
/// and `second_porosity` bend the curve where λ and p_c cannot: the re-fit leaves far
/// more than the evidence threshold of 6.
#[test]
fn absorbability_separates_a_reparametrisation_from_a_new_shape() {
    assert!(absorb("bond_stress") < 0.5, "{}", absorb("bond_stress"));
    assert!(absorb("hardening") > 20.0, "{}", absorb("hardening"));
    assert!(
        absorb("second_porosity") > 20.0,
        "{}",
        absorb("second_porosity")
    );
}

fn problem(target: Target) -> Problem {
    Problem {
        kind: ANALYTIC.into(),
        base: base_parameters(),
        target,
        candidates: analytic_catalogue(),
    }
}

#[test]
fn a_target_with_too_few_points_is_refused_naming_the_field() {
    let full = target(None, 0);
    let short = Target {
        x: full.x[..3].to_vec(),
        y: full.y[..3].to_vec(),
        y_err: None,
    };
    let err = discover(
        &AnalyticBed,
        &LaplaceImportance::default(),
        &problem(short),
        &DiscoverySettings::new(noise()),
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.starts_with("target: 3 points; expected at least 4"),
        "{err}"
    );
}

#[test]
fn a_candidate_reusing_a_base_parameter_and_bad_noise_are_refused() {
    let mut p = problem(target(None, 0));
    p.candidates[1].extra[0].prior.name = "p_c".into();
    let err = discover(
        &AnalyticBed,
        &LaplaceImportance::default(),
        &p,
        &DiscoverySettings::new(noise()),
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.starts_with("discover.candidates[1]: `second_porosity` adds `p_c`"),
        "{err}"
    );
    let settings = DiscoverySettings::new(NoiseModel::independent(f64::NAN, 0.0));
    let err = discover(
        &AnalyticBed,
        &LaplaceImportance::default(),
        &problem(target(None, 0)),
        &settings,
    )
    .unwrap_err()
    .to_string();
    assert!(err.starts_with("noise.observation"), "{err}");
    let err = select(&analytic_catalogue(), ANALYTIC, Some(&["cohesion".into()]))
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("discover.candidates[0]: unknown candidate `cohesion`"),
        "{err}"
    );
}

#[test]
fn a_candidate_the_model_kind_cannot_take_is_refused_by_the_driver_too() {
    let mut p = problem(target(None, 0));
    p.candidates
        .push(smectite_discover::candidate::dem_catalogue().remove(1));
    let err = discover(
        &AnalyticBed,
        &LaplaceImportance::default(),
        &p,
        &DiscoverySettings::new(noise()),
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.starts_with("discover.candidates[3]: candidate `rolling_resistance` cannot extend model kind `analytic`"),
        "{err}"
    );
}
