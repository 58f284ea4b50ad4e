//! Steps 1, 2, 4 and 5 of the criterion combined into a verdict, as a pure function of the
//! checks' outcomes and the thresholds.

use serde::{Deserialize, Serialize};

use crate::evidence::BayesFactor;

/// The thresholds of the criterion. The defaults are those set on the hidden-effect
/// suite's tuning seeds (`crates/discover/README.md`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Thresholds {
    /// The predictive check fails below this p-value.
    pub p_value: f64,
    /// Least `2 ln B` (after taking off `se_factor` Monte Carlo errors) to claim an effect
    /// over the base, and to prefer it over the next-best candidate: 6 is "strong" on the
    /// Kass–Raftery scale.
    pub two_ln_b: f64,
    /// Monte Carlo standard errors taken off `2 ln B` before comparing it.
    pub se_factor: f64,
    /// Δχ² below which the base can mimic a candidate (see [`crate::absorb`]).
    pub absorb_chi2: f64,
    /// How far (a fraction of the prior's width, in its unit coordinates) the 95 % interval
    /// must stay from the null value.
    pub null_margin: f64,
    /// Standardised residual beyond which a point counts towards a systematic stretch.
    pub stretch_z: f64,
    /// Least number of consecutive points of a systematic stretch.
    pub stretch_points: usize,
}

impl Default for Thresholds {
    fn default() -> Self {
        Self {
            p_value: 0.1,
            two_ln_b: 6.0,
            se_factor: 2.0,
            absorb_chi2: 6.0,
            null_margin: 0.02,
            stretch_z: 1.0,
            stretch_points: 3,
        }
    }
}

/// The workflow's answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// One candidate explains the misfit, and only it.
    Effect,
    /// The re-tuned base model explains the data within the noise.
    None,
    /// Two candidates explain the misfit equally.
    Ambiguous,
    /// The base misfits and no candidate fixes it.
    Unexplained,
}

/// What the decision needs of one calibrated candidate.
#[derive(Debug, Clone, PartialEq)]
pub struct CandidateEvidence {
    /// Its name.
    pub name: String,
    /// Over the base.
    pub over_base: BayesFactor,
    /// ln Z and its error (for comparing candidates with each other).
    pub log_evidence: crate::evidence::LogEvidence,
    /// The posterior excludes the base: an extra parameter's 95 % interval excludes its
    /// null value (or the candidate has no null to test).
    pub excludes_null: bool,
    /// The base can mimic it (step 3); `None` when that could not be estimated (the
    /// extended model's runs at the reference point failed), which blocks naming it.
    pub absorbable: Option<bool>,
    /// The extended model passes the predictive check.
    pub passes_check: bool,
}

impl CandidateEvidence {
    /// Qualifies on its own: strong evidence over the base, its parameter away from the
    /// null, measured not absorbable.
    pub fn qualifies(&self, t: &Thresholds) -> bool {
        self.strong(t) && self.absorbable == Some(false)
    }

    /// Strong evidence over the base with the posterior off the null (steps 2 and 4).
    fn strong(&self, t: &Thresholds) -> bool {
        self.over_base.lower >= t.two_ln_b && self.excludes_null
    }
}

/// The verdict, the candidate named (for `effect`), and the names in play (the winner
/// and its rival for `ambiguous`, the best but insufficient candidate for `unexplained`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Decision {
    /// The verdict.
    pub verdict: Verdict,
    /// The effect named, for `effect` only.
    pub effect: Option<String>,
    /// For `ambiguous`, both names.
    pub between: Vec<String>,
    /// Why, one sentence.
    pub reason: String,
}

