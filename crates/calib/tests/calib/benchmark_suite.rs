//! A small version of the benchmark suite (`smectite_calib::benchmark`, the example
//! `calibration_benchmark` runs it over many seeds): one seed per problem, 5 × 56 calls, the
//! known noise. Single-seed bounds are wider than the goal on medians over ten seeds
//! (median |z| ≤ 0.3, std ratio in [0.7, 1.4], mode mass within 0.1, |ln Z error| ≤ 0.5):
//! here |z| < 1, std ratio in [0.5, 1.6], mode masses within 0.15, |ln Z error| < 0.6 and
//! within 3 of its standard error, and an ESS the filter does not flag as low.

use smectite_calib::benchmark::{self, Problem};
use smectite_calib::{
    FilterSettings, PosteriorSummary, SigmaRule, SimCurve, Target, calibrate, next_iteration, start,
};

/// The suite, built once (its quadratures take a second).
fn suite() -> &'static [Problem] {
    static SUITE: std::sync::OnceLock<Vec<Problem>> = std::sync::OnceLock::new();
    SUITE.get_or_init(benchmark::suite)
}

fn problem(name: &str) -> &'static Problem {
    suite().iter().find(|p| p.name == name).unwrap()
}

fn run(p: &Problem, seed: u64) -> smectite_calib::Calibration {
    let settings = FilterSettings {
        seed,
        samples_per_iteration: 56,
        max_iterations: 5,
        sigma_rule: SigmaRule::Fixed { sigma: p.sigma },
        ..FilterSettings::default()
    };
    calibrate(&p.params, &settings, &p.target, |x, s| p.simulate(x, s)).unwrap()
}

fn assert_within_bounds(p: &Problem, post: &PosteriorSummary) {
    let sc = benchmark::score(p, post);
    for (k, (z, r)) in sc.abs_z.iter().zip(&sc.std_ratio).enumerate() {
        assert!(
            *z < 1.0 && (0.5..1.6).contains(r),
            "{} entry {k}: |z| {z}, std ratio {r}",
            p.name
        );
    }
    assert!(
        sc.mode_mass_err < 0.15,
        "{}: mode mass error {}",
        p.name,
        sc.mode_mass_err
    );
    let err = sc.log_evidence_err.expect("fixed σ defines the evidence");
    let z = sc.log_evidence_z.expect("with its standard error");
    assert!(
        err.abs() < 0.6 && z.abs() < 3.0,
        "{}: ln Z error {err} ({z} se)",
        p.name
    );
    assert!(!post.low_ess, "{}: ESS {}", p.name, post.ess);
}

#[test]
fn every_problem_meets_single_seed_bounds() {
    for p in suite() {
        let run = run(p, 0);
        assert_eq!(run.calls, 280, "{}", p.name);
        assert_within_bounds(p, run.posterior());
    }
}

#[test]
fn mirror_modes_are_reported_with_their_masses() {
    let p = problem("mirror_modes");
    let exact = p.exact.modes.as_ref().unwrap();
    // The exact modes sit at a ≈ ±1 with unequal masses.
    assert!(exact.modes[0].1 < -0.5 && exact.modes[1].1 > 0.5);
    assert!((exact.modes[0].0 + exact.modes[1].0 - 1.0).abs() < 1e-12);
    let run = run(p, 0);
    let reported = &run.posterior().modes;
    let a = reported.iter().find(|m| m.name == "a").expect("modes of a");
    assert_eq!(a.modes.len(), 2);
    for (got, want) in a.modes.iter().zip(&exact.modes) {
        assert!((got.mass - want.0).abs() < 0.15, "{got:?} vs {want:?}");
        assert!((got.mean - want.1).abs() < want.2, "{got:?} vs {want:?}");
    }
    // b is unimodal and gets no modes.
    assert!(reported.iter().all(|m| m.name != "b"));
}

#[test]
fn the_weak_parameter_keeps_its_prior_width_exactly_and_in_the_filter() {
    // c moves the curve by at most a third of the noise: its exact posterior is within 5 % of
    // the uniform prior's std 1/sqrt(12), and the filter's must be too (within 20 %).
    let p = problem("weak_parameter");
    let prior_std = 1.0 / 12f64.sqrt();
    assert!(
        (p.exact.std[2] / prior_std - 1.0).abs() < 0.05,
        "{}",
        p.exact.std[2]
    );
    let post = run(p, 0);
    assert!((post.posterior().scaled_std[2] / prior_std - 1.0).abs() < 0.2);
}

#[test]
fn the_driver_replays_with_its_seed_and_hands_distinct_run_seeds() {
    let p = problem("stochastic");
    let (a, b) = (run(p, 3), run(p, 3));
    assert_eq!(a.state, b.state);
    assert_eq!(a.posteriors.len(), 5);
    assert_ne!(run(p, 4).state.samples[0].unit, a.state.samples[0].unit);
    // The stochastic simulator differs between run seeds at the same parameters.
    let x = [0.3, 0.7];
    assert_ne!(p.simulate(&x, 1), p.simulate(&x, 2));
    let seeds: std::collections::BTreeSet<u64> =
        (0..280).map(|i| smectite_calib::run_seed(3, i)).collect();
    assert_eq!(seeds.len(), 280);
}

#[test]
fn a_run_that_covers_no_target_point_weighs_no_more_than_the_worst_covering_run() {
    // Target at x = 10, 20, 40. Run 0 fits exactly, run 1 is 5 % off, run 2 is a curve at
    // x = 50..60 only, whose held-flat value equals the data at 40 (misfit small on its own).
    let t = Target {
        x: vec![10.0, 20.0, 40.0],
        y: vec![1.0, 1.0, 1.0],
        y_err: None,
    };
    let settings = FilterSettings {
        samples_per_iteration: 3,
        max_iterations: 1,
        sigma_rule: SigmaRule::Fixed { sigma: 1e-2 },
        ..FilterSettings::default()
    };
    let params = [smectite_calib::Parameter::linear("a", 0.0, 1.0)];
    let (s0, _) = start(&params, &settings, &t).unwrap();
    let results = vec![
        Some(SimCurve {
            x: t.x.clone(),
            y: vec![1.0; 3],
        }),
        Some(SimCurve {
            x: t.x.clone(),
            y: vec![1.05; 3],
        }),
        Some(SimCurve {
            x: vec![50.0, 60.0],
            y: vec![1.0, 1.01],
        }),
    ];
    let out = next_iteration(&s0, &results).unwrap();
    let w = &out.posterior.weights;
    assert!(!out.state.samples[2].covers_target && out.state.samples[1].covers_target);
    // The first design is uniform: no importance correction, so weights follow the misfits.
    assert!(w[2] <= w[1] * (1.0 + 1e-12), "{w:?}");
    assert!(w[0] > w[1]);
}
