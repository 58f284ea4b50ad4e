//! The common-mode noise model on the analytic test-bed: a simulator whose seed scatter is
//! mostly one amplitude shared by the whole curve (as a DEM packing's rebound), where the
//! independent noise model counts that amplitude at every point and misses a shape effect
//! that the common-mode model names; null data stay unclaimed under both.

use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use rand_pcg::Pcg64;
use smectite_calib::{SimCurve, Target};
use smectite_discover::candidate::analytic_catalogue;
use smectite_discover::noise::{Scatter, simulator_scatter};
use smectite_discover::seeds::derive;
use smectite_discover::testbed::{AnalyticBed, TRUTH, base_parameters, stresses};
use smectite_discover::{
    DiscoverySettings, LaplaceImportance, NoiseModel, Point, Problem, Simulator, Variant, Verdict,
    discover,
};

/// The relative std of the amplitude each seed draws.
const AMPLITUDE: f64 = 0.03;
/// The data's relative measurement noise.
const OBSERVATION: f64 = 0.003;

/// The test-bed with every run scaled by its own `1 + AMPLITUDE·g`.
struct Amplitude;

impl Simulator for Amplitude {
    fn simulate(&self, variant: Variant<'_>, point: Point<'_>, seed: u64) -> Option<SimCurve> {
        let mut c = AnalyticBed.simulate(variant, point, seed)?;
        let g: f64 = Pcg64::seed_from_u64(derive(seed, 7, 0)).sample(StandardNormal);
        c.y.iter_mut().for_each(|y| *y *= 1.0 + AMPLITUDE * g);
        Some(c)
    }
}

/// One sample of the material at [`TRUTH`] with `hardening` at `h` (0: the base), plus
/// measurement noise.
fn data(h: f64, seed: u64) -> Target {
    let names: Vec<String> = ["lambda", "p_c", "h"].map(String::from).to_vec();
    let values = [TRUTH[0], TRUTH[1], h];
    let variant = Variant {
        kind: "analytic",
        effect: Some("hardening"),
    };
    let point = Point {
        names: &names,
        values: &values,
    };
    let curve = Amplitude
        .simulate(variant, point, derive(seed, 100, 0))
        .unwrap();
    let mut rng = Pcg64::seed_from_u64(derive(seed, 101, 0));
    let y = curve
        .y
        .iter()
        .map(|v| v * (1.0 + OBSERVATION * rng.sample::<f64, _>(StandardNormal)))
        .collect();
    Target {
        x: stresses(),
        y,
        y_err: None,
    }
}

const BASE: Variant<'static> = Variant {
    kind: "analytic",
    effect: None,
};

/// The scatter at [`TRUTH`] against `target` as a discovery measures it, over `seeds`.
fn scatter_at_truth(target: &Target, seeds: std::ops::Range<u64>) -> Scatter {
    let names: Vec<String> = ["lambda", "p_c"].map(String::from).to_vec();
    let point = Point {
        names: &names,
        values: &TRUTH,
    };
    simulator_scatter(&Amplitude, BASE, point, target, seeds).unwrap()
}

/// The verdicts and named effects under the independent and the common-mode model, the
/// scatter measured by 12 runs at [`TRUTH`].
fn both(target: Target) -> [(Verdict, Option<String>); 2] {
    let scatter = scatter_at_truth(&target, 1000..1012);
    let problem = Problem {
        kind: "analytic".into(),
        base: base_parameters(),
        target,
        candidates: analytic_catalogue(),
    };
    [0.0, scatter.common].map(|common| {
        let noise = NoiseModel {
            common,
            ..NoiseModel::independent(OBSERVATION, scatter.total)
        };
        let r = discover(
            &Amplitude,
            &LaplaceImportance::default(),
            &problem,
            &DiscoverySettings::new(noise),
        )
        .unwrap();
        (r.verdict, r.effect)
    })
}

/// The measured scatter is the amplitude's: its common mode takes most of it (the bed's
/// own 0.17 % is independent, 3 % is common; 12 runs estimate a std to about 20 %).
#[test]
fn the_measured_common_mode_is_the_amplitude() {
    let s = scatter_at_truth(&data(0.0, 0), 1000..1200);
    // 200 runs: a std to about 5 %; 20 % is four of them.
    assert!((s.common / AMPLITUDE - 1.0).abs() < 0.2, "{s:?}");
    assert!(s.common / s.total > 0.95, "{s:?}");
}

/// Hardening at h = 0.005 bends the curve by far more than the measurement noise but
/// less than the amplitude's 3 %: the independent model misses it, the common-mode
/// model names it.
#[test]
fn common_mode_names_a_shape_effect_the_independent_model_misses() {
    for seed in 0..2 {
        let [independent, common] = both(data(0.005, seed));
        assert_ne!(
            independent.0,
            Verdict::Effect,
            "seed {seed}: {independent:?}"
        );
        assert_eq!(
            common,
            (Verdict::Effect, Some("hardening".into())),
            "seed {seed}"
        );
    }
}

/// The base model's own data: no claim under either model.
#[test]
fn null_data_stay_unclaimed_under_both_models() {
    for seed in 0..2 {
        let [independent, common] = both(data(0.0, seed));
        assert_eq!(independent.0, Verdict::None, "seed {seed}");
        assert_eq!(common.0, Verdict::None, "seed {seed}");
    }
}