/// Decides from the base model's predictive-check p-value and the candidates' evidence.
pub fn decide(base_p_value: f64, candidates: &[CandidateEvidence], t: &Thresholds) -> Decision {
    let decision = |verdict, effect: Option<&str>, between: &[&str], reason: String| Decision {
        verdict,
        effect: effect.map(Into::into),
        between: between.iter().map(|s| (*s).into()).collect(),
        reason,
    };
    if base_p_value >= t.p_value {
        return decision(
            Verdict::None,
            None,
            &[],
            format!(
                "the base model passes the predictive check (p = {base_p_value:.3} ≥ {})",
                t.p_value
            ),
        );
    }
    let best = candidates
        .iter()
        .filter(|c| c.qualifies(t))
        .max_by(|a, b| a.over_base.two_ln_b.total_cmp(&b.over_base.two_ln_b));
    let Some(best) = best else {
        let unmeasured = candidates
            .iter()
            .filter(|c| c.strong(t) && c.absorbable.is_none())
            .max_by(|a, b| a.over_base.two_ln_b.total_cmp(&b.over_base.two_ln_b));
        if let Some(c) = unmeasured {
            return decision(
                Verdict::Unexplained,
                None,
                &[&c.name],
                format!(
                    "the base model misfits (p = {base_p_value:.3}); `{}` reaches 2 ln B = {:.1} ± {:.1} off its null, but its absorbability could not be estimated (the extended model's runs at the reference point failed), so it is not named",
                    c.name, c.over_base.two_ln_b, c.over_base.se
                ),
            );
        }
        return decision(
            Verdict::Unexplained,
            None,
            &[],
            format!(
                "the base model misfits (p = {base_p_value:.3}) and no candidate reaches 2 ln B ≥ {} with its parameter off the null and not absorbable",
                t.two_ln_b
            ),
        );
    };
    let rival = candidates
        .iter()
        .filter(|c| c.name != best.name)
        .max_by(|a, b| a.over_base.two_ln_b.total_cmp(&b.over_base.two_ln_b));
    if let Some(rival) = rival {
        let over_rival =
            crate::evidence::bayes_factor(best.log_evidence, rival.log_evidence, t.se_factor);
        if over_rival.lower < t.two_ln_b {
            return decision(
                Verdict::Ambiguous,
                None,
                &[&best.name, &rival.name],
                format!(
                    "`{}` beats `{}` by 2 ln B = {:.1} ± {:.1}, below {}",
                    best.name, rival.name, over_rival.two_ln_b, over_rival.se, t.two_ln_b
                ),
            );
        }
    }
    if !best.passes_check {
        return decision(
            Verdict::Unexplained,
            None,
            &[&best.name],
            format!(
                "`{}` is the best candidate but still fails the predictive check",
                best.name
            ),
        );
    }
    decision(
        Verdict::Effect,
        Some(&best.name),
        &[],
        format!(
            "`{}`: 2 ln B = {:.1} ± {:.1} over the base, parameter off its null, and the extended model passes the check",
            best.name, best.over_base.two_ln_b, best.over_base.se
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evidence::{LogEvidence, bayes_factor};

    const BASE: LogEvidence = LogEvidence {
        value: 0.0,
        se: 0.1,
    };

    fn cand(name: &str, ln_z: f64) -> CandidateEvidence {
        let log_evidence = LogEvidence {
            value: ln_z,
            se: 0.1,
        };
        CandidateEvidence {
            name: name.into(),
            over_base: bayes_factor(log_evidence, BASE, 2.0),
            log_evidence,
            excludes_null: true,
            absorbable: Some(false),
            passes_check: true,
        }
    }

    #[test]
    fn a_base_that_passes_the_check_gives_none_whatever_the_candidates() {
        let t = Thresholds::default();
        let d = decide(0.2, &[cand("a", 50.0)], &t);
        assert_eq!((d.verdict, d.effect), (Verdict::None, None));
    }

    #[test]
    fn a_strong_specific_candidate_is_named() {
        let t = Thresholds::default();
        let d = decide(0.001, &[cand("a", 20.0), cand("b", 5.0)], &t);
        assert_eq!(d.verdict, Verdict::Effect);
        assert_eq!(d.effect.as_deref(), Some("a"));
    }

    #[test]
    fn the_monte_carlo_error_is_taken_off_before_the_threshold() {
        let t = Thresholds::default();
        // 2 ln B = 6.4, its se 2·√(0.1² + 0.1²) = 0.28: lower bound 5.83 < 6.
        let d = decide(0.001, &[cand("a", 3.2)], &t);
        assert_eq!(d.verdict, Verdict::Unexplained);
        let d = decide(0.001, &[cand("a", 3.4)], &t);
        assert_eq!(d.verdict, Verdict::Effect);
    }

    #[test]
    fn two_close_candidates_are_ambiguous_with_both_names() {
        let t = Thresholds::default();
        let d = decide(0.001, &[cand("a", 20.0), cand("b", 18.0)], &t);
        assert_eq!(d.verdict, Verdict::Ambiguous);
        assert_eq!(d.between, ["a", "b"]);
        assert_eq!(d.effect, None);
    }

    #[test]
    fn absorbable_null_including_or_still_misfitting_candidates_are_not_named() {
        let t = Thresholds::default();
        let mut a = cand("a", 20.0);
        a.absorbable = Some(true);
        assert_eq!(decide(0.001, &[a], &t).verdict, Verdict::Unexplained);
        let mut a = cand("a", 20.0);
        a.excludes_null = false;
        assert_eq!(decide(0.001, &[a], &t).verdict, Verdict::Unexplained);
        let mut a = cand("a", 20.0);
        a.passes_check = false;
        let d = decide(0.001, &[a], &t);
        assert_eq!(
            (d.verdict, d.between.as_slice()),
            (Verdict::Unexplained, &["a".to_string()][..])
        );
    }

    #[test]
    fn a_candidate_whose_absorbability_was_not_estimated_is_not_named_and_the_reason_says_why() {
        let t = Thresholds::default();
        let mut a = cand("a", 20.0);
        a.absorbable = None;
        let d = decide(0.001, &[a, cand("b", 1.0)], &t);
        assert_eq!(
            (d.verdict, d.effect, d.between.as_slice()),
            (Verdict::Unexplained, None, &["a".to_string()][..])
        );
        assert!(
            d.reason.contains("absorbability could not be estimated"),
            "{}",
            d.reason
        );
    }
}
