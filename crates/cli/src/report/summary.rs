//! The posterior table (mean, std, 95 % credible interval, most probable
//! value per free parameter, plus k1 when it is derived from each run by
//! stiffness scaling) and the best run's errors against the data.

use super::axis::CurveAxes;
use super::load::CampaignData;
use smectite_api::Curve;
use smectite_calib::{ParameterModes, weighted_quantile};

/// The curve series holding the k1 a run was scaled to (anchored mode).
pub const DERIVED_K1: &str = "k1";

/// One parameter's posterior.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The parameter.
    pub name: String,
    /// Weighted mean.
    pub mean: f64,
    /// Weighted standard deviation.
    pub std: f64,
    /// Central 95 % credible interval.
    pub interval: [f64; 2],
    /// Value of the most probable sample.
    pub most_probable: f64,
    /// Whether it was derived from the runs rather than sampled by the filter.
    pub derived: bool,
}

/// The best run against one observed point.
#[derive(Debug, Clone, PartialEq)]
pub struct PointError {
    /// Observed x as stored (σ_zz [Pa] unless the observable says otherwise).
    pub x: f64,
    /// Observed y (the void ratio unless the observable says otherwise).
    pub observed: f64,
    /// Simulated y there (None if the run did not reach that x).
    pub simulated: Option<f64>,
}

/// The final posterior of a campaign.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// The iteration it follows.
    pub iteration: i64,
    /// Effective sample size (a count).
    pub ess: f64,
    /// Whether the ESS is below the filter's minimum for a trusted posterior.
    pub low_ess: bool,
    /// That minimum.
    pub min_ess: f64,
    /// The likelihood width.
    pub sigma: f64,
    /// ln Z and its standard error, when the noise model defines the evidence.
    pub log_evidence: Option<(f64, f64)>,
    /// The parameters whose posterior separates into modes.
    pub modes: Vec<ParameterModes>,
    /// One row per parameter.
    pub rows: Vec<Row>,
    /// The job of the most probable sample.
    pub best_job: i64,
    /// Its errors at the observed points.
    pub errors: Vec<PointError>,
}

/// Void ratio at `stress` on `curve`, as the filter scores it: the points
/// sorted by stress, linear in ln σ; None outside the simulated range (its
/// endpoints are inside: the filter scores a point that lies on one).
pub fn void_ratio_at(curve: &Curve, stress: f64) -> Option<f64> {
    let mut pts: Vec<(f64, f64)> = curve
        .x
        .iter()
        .zip(&curve.y)
        .filter(|(x, _)| **x > 0.0)
        .map(|(x, y)| (x.ln(), *y))
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let t = stress.ln();
    let k = pts.partition_point(|p| p.0 < t);
    let b = pts.get(k)?;
    if b.0 == t {
        return Some(b.1);
    }
    let a = pts.get(k.checked_sub(1)?)?;
    Some(if b.0 > a.0 {
        a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0)
    } else {
        b.1
    })
}

/// The posterior of k1 over the runs that report the k1 they were scaled
/// to, with the final weights renormalised over them.
fn derived_k1(data: &CampaignData, weights: &[f64], best: usize) -> Option<Row> {
    let samples = data.all_samples();
    let k1_of = |i: usize| {
        data.curves
            .get(&samples[i].job_id)?
            .series
            .get(DERIVED_K1)?
            .first()
            .copied()
    };
    let pairs: Vec<(f64, f64)> = (0..samples.len())
        .filter_map(|i| Some((k1_of(i)?, weights.get(i).copied().unwrap_or(0.0))))
        .collect();
    let total: f64 = pairs.iter().map(|p| p.1).sum();
    if pairs.is_empty() || total <= 0.0 {
        return None;
    }
    let pairs: Vec<(f64, f64)> = pairs.into_iter().map(|(v, w)| (v, w / total)).collect();
    let (values, w): (Vec<f64>, Vec<f64>) = pairs.iter().copied().unzip();
    let mean = pairs.iter().map(|(v, w)| v * w).sum::<f64>();
    let var = pairs
        .iter()
        .map(|(v, w)| w * (v - mean).powi(2))
        .sum::<f64>();
    Some(Row {
        name: DERIVED_K1.into(),
        mean,
        std: var.sqrt(),
        interval: [
            weighted_quantile(&values, &w, 0.025),
            weighted_quantile(&values, &w, 0.975),
        ],
        most_probable: k1_of(best)?,
        derived: true,
    })
}

