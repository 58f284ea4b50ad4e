//! The report of a discovery: the shape of `report.json` and its text rendering for
//! `report.md`.

use std::fmt::Write;

use serde::{Deserialize, Serialize};
use smectite_calib::{Parameter, Scale};

use crate::NoiseModel;
use crate::absorb::Absorbability;
use crate::check::Stretch;
use crate::decide::{Thresholds, Verdict};
use crate::evidence::{BayesFactor, LogEvidence, Marginal};

/// `report.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DiscoveryReport {
    /// The verdict.
    pub verdict: Verdict,
    /// The effect named (`effect` only), else `null`.
    pub effect: Option<String>,
    /// For `ambiguous`: both candidates; for `unexplained`: the best, if one came close.
    pub between: Vec<String>,
    /// Why, one sentence.
    pub reason: String,
    /// RMSE between the data and the re-tuned base model's posterior-predictive mean.
    pub gap_before: f64,
    /// The same for the extended model the verdict points at (`null` when none does).
    pub gap_after: Option<f64>,
    /// The model kind the base is.
    pub model_kind: String,
    /// The data.
    pub data: Curve,
    /// The noise model every model was compared under.
    pub noise: NoiseModel,
    /// The thresholds applied.
    pub thresholds: Thresholds,
    /// The base model.
    pub base: ModelReport,
    /// Every candidate tried, in the order given.
    pub candidates: Vec<CandidateReport>,
    /// Where the residuals are systematic beyond the noise, before and after.
    pub disagreement: Disagreement,
}

/// Observed points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Curve {
    /// Abscissae.
    pub x: Vec<f64>,
    /// Values.
    pub y: Vec<f64>,
}

/// One calibrated model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelReport {
    /// `base` or the candidate's name.
    pub name: String,
    /// ln Z and its Monte Carlo error.
    pub log_evidence: LogEvidence,
    /// Effective sample size of the calibration's weights.
    pub ess: f64,
    /// Simulator runs: calibration, then predictive check.
    pub runs: Runs,
    /// Every free parameter's prior and posterior.
    pub parameters: Vec<ParameterReport>,
    /// The predictive check's p-value.
    pub p_value: f64,
    /// RMSE between the data and the posterior-predictive mean.
    pub gap: f64,
    /// Posterior-predictive mean at each observed point.
    pub predictive_mean: Vec<f64>,
    /// Posterior-predictive std at each point (measurement noise included).
    pub predictive_std: Vec<f64>,
    /// Standardised residuals of the data.
    pub z: Vec<f64>,
    /// Systematic stretches of the residuals.
    pub stretches: Vec<Stretch>,
}

/// Run counts of one model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Runs {
    /// Runs of the calibration.
    pub calibration: usize,
    /// Replicate runs of the predictive check.
    pub check: usize,
}

/// One free parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParameterReport {
    /// The prior (uniform in its scaled space).
    pub prior: Parameter,
    /// The null value, for a candidate's extra parameter.
    pub null: Option<f64>,
    /// Posterior mean, std and 95 % interval.
    pub posterior: Marginal,
    /// For an extra parameter: the interval excludes the null value.
    pub excludes_null: Option<bool>,
}

/// One candidate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CandidateReport {
    /// Its name.
    pub name: String,
    /// What it does.
    pub description: String,
    /// How well the re-tuned base mimics it; `null` when that could not be estimated
    /// (the extended model's runs at the reference point failed): the candidate is then
    /// not named, and `report.md` says "not estimated".
    pub absorbability: Option<Absorbability>,
    /// The extended model, when it was calibrated (not when the base passes the check).
    pub model: Option<ModelReport>,
    /// `2 ln B` over the base.
    pub over_base: Option<BayesFactor>,
    /// It meets steps 2 and 3 on its own.
    pub qualifies: bool,
}

/// Where model and data disagree.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Disagreement {
    /// The base model's systematic stretches.
    pub before: Vec<Stretch>,
    /// The extended model the verdict points at, if any.
    pub after_model: Option<String>,
    /// Its systematic stretches.
    pub after: Vec<Stretch>,
}

impl DiscoveryReport {
    /// The candidate's report by name.
    pub fn candidate(&self, name: &str) -> Option<&CandidateReport> {
        self.candidates.iter().find(|c| c.name == name)
    }

