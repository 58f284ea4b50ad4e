//! The hidden-effect suite on the analytic test-bed: targets made with one effect switched
//! on (or none) and noise added, handed to the workflow without the effect's identity.
//! A case is *discriminative* (the effect must be named), or *absorbed* or *null* (no
//! effect may be claimed: `effect` or `ambiguous` there is a false claim).

use crate::candidate::{ANALYTIC, analytic_catalogue};
use crate::testbed::{AnalyticBed, base_parameters, noise, target};
use crate::{
    Calibrator, DiscoverError, DiscoveryReport, DiscoverySettings, Problem, Verdict, discover,
};

/// What a case expects.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Expect {
    /// The effect must be named.
    Named(&'static str),
    /// No effect may be claimed.
    NoClaim,
}

/// One case of the suite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Case {
    /// Label for the printout.
    pub label: &'static str,
    /// The effect switched on in the data, with its parameter's value.
    pub effect: Option<(&'static str, f64)>,
    /// What the workflow must answer.
    pub expect: Expect,
}

/// The cases: each discriminative effect at a size the data resolve, the same effects
/// too small to show above the noise, one the re-tuned base absorbs, the base itself, and
/// an effect no candidate describes (the answer must be `unexplained`, not a name).
pub fn cases() -> Vec<Case> {
    let case = |label, effect, expect| Case {
        label,
        effect,
        expect,
    };
    vec![
        case("null", None, Expect::NoClaim),
        case(
            "hardening h=0.005",
            Some(("hardening", 0.005)),
            Expect::Named("hardening"),
        ),
        case(
            "second_porosity m=0.05",
            Some(("second_porosity", 0.05)),
            Expect::Named("second_porosity"),
        ),
        case(
            "hardening h=0.0005 (below noise)",
            Some(("hardening", 0.0005)),
            Expect::NoClaim,
        ),
        case(
            "second_porosity m=0.005 (below noise)",
            Some(("second_porosity", 0.005)),
            Expect::NoClaim,
        ),
        case(
            "bond_stress b=30 (absorbed by p_c)",
            Some(("bond_stress", 30.0)),
            Expect::NoClaim,
        ),
        case(
            "bump a=0.015 (no candidate)",
            Some(("bump", 0.015)),
            Expect::NoClaim,
        ),
    ]
}

/// Runs one case at one seed with the default settings and `calibrator`.
pub fn run(
    case: &Case,
    seed: u64,
    calibrator: &dyn Calibrator,
) -> Result<DiscoveryReport, DiscoverError> {
    let problem = Problem {
        kind: ANALYTIC.into(),
        base: base_parameters(),
        target: target(case.effect, seed),
        candidates: analytic_catalogue(),
    };
    let settings = DiscoverySettings {
        seed,
        ..DiscoverySettings::new(noise())
    };
    discover(&AnalyticBed, calibrator, &problem, &settings)
}

/// How one report scores against its case.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Score {
    /// A discriminative case named correctly.
    Detected,
    /// A discriminative case not named (no claim).
    Missed,
    /// A claim where none is due, or the wrong effect named.
    FalseClaim,
    /// No claim, as due.
    CorrectNone,
}

/// Scores a report against the case's expectation.
pub fn score(case: &Case, report: &DiscoveryReport) -> Score {
    let claimed = matches!(report.verdict, Verdict::Effect | Verdict::Ambiguous);
    match case.expect {
        Expect::Named(name) if report.effect.as_deref() == Some(name) => Score::Detected,
        Expect::Named(_) if claimed => Score::FalseClaim,
        Expect::Named(_) => Score::Missed,
        Expect::NoClaim if claimed => Score::FalseClaim,
        Expect::NoClaim => Score::CorrectNone,
    }
}

/// The targets of every case on `seeds` as CSV: `case,seed,stress_kpa,void_ratio`, values
/// printed exactly (shortest round-trip form).
pub fn targets_csv(seeds: impl Iterator<Item = u64> + Clone) -> String {
    let mut out = String::from("case,seed,stress_kpa,void_ratio\n");
    for case in cases() {
        for seed in seeds.clone() {
            let t = target(case.effect, seed);
            for (x, y) in t.x.iter().zip(&t.y) {
                out.push_str(&format!("{},{seed},{x},{y}\n", case.label));
            }
        }
    }
    out
}
