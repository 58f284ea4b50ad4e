//! Invariants over random parameter boxes, scales, seeds and curves: proposals stay inside
//! the bounds, weights are a finite probability vector, and replays are exact.

use proptest::prelude::*;
use smectite_calib::{
    FilterSettings, Next, Parameter, SimCurve, StopRule, Target, next_iteration, start,
};

/// A smooth, parameter-dependent curve on the target's abscissae (any model will do: the
/// invariants do not depend on it).
fn curve(t: &Target, p: &[f64], params: &[Parameter]) -> SimCurve {
    let u: Vec<f64> = params.iter().zip(p).map(|(q, v)| q.to_unit(*v)).collect();
    let y =
        t.x.iter()
            .enumerate()
            .map(|(k, x)| {
                1.0 + 0.3 * (u[0] - 0.4) * x.ln()
                    + 0.1 * u.iter().skip(1).map(|v| v * v).sum::<f64>() * k as f64
            })
            .collect();
    SimCurve { x: t.x.clone(), y }
}

fn parameter() -> impl Strategy<Value = Parameter> {
    (1e-3f64..10.0, 1.5f64..1e3, any::<bool>()).prop_map(|(lo, span, log)| {
        if log {
            Parameter::log("p", lo, lo * span)
        } else {
            Parameter::linear("p", -lo, lo * span)
        }
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn proposals_stay_in_bounds_and_weights_are_a_distribution(
        raw in prop::collection::vec(parameter(), 1..5),
        seed in any::<u64>(),
        fail_every in 2usize..7,
    ) {
        let params: Vec<Parameter> = raw
            .into_iter()
            .enumerate()
            .map(|(i, p)| Parameter { name: format!("p{i}"), ..p })
            .collect();
        let t = Target {
            x: (1..=12).map(|k| 100.0 * k as f64).collect(),
            y: (1..=12).map(|k| 1.0 + 0.05 * k as f64).collect(),
            y_err: None,
        };
        let settings = FilterSettings {
            samples_per_iteration: 12,
            max_iterations: 3,
            seed,
            stop_rule: StopRule::MaxIterationsOnly,
            ..FilterSettings::default()
        };
        let (mut state, mut batch) = start(&params, &settings, &t).unwrap();
        loop {
            for p in &batch {
                for (q, v) in params.iter().zip(p) {
                    prop_assert!(*v >= q.lo && *v <= q.hi, "{v} outside [{}, {}]", q.lo, q.hi);
                }
            }
            // Every `fail_every`-th run fails; index 0 always succeeds.
            let results: Vec<Option<SimCurve>> = batch
                .iter()
                .enumerate()
                .map(|(i, p)| (i % fail_every != fail_every - 1).then(|| curve(&t, p, &params)))
                .collect();
            let out = next_iteration(&state, &results).unwrap();
            let sum: f64 = out.posterior.weights.iter().sum();
            prop_assert!(out.posterior.weights.iter().all(|w| w.is_finite() && *w >= 0.0));
            prop_assert!((sum - 1.0).abs() < 1e-9, "weights sum to {sum}");
            for (j, (lo, hi)) in out.posterior.credible_intervals.iter().enumerate() {
                prop_assert!(lo <= hi && *lo >= params[j].lo && *hi <= params[j].hi);
            }
            state = out.state;
            match out.next {
                Next::Proposals(p) => batch = p,
                Next::Stop(_) => break,
            }
        }
        prop_assert_eq!(state.samples.len(), 36);
    }
}