/// The summary of the last posterior, if an iteration has closed.
pub fn summarise(data: &CampaignData) -> Option<Summary> {
    let p = data.posterior()?;
    let mut rows: Vec<Row> = p
        .names
        .iter()
        .enumerate()
        .map(|(j, name)| Row {
            name: name.clone(),
            mean: p.mean[j],
            std: p.std[j],
            interval: [p.credible_intervals[j].0, p.credible_intervals[j].1],
            most_probable: p.most_probable[j],
            derived: false,
        })
        .collect();
    if !p.names.iter().any(|n| n == DERIVED_K1) {
        rows.extend(derived_k1(data, &p.weights, p.most_probable_index));
    }
    let best_job = data.all_samples().get(p.most_probable_index)?.job_id;
    let target = &data.campaign.spec.target_list()[0].curve();
    let curve = data.curves.get(&best_job);
    let errors = target
        .x
        .iter()
        .zip(&target.y)
        .map(|(&x, &observed)| PointError {
            x,
            observed,
            simulated: curve.and_then(|c| void_ratio_at(c, x)),
        })
        .collect();
    Some(Summary {
        iteration: data
            .iterations
            .iter()
            .rev()
            .find(|i| i.posterior.is_some())?
            .row
            .iteration,
        ess: p.ess,
        low_ess: p.low_ess,
        min_ess: p.min_ess,
        sigma: p.sigma,
        log_evidence: p.log_evidence.zip(p.log_evidence_se),
        modes: p.modes.clone(),
        rows,
        best_job,
        errors,
    })
}

/// `posterior.csv`: one row per parameter.
pub fn csv(summary: &Summary) -> String {
    let mut out = String::from("parameter,mean,std,ci95_lo,ci95_hi,most_probable,derived\n");
    for r in &summary.rows {
        out += &format!(
            "{},{},{},{},{},{},{}\n",
            r.name, r.mean, r.std, r.interval[0], r.interval[1], r.most_probable, r.derived
        );
    }
    out
}

/// The posterior as a Markdown table.
pub fn markdown_table(summary: &Summary) -> String {
    let mut out = String::from(
        "| parameter | mean | std | 95 % credible interval | most probable |\n|---|---|---|---|---|\n",
    );
    for r in &summary.rows {
        let name = if r.derived {
            format!("{} (derived)", r.name)
        } else {
            r.name.clone()
        };
        out += &format!(
            "| {name} | {:.4} | {:.4} | [{:.4}, {:.4}] | {:.4} |\n",
            r.mean, r.std, r.interval[0], r.interval[1], r.most_probable
        );
    }
    out
}

/// The quality of the posterior in words: a warning when it rests on too few
/// effective samples, the evidence, and the modes of each multimodal parameter.
pub fn markdown_quality(summary: &Summary) -> String {
    let mut out = String::new();
    if summary.low_ess {
        out += &format!(
            "**Low ESS: {:.1} effective samples, below the {:.1} a trusted posterior needs.** \
             The moments and intervals above describe a handful of runs, not the posterior.\n\n",
            summary.ess, summary.min_ess
        );
    }
    match summary.log_evidence {
        Some((lz, se)) => {
            out +=
                &format!("Log evidence ln Z = {lz:.3} ± {se:.3} (Monte Carlo standard error).\n\n")
        }
        None => {
            out += "Log evidence: not defined (σ is inferred from the best fit; set `relative_noise`).\n\n"
        }
    }
    for pm in &summary.modes {
        out += &format!(
            "Modes of {}:\n\n| mass | mean | std |\n|---|---|---|\n",
            pm.name
        );
        for m in &pm.modes {
            out += &format!("| {:.3} | {:.4} | {:.4} |\n", m.mass, m.mean, m.std);
        }
        out += "\n";
    }
    out
}

