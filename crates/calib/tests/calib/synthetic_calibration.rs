//! End-to-end checks of the filter on the synthetic problem of `data/synthetic` (a copy of
//! `shared/data/synthetic`),
//! whose exact posterior is known (`reference.json`).

use std::path::PathBuf;

use smectite_calib::{
    CalibError, FilterSettings, FilterState, Next, SimCurve, StopReason, Target, extend,
    next_iteration, start, synthetic,
};

fn data_file(name: &str) -> serde_json::Value {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("data/synthetic")
        .join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn target() -> Target {
    let truth = data_file("synthetic_truth.json");
    Target {
        x: floats(&truth["sigma_kPa"]),
        y: floats(&truth["e_obs"]),
        y_err: None,
    }
}

fn simulate(target: &Target, batch: &[Vec<f64>]) -> Vec<Option<SimCurve>> {
    batch
        .iter()
        .map(|p| {
            let y = synthetic::void_ratio_ordered(&target.x, &[p[0], p[1], p[2], p[3], p[4]]);
            Some(SimCurve {
                x: target.x.clone(),
                y,
            })
        })
        .collect()
}

/// Runs a whole campaign; returns the final state and the last outcome's posterior.
fn run(settings: &FilterSettings) -> (FilterState, smectite_calib::PosteriorSummary, StopReason) {
    let t = target();
    let (mut state, mut batch) = start(&synthetic::search_parameters(), settings, &t).unwrap();
    loop {
        let out = next_iteration(&state, &simulate(&t, &batch)).unwrap();
        state = out.state;
        match out.next {
            Next::Proposals(p) => batch = p,
            Next::Stop(reason) => return (state, out.posterior, reason),
        }
    }
}

#[test]
fn model_matches_the_python_noise_free_curve() {
    // synthetic_truth.json stores the truth's noise-free curve at full double precision; the
    // port must agree to rounding (1e-13 absolute on values near 0.6, a few ulps of the expm1 path).
    let truth = data_file("synthetic_truth.json");
    let stress = floats(&truth["sigma_kPa"]);
    let want = floats(&truth["e_true_noise_free"]);
    let got = synthetic::void_ratio_ordered(&stress, &synthetic::TRUTH);
    for (g, w) in got.iter().zip(&want) {
        assert!((g - w).abs() < 1e-13, "{g} vs {w}");
    }
    let grid = synthetic::target_stresses_kpa();
    assert!(grid.iter().zip(&stress).all(|(a, b)| (a - b).abs() < 1e-9));
}

#[test]
fn default_filter_recovers_the_exact_posterior_in_140_calls() {
    // Over 10 seeds (the example) the worst single-seed |z| was 0.53 and std ratios stayed in
    // [0.82, 1.23]; one seed must land within twice that spread: |z| < 1, ratio in [0.6, 1.6].
    let reference = &data_file("reference.json")["importance_sampling"];
    let keys = ["k1", "log10_rk_c", "rk_t", "mu", "Ds"];
    let (state, post, reason) = run(&FilterSettings::default());
    assert_eq!(reason, StopReason::MaxIterations);
    assert_eq!(state.samples.len(), 140);
    for (j, k) in keys.iter().enumerate() {
        let mean = reference["posterior_mean_search"][k].as_f64().unwrap();
        let std = reference["posterior_std_search"][k].as_f64().unwrap();
        let z = (post.scaled_mean[j] - mean) / std;
        let ratio = post.scaled_std[j] / std;
        assert!(
            z.abs() < 1.0 && (0.6..1.6).contains(&ratio),
            "{k}: z {z}, ratio {ratio}"
        );
    }
    // The inferred noise: the best fit's residual variance, against the 1 % (σ = 1e-4) truth;
    // the least-squares floor gives 0.96e-4, so anything within 30 % is a correct inference.
    assert!(
        (post.sigma / 1e-4 - 1.0).abs() < 0.3,
        "sigma {}",
        post.sigma
    );
    // No sample can beat the least-squares optimum (RMSE 0.004757 on e ≈ 0.56, relative ≈ 0.0085);
    // the best found must be within 12 % of it.
    assert!(post.most_probable_rel_rmse > 0.0075 && post.most_probable_rel_rmse < 0.0095);
    let w: f64 = post.weights.iter().sum();
    assert!((w - 1.0).abs() < 1e-12 && post.weights.len() == 140);
}

#[test]
fn same_seed_replays_bit_for_bit_and_a_stored_state_resumes_identically() {
    let settings = FilterSettings {
        max_iterations: 3,
        ..FilterSettings::default()
    };
    let (a, pa, _) = run(&settings);
    let (b, _, _) = run(&settings);
    assert_eq!(
        serde_json::to_string(&a).unwrap(),
        serde_json::to_string(&b).unwrap()
    );
    let (c, _, _) = run(&FilterSettings {
        seed: 1,
        ..settings.clone()
    });
    assert_ne!(a.samples[0].unit, c.samples[0].unit);

    // Stop after the first iteration, store the state as JSON, reload it and carry on.
    let t = target();
    let (s0, batch0) = start(&synthetic::search_parameters(), &settings, &t).unwrap();
    let out1 = next_iteration(&s0, &simulate(&t, &batch0)).unwrap();
    let stored = serde_json::to_string(&out1.state).unwrap();
    let mut state: FilterState = serde_json::from_str(&stored).unwrap();
    let Next::Proposals(mut batch) = out1.next else {
        panic!("stopped early")
    };
    let post = loop {
        let out = next_iteration(&state, &simulate(&t, &batch)).unwrap();
        state = out.state;
        match out.next {
            Next::Proposals(p) => batch = p,
            Next::Stop(_) => break out.posterior,
        }
    };
    assert_eq!(post.mean, pa.mean);
    assert_eq!(
        serde_json::to_string(&state).unwrap(),
        serde_json::to_string(&a).unwrap()
    );
}

#[test]
fn failed_runs_weigh_zero_and_wrong_counts_are_refused() {
    let t = target();
    let settings = FilterSettings {
        samples_per_iteration: 10,
        max_iterations: 2,
        ..FilterSettings::default()
    };
    let (s0, batch) = start(&synthetic::search_parameters(), &settings, &t).unwrap();
    let mut results = simulate(&t, &batch);
    results[3] = None;
    results[7] = Some(SimCurve {
        x: t.x.clone(),
        y: vec![f64::NAN; t.x.len()],
    });
    let out = next_iteration(&s0, &results).unwrap();
    assert_eq!(out.posterior.weights[3], 0.0);
    assert_eq!(out.posterior.weights[7], 0.0);
    assert!(out.state.samples[3].misfit.is_none() && out.state.samples[7].misfit.is_none());
    let Next::Proposals(p) = &out.next else {
        panic!("expected proposals")
    };
    assert_eq!(p.len(), 10);

    let err = next_iteration(&out.state, &results[..4]).unwrap_err();
    assert!(matches!(err, CalibError::Results(_)) && err.to_string().contains("4 results for 10"));
    let err = next_iteration(&s0, &vec![None; 10]).unwrap_err();
    assert!(err.to_string().contains("every sample so far failed"));
}

#[test]
fn a_run_that_stops_short_is_scored_worse_than_the_full_run() {
    let t = target();
    let settings = FilterSettings {
        samples_per_iteration: 4,
        max_iterations: 1,
        ..FilterSettings::default()
    };
    let (s0, batch) = start(&synthetic::search_parameters(), &settings, &t).unwrap();
    let mut results = simulate(&t, &batch);
    let full = results[0].clone().unwrap();
    let short = SimCurve {
        x: full.x[..12].to_vec(),
        y: full.y[..12].to_vec(),
    };
    results[1] = Some(short.clone());
    let out = next_iteration(&s0, &results).unwrap();
    let s = &out.state.samples;
    assert!(
        s[1].misfit.is_some(),
        "a short curve is scored, not dropped"
    );
    assert!(
        smectite_calib::misfit(&t, &short).unwrap() > smectite_calib::misfit(&t, &full).unwrap()
    );
}

#[test]
fn stop_rules_and_extension() {
    // A tolerance of 1 (any unit-cube covariance is below it) converges at the first check
    // the weights can be trusted (ESS above the parameter count), before max_iterations.
    let loose = FilterSettings {
        tolerance: 1.0,
        ..FilterSettings::default()
    };
    let (state, post, reason) = run(&loose);
    assert!(matches!(reason, StopReason::Converged { tolerance, .. } if tolerance == 1.0));
    assert!(state.iteration < 4 && post.ess > 5.0);
    assert!(
        next_iteration(&state, &[])
            .unwrap_err()
            .to_string()
            .contains("stopped")
    );
    let (ext, batch) = extend(&state, 2).unwrap();
    assert_eq!(batch.len(), 28);
    assert_eq!(ext.settings.max_iterations, state.iteration + 3);
    assert_eq!(ext.iteration, state.iteration + 1);
    // GrainLearning's preset runs to max_iterations with its last-batch weighting.
    let (gl, post, reason) = run(&FilterSettings {
        max_iterations: 3,
        ..FilterSettings::grainlearning_like()
    });
    assert_eq!(reason, StopReason::MaxIterations);
    let old: f64 = post.weights[..56].iter().sum();
    assert_eq!(old, 0.0, "only the last batch carries weight");
    assert_eq!(gl.samples.len(), 84);
}

#[test]
fn a_two_parameter_subset_matches_a_brute_force_grid_posterior() {
    // Only k1 and mu free (the others fixed at the truth), noise known (σ = 1e-4). The exact
    // posterior comes from a 400 × 400 midpoint grid on the box: with posterior stds ≈ 5 % and
    // 3 % of the ranges, each spans ≥ 10 cells, so grid moments are exact to well below 1 %.
    let t = target();
    let params = vec![
        smectite_calib::Parameter::linear("k1", 100.0, 5000.0),
        smectite_calib::Parameter::linear("mu", 0.0, 1.0),
    ];
    let curve = |k1: f64, mu: f64| synthetic::void_ratio_ordered(&t.x, &[k1, 0.05, 0.4, mu, 4.0]);
    let misfit = |y: &[f64]| {
        y.iter()
            .zip(&t.y)
            .map(|(a, b)| ((a - b) / b).powi(2))
            .sum::<f64>()
    };
    let n = 400;
    let mut cells = vec![];
    for i in 0..n {
        for j in 0..n {
            let (k1, mu) = (
                100.0 + 4900.0 * (i as f64 + 0.5) / n as f64,
                (j as f64 + 0.5) / n as f64,
            );
            cells.push((k1, mu, -0.5 * misfit(&curve(k1, mu)) / 1e-4));
        }
    }
    let top = cells.iter().map(|c| c.2).fold(f64::NEG_INFINITY, f64::max);
    let w: Vec<f64> = cells.iter().map(|c| (c.2 - top).exp()).collect();
    let total: f64 = w.iter().sum();
    let moments = |f: &dyn Fn(&(f64, f64, f64)) -> f64| {
        let m = cells.iter().zip(&w).map(|(c, w)| w * f(c)).sum::<f64>() / total;
        let v = cells
            .iter()
            .zip(&w)
            .map(|(c, w)| w * (f(c) - m).powi(2))
            .sum::<f64>()
            / total;
        (m, v.sqrt())
    };
    let exact = [moments(&|c| c.0), moments(&|c| c.1)];

    let settings = FilterSettings {
        samples_per_iteration: 20,
        max_iterations: 4,
        sigma_rule: smectite_calib::SigmaRule::Fixed { sigma: 1e-4 },
        stop_rule: smectite_calib::StopRule::MaxIterationsOnly,
        ..FilterSettings::default()
    };
    let (mut state, mut batch) = start(&params, &settings, &t).unwrap();
    let post = loop {
        let results = batch
            .iter()
            .map(|p| {
                Some(SimCurve {
                    x: t.x.clone(),
                    y: curve(p[0], p[1]),
                })
            })
            .collect::<Vec<_>>();
        let out = next_iteration(&state, &results).unwrap();
        state = out.state;
        match out.next {
            Next::Proposals(p) => batch = p,
            Next::Stop(_) => break out.posterior,
        }
    };
    // 80 calls on a 2-D posterior: with an ESS above 15 the mean's standard error is about
    // std/sqrt(ESS) ≤ 0.26 std, so |z| < 0.8 (3 standard errors) and the std within 35 %.
    assert!(post.ess > 15.0, "ess {}", post.ess);
    for (j, (m, s)) in exact.iter().enumerate() {
        let z = (post.mean[j] - m) / s;
        let ratio = post.std[j] / s;
        assert!(
            z.abs() < 0.8 && (0.65..1.35).contains(&ratio),
            "{}: z {z}, ratio {ratio}",
            params[j].name
        );
    }
}

#[test]
fn one_parameter_constant_model_matches_the_analytic_gaussian_posterior() {
    // Model y(x) = a at every x, noise known (σ = 1e-4 relative). With residuals (a − y_j)/y_j the
    // posterior is Gaussian: precision Σ 1/(σ y_j²), mean Σ (1/y_j) / Σ (1/y_j²).
    // The box [0, 10] is > 100 std wide on either side, so truncation is negligible.
    let t = Target {
        x: vec![1.0, 2.0, 4.0, 8.0, 16.0],
        y: vec![1.00, 1.02, 0.99, 1.01, 0.98],
        y_err: None,
    };
    let sigma = 1e-4;
    let inv2: f64 = t.y.iter().map(|y| 1.0 / (y * y)).sum();
    let mean = t.y.iter().map(|y| 1.0 / y).sum::<f64>() / inv2;
    let std = (sigma / inv2).sqrt();
    let settings = FilterSettings {
        samples_per_iteration: 20,
        max_iterations: 4,
        sigma_rule: smectite_calib::SigmaRule::Fixed { sigma },
        stop_rule: smectite_calib::StopRule::MaxIterationsOnly,
        ..FilterSettings::default()
    };
    let params = [smectite_calib::Parameter::linear("a", 0.0, 10.0)];
    let (mut state, mut batch) = start(&params, &settings, &t).unwrap();
    let post = loop {
        let results: Vec<_> = batch
            .iter()
            .map(|p| {
                Some(SimCurve {
                    x: t.x.clone(),
                    y: vec![p[0]; 5],
                })
            })
            .collect();
        let out = next_iteration(&state, &results).unwrap();
        state = out.state;
        match out.next {
            Next::Proposals(p) => batch = p,
            Next::Stop(_) => break out.posterior,
        }
    };
    // The model is exactly linear, so the Gauss–Newton component is the posterior itself and
    // the ESS is high (> 20): 3 standard errors of the mean are < 0.7 std; std within 30 %.
    assert!(post.ess > 20.0, "ess {}", post.ess);
    let z = (post.mean[0] - mean) / std;
    assert!(
        z.abs() < 0.7 && (post.std[0] / std - 1.0).abs() < 0.3,
        "z {z}, ratio {}",
        post.std[0] / std
    );
    // The 95 % interval ends estimate mean ± 1.96 std; a 2.5 % quantile from ESS n has standard
    // error sqrt(0.025 · 0.975 / n) / φ(1.96) ≈ 0.5 std at n = 28, so allow 3 of them.
    let (lo, hi) = post.credible_intervals[0];
    assert!(
        (lo - (mean - 1.96 * std)).abs() < 1.5 * std
            && (hi - (mean + 1.96 * std)).abs() < 1.5 * std
    );
    assert!(lo < mean && mean < hi);
    // The evidence of a linear-Gaussian model is analytic: with S(a) = S_min + inv2·(a − mean)²,
    // Z = (1/10) ∫ Π (2πσ y_j²)^(−1/2) e^(−S/2σ) da = e^(−S_min/2σ) sqrt(2πσ/inv2) / 10 · Π(…).
    let m = t.y.len() as f64;
    let s_min = m - t.y.iter().map(|y| 1.0 / y).sum::<f64>().powi(2) / inv2;
    let tau = 2.0 * std::f64::consts::PI;
    let exact = -0.5 * m * (tau * sigma).ln()
        - t.y.iter().map(|y| y.ln()).sum::<f64>()
        - s_min / (2.0 * sigma)
        + 0.5 * (tau * sigma / inv2).ln()
        - 10f64.ln();
    let (lz, se) = (post.log_evidence.unwrap(), post.log_evidence_se.unwrap());
    // Within 3 of its own standard errors (80 samples: se ≈ 0.15), and within the 0.5 goal.
    assert!(
        (lz - exact).abs() < 3.0 * se && (lz - exact).abs() < 0.5,
        "ln Z {lz} ± {se}, exact {exact}"
    );
}

#[test]
fn a_noiseless_target_closes_in_on_the_truth_without_degenerating() {
    // The target is the model's own noise-free curve: the inferred σ shrinks towards 0 as the
    // best fit improves, which must neither produce NaN weights nor a singular proposal.
    let stress = synthetic::target_stresses_kpa();
    let t = Target {
        y: synthetic::void_ratio_ordered(&stress, &synthetic::TRUTH),
        x: stress,
        y_err: None,
    };
    let settings = FilterSettings::default();
    let (mut state, mut batch) = start(&synthetic::search_parameters(), &settings, &t).unwrap();
    let post = loop {
        let out = next_iteration(&state, &simulate(&t, &batch)).unwrap();
        assert!(out.posterior.weights.iter().all(|w| w.is_finite()));
        state = out.state;
        match out.next {
            Next::Proposals(p) => batch = p,
            Next::Stop(_) => break out.posterior,
        }
    };
    // The best of 140 runs fits the exact curve 8× better than the 1 % noise floor of the real
    // target (rel. RMSE 0.0085 at its optimum); k1 and mu, the identified pair, lie within 5 %.
    assert!(
        post.most_probable_rel_rmse < 0.001,
        "{}",
        post.most_probable_rel_rmse
    );
    assert!(
        (post.most_probable[0] / 1500.0 - 1.0).abs() < 0.05
            && (post.most_probable[3] / 0.35 - 1.0).abs() < 0.05
    );
}
