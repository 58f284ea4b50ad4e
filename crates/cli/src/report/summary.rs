//! The posterior table (mean, std, 95 % credible interval, most probable
//! value per free parameter, plus k1 when it is derived from each run by
//! stiffness scaling) and the best run's errors against the data.

use super::axis::CurveAxes;
use super::load::CampaignData;
use smectite_api::Curve;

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
    /// The likelihood width.
    pub sigma: f64,
    /// One row per parameter.
    pub rows: Vec<Row>,
    /// The job of the most probable sample.
    pub best_job: i64,
    /// Its errors at the observed points.
    pub errors: Vec<PointError>,
}

/// Void ratio at `stress` on `curve`, as the filter scores it: the points
/// sorted by stress, linear in ln σ; None outside the simulated range.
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
    let (a, b) = (pts.get(k.checked_sub(1)?)?, pts.get(k)?);
    Some(if b.0 > a.0 {
        a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0)
    } else {
        b.1
    })
}

/// The smallest value whose cumulative weight reaches `q` (weights summing to 1).
fn weighted_quantile(pairs: &[(f64, f64)], q: f64) -> f64 {
    let mut sorted = pairs.to_vec();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut acc = 0.0;
    for (v, w) in &sorted {
        acc += w;
        if acc >= q {
            return *v;
        }
    }
    sorted.last().map_or(f64::NAN, |p| p.0)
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
            weighted_quantile(&pairs, 0.025),
            weighted_quantile(&pairs, 0.975),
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
    let target = &data.campaign.spec.target;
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
        sigma: p.sigma,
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
    }

    #[test]
    fn the_error_table_names_and_prints_its_columns_from_the_observable() {
        let summary = Summary {
            iteration: 0,
            ess: 1.0,
            sigma: 1.0,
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
    fn quantiles_follow_the_cumulative_weight() {
        let pairs = [(3.0, 0.5), (1.0, 0.25), (2.0, 0.25)];
        assert_eq!(weighted_quantile(&pairs, 0.2), 1.0);
        assert_eq!(weighted_quantile(&pairs, 0.5), 2.0);
        assert_eq!(weighted_quantile(&pairs, 0.975), 3.0);
    }
}