/// The best run's errors at the observed points as a Markdown table, its
/// columns named by `axes`.
pub(crate) fn markdown_errors(summary: &Summary, axes: &CurveAxes) -> String {
    let y = axes.y_symbol;
    let mut out = format!(
        "| {} | {y} measured | {y} simulated | error |\n|---|---|---|---|\n",
        axes.x_column
    );
    for e in &summary.errors {
        let (sim, err) = match e.simulated {
            Some(s) => (format!("{s:.4}"), format!("{:+.4}", s - e.observed)),
            None => ("not reached".into(), "–".into()),
        };
        out += &format!(
            "| {} | {:.3} | {sim} | {err} |\n",
            axes.x_text(e.x),
            e.observed
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn void_ratio_is_interpolated_in_log_stress() {
        let c = Curve {
            x: vec![1e5, 1e6],
            y: vec![1.0, 0.8],
            series: Default::default(),
        };
        // sqrt(1e5 · 1e6) is half way in ln σ: e = 0.9 to rounding.
        let e = void_ratio_at(&c, (1e5f64 * 1e6).sqrt()).unwrap();
        assert!((e - 0.9).abs() < 1e-12, "{e}");
        assert!(void_ratio_at(&c, 2e6).is_none());
        assert!(void_ratio_at(&c, 9e4).is_none());
    }

    #[test]
    fn a_target_point_on_a_curve_endpoint_is_reached() {
        // The curve starts at the target's first stress and ends at its last.
        let c = Curve {
            x: vec![1e5, 1e6],
            y: vec![1.0, 0.8],
            series: Default::default(),
        };
        assert_eq!(void_ratio_at(&c, 1e5), Some(1.0));
        assert_eq!(void_ratio_at(&c, 1e6), Some(0.8));
    }

    #[test]
    fn the_error_table_names_and_prints_its_columns_from_the_observable() {
        let summary = Summary {
            iteration: 0,
            ess: 1.0,
            low_ess: true,
            min_ess: 2.0,
            sigma: 1.0,
            log_evidence: None,
            modes: Vec::new(),
            rows: Vec::new(),
            best_job: 1,
            errors: vec![PointError {
                x: 2.32e-5,
                observed: 0.0476,
                simulated: Some(0.05),
            }],
        };
        let time: smectite_api::ModelSpec = serde_json::from_value(serde_json::json!({
            "kind": "dem_oedometer", "preset": "DW_NC_Sa_Mo_1600", "clusters": 16,
            "particles_per_cluster": 20, "observable": {"x": "time_s", "y": "volumetric_strain"}}))
        .unwrap();
        let table = markdown_errors(&summary, &CurveAxes::of(&time));
        assert!(
            table.starts_with("| t (s) | ε_v measured | ε_v simulated |"),
            "{table}"
        );
        assert!(
            table.contains("| 0.0000232 | 0.048 | 0.0500 | +0.0024 |"),
            "{table}"
        );
        let stress = markdown_errors(
            &summary,
            &CurveAxes::of(&smectite_api::ModelSpec::Synthetic {}),
        );
        assert!(stress.starts_with("| σ_v (kPa) | e measured |"), "{stress}");
    }

    #[test]
    fn quality_notes_flag_low_ess_and_print_the_evidence_and_modes() {
        let mut summary = Summary {
            iteration: 0,
            ess: 1.3,
            low_ess: true,
            min_ess: 8.4,
            sigma: 1.0,
            log_evidence: Some((12.5, 0.25)),
            modes: vec![ParameterModes {
                name: "mu".into(),
                modes: vec![
                    smectite_calib::Mode {
                        mass: 0.4,
                        mean: -1.0,
                        std: 0.1,
                        scaled_mean: -1.0,
                        scaled_std: 0.1,
                    },
                    smectite_calib::Mode {
                        mass: 0.6,
                        mean: 1.0,
                        std: 0.1,
                        scaled_mean: 1.0,
                        scaled_std: 0.1,
                    },
                ],
            }],
            rows: Vec::new(),
            best_job: 1,
            errors: Vec::new(),
        };
        let q = markdown_quality(&summary);
        assert!(
            q.contains("**Low ESS: 1.3 effective samples, below the 8.4"),
            "{q}"
        );
        assert!(q.contains("ln Z = 12.500 ± 0.250"), "{q}");
        assert!(
            q.contains("Modes of mu") && q.contains("| 0.600 | 1.0000 | 0.1000 |"),
            "{q}"
        );
        summary.low_ess = false;
        summary.log_evidence = None;
        let q = markdown_quality(&summary);
        assert!(
            !q.contains("Low ESS") && q.contains("Log evidence: not defined"),
            "{q}"
        );
    }
}