    /// `report.md`: the same content for a person.
    pub fn to_markdown(&self) -> String {
        let mut s = String::new();
        let verdict = serde_json::to_value(self.verdict).expect("a unit enum serialises");
        let _ = writeln!(s, "# Discovery on the `{}` model\n", self.model_kind);
        let named = match (&self.effect, self.between.as_slice()) {
            (Some(e), _) => format!(" — `{e}`"),
            (None, [a, b]) => format!(" — between `{a}` and `{b}`"),
            _ => String::new(),
        };
        let _ = writeln!(
            s,
            "**Verdict: {}**{named}. {}.\n",
            verdict.as_str().unwrap_or("?"),
            self.reason
        );
        let _ = write!(
            s,
            "Gap (RMSE data − predictive mean): before {}",
            num(self.gap_before)
        );
        match (&self.gap_after, &self.disagreement.after_model) {
            (Some(g), Some(m)) => {
                let _ = writeln!(s, ", after (`{m}`) {}.\n", num(*g));
            }
            _ => s.push_str(".\n\n"),
        }
        let common = if self.noise.common > 0.0 {
            format!(
                ", of which {} common to every point of a run ({:.0} % of its variance)",
                num(self.noise.common),
                100.0 * self.noise.common_share()
            )
        } else {
            String::new()
        };
        let _ = writeln!(
            s,
            "Noise: relative std {} (measurement) and {} (simulator{common}). Thresholds: p ≥ {}, 2 ln B − {}·se ≥ {}, absorbable below Δχ² = {}.\n",
            num(self.noise.observation),
            num(self.noise.simulator),
            self.thresholds.p_value,
            self.thresholds.se_factor,
            self.thresholds.two_ln_b,
            self.thresholds.absorb_chi2
        );
        s.push_str("## Models\n\n| model | ln Z ± se | 2 ln B ± se | p-value | gap | absorbable (Δχ²) | runs |\n|---|---|---|---|---|---|---|\n");
        model_row(&mut s, &self.base, None, String::new());
        for c in &self.candidates {
            match &c.model {
                Some(m) => model_row(
                    &mut s,
                    m,
                    c.over_base.as_ref(),
                    absorb_cell(c.absorbability.as_ref()),
                ),
                None => {
                    let _ = writeln!(
                        s,
                        "| {} | not calibrated | | | | {} | |",
                        c.name,
                        absorb_cell(c.absorbability.as_ref())
                    );
                }
            }
        }
        s.push_str("\n## Parameters\n\n| model | parameter | prior | null | posterior mean ± std | 95 % interval | excludes null |\n|---|---|---|---|---|---|---|\n");
        let models = std::iter::once(&self.base)
            .chain(self.candidates.iter().filter_map(|c| c.model.as_ref()));
        for m in models {
            for p in &m.parameters {
                let _ = writeln!(
                    s,
                    "| {} | {} | [{}, {}] {} | {} | {} ± {} | [{}, {}] | {} |",
                    m.name,
                    p.prior.name,
                    num(p.prior.lo),
                    num(p.prior.hi),
                    match p.prior.scale {
                        Scale::Linear => "linear",
                        Scale::Log => "log",
                    },
                    p.null.map_or(String::new(), num),
                    num(p.posterior.mean),
                    num(p.posterior.std),
                    num(p.posterior.interval.0),
                    num(p.posterior.interval.1),
                    p.excludes_null
                        .map_or(String::new(), |b| if b { "yes" } else { "no" }.into())
                );
            }
        }
        s.push_str("\n## Where the disagreement sits\n\n");
        stretches(&mut s, "base", &self.disagreement.before);
        if let Some(m) = &self.disagreement.after_model {
            stretches(&mut s, m, &self.disagreement.after);
        }
        s.push_str("\n## Residuals against the noise band\n\nStandardised residuals (data − predictive mean) / predictive std; |z| ≤ 2 is inside the band.\n\n");
        let after = self
            .disagreement
            .after_model
            .as_ref()
            .and_then(|n| self.candidate(n))
            .and_then(|c| c.model.as_ref());
        let _ = writeln!(
            s,
            "| x | data | base mean | z before |{}",
            if after.is_some() {
                " extended mean | z after |"
            } else {
                ""
            }
        );
        let _ = writeln!(
            s,
            "|---|---|---|---|{}",
            if after.is_some() { "---|---|" } else { "" }
        );
        for i in 0..self.data.x.len() {
            let _ = write!(
                s,
                "| {} | {} | {} | {:.2} |",
                num(self.data.x[i]),
                num(self.data.y[i]),
                num(self.base.predictive_mean[i]),
                self.base.z[i]
            );
            if let Some(a) = after {
                let _ = write!(s, " {} | {:.2} |", num(a.predictive_mean[i]), a.z[i]);
            }
            s.push('\n');
        }
        s
    }
}

fn model_row(s: &mut String, m: &ModelReport, bf: Option<&BayesFactor>, absorb: String) {
    let _ = writeln!(
        s,
        "| {} | {:.2} ± {:.2} | {} | {:.3} | {} | {} | {} + {} |",
        m.name,
        m.log_evidence.value,
        m.log_evidence.se,
        bf.map_or(String::new(), |b| format!(
            "{:.1} ± {:.1}",
            b.two_ln_b, b.se
        )),
        m.p_value,
        num(m.gap),
        absorb,
        m.runs.calibration,
        m.runs.check
    );
}

fn absorb_cell(ab: Option<&Absorbability>) -> String {
    ab.map_or("not estimated (runs failed)".into(), |a| {
        format!(
            "{} ({:.1})",
            if a.absorbable { "yes" } else { "no" },
            a.delta_chi2
        )
    })
}

fn stretches(s: &mut String, model: &str, list: &[Stretch]) {
    if list.is_empty() {
        let _ = writeln!(s, "- `{model}`: no systematic stretch.");
    }
    for st in list {
        let _ = writeln!(
            s,
            "- `{model}`: points {}–{} (x {} to {}), data {} the model, mean z {:.2}.",
            st.first,
            st.last,
            num(st.x_from),
            num(st.x_to),
            if st.sign > 0 { "above" } else { "below" },
            st.mean_z
        );
    }
}

/// Four significant digits.
fn num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let digits = (3 - v.abs().log10().floor() as i32).clamp(0, 12) as usize;
    if v.abs() >= 1e-3 && v.abs() < 1e6 {
        format!("{v:.digits$}")
    } else {
        format!("{v:.3e}")
    }
}
