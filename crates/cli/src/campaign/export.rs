//! `smectite campaign export`: every sample of a campaign as one table (one
//! row per job: iteration, index, target, status, worker, attempts, weight,
//! misfit and the parameters), as CSV or JSON, with the accepted curves
//! beside it.

use super::Client;
use anyhow::Context;
use serde::Serialize;
use smectite_api::{CampaignView, Curve, SampleView};
use smectite_calib::{SimCurve, Target};
use std::collections::{BTreeMap, BTreeSet};

/// The columns before the parameters, in order (documented in the README).
pub const FIXED_COLUMNS: [&str; 13] = [
    "iteration",
    "index",
    "target",
    "job_id",
    "status",
    "worker_id",
    "worker",
    "attempts",
    "failures",
    "seed",
    "weight",
    "misfit",
    "last_error",
];

/// One sample and what became of it.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// The iteration, from 0.
    pub iteration: i64,
    /// The job's position in it (parameter set × targets + target).
    pub index: i64,
    /// The target the job ran for (`target` for a single one).
    pub target: String,
    /// The job that ran it.
    pub job_id: i64,
    /// `queued`, `leased`, `done` or `failed`.
    pub status: String,
    /// The worker whose result was accepted (or that holds the lease).
    pub worker_id: Option<i64>,
    /// Its name.
    pub worker: Option<String>,
    /// Leases handed out.
    pub attempts: i64,
    /// Simulation failures.
    pub failures: i64,
    /// The job seed.
    pub seed: u64,
    /// Weight in the posterior after its own iteration (none while it runs).
    pub weight: Option<f64>,
    /// The filter's misfit S (sum of squared relative residuals at the
    /// points of the job's target) of the accepted curve; a parameter set's
    /// is the sum over its targets' jobs.
    pub misfit: Option<f64>,
    /// The last simulation error.
    pub last_error: Option<String>,
    /// Free and fixed parameters by name.
    pub parameters: BTreeMap<String, f64>,
    /// The accepted curve (in JSON only; CSV writes the curves apart).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub curve: Option<Curve>,
}

/// A campaign's rows, read through `client`; curves are fetched for every
/// finished job (the misfit needs them) and kept when `keep_curves`.
pub async fn rows(
    client: &Client,
    campaign: &CampaignView,
    keep_curves: bool,
) -> anyhow::Result<Vec<Row>> {
    let spec = &campaign.spec;
    // The scales the filter weighs with, so the misfits agree with its.
    let targets: Vec<Target> = spec
        .target_list()
        .iter()
        .map(|t| Target {
            x: t.x.clone(),
            y: t.y.clone(),
            y_err: t.curve().residual_scales(spec.filter.relative_noise),
        })
        .collect();
    let mut out = Vec::new();
    for it in client.iterations(campaign.id).await? {
        for s in client.samples(campaign.id, it.iteration).await? {
            let curve = match s.record.state.as_str() {
                "done" => Some(client.curve(s.record.job_id).await?),
                _ => None,
            };
            let k = s.record.index as usize % targets.len();
            let misfit = curve.as_ref().and_then(|c| {
                let sim = SimCurve {
                    x: c.x.clone(),
                    y: c.y.clone(),
                };
                smectite_calib::misfit(&targets[k], &sim)
            });
            let target = spec.target_name(k).to_string();
            out.push(row(
                it.iteration,
                s,
                target,
                misfit,
                curve.filter(|_| keep_curves),
            ));
        }
    }
    Ok(out)
}

fn row(
    iteration: i64,
    s: SampleView,
    target: String,
    misfit: Option<f64>,
    curve: Option<Curve>,
) -> Row {
    let r = s.record;
    Row {
        iteration,
        index: r.index,
        target,
        job_id: r.job_id,
        status: r.state,
        worker_id: r.worker_id,
        worker: r.worker_name,
        attempts: r.attempts,
        failures: r.failures,
        seed: r.seed,
        weight: s.weight,
        misfit,
        last_error: r.last_error,
        parameters: r.parameters,
        curve,
    }
}

/// Parameter columns: the free parameters in the campaign's order, then the
/// fixed ones by name, each by the name its jobs receive (`delta0` for
/// `delta0@nacl`), once.
pub fn parameter_columns(campaign: &CampaignView) -> Vec<String> {
    let spec = &campaign.spec;
    let mut out: Vec<String> = Vec::new();
    for name in spec
        .parameters
        .iter()
        .map(|p| &p.name)
        .chain(spec.fixed.keys())
    {
        let bare = smectite_api::scoped(name).0;
        if !out.iter().any(|n| n == bare) {
            out.push(bare.to_string());
        }
    }
    out
}

fn cell<T: ToString>(v: Option<T>) -> String {
    v.map_or(String::new(), |v| v.to_string())
}

/// The table as CSV: [`FIXED_COLUMNS`] then `parameters`; empty cells where
/// a value is not known (yet).
pub fn samples_csv(rows: &[Row], parameters: &[String]) -> anyhow::Result<String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let header: Vec<&str> = FIXED_COLUMNS
        .iter()
        .copied()
        .chain(parameters.iter().map(String::as_str))
        .collect();
    w.write_record(&header)?;
    for r in rows {
        let mut record = vec![
            r.iteration.to_string(),
            r.index.to_string(),
            r.target.clone(),
            r.job_id.to_string(),
            r.status.clone(),
            cell(r.worker_id),
            cell(r.worker.as_ref()),
            r.attempts.to_string(),
            r.failures.to_string(),
            r.seed.to_string(),
            cell(r.weight),
            cell(r.misfit),
            cell(r.last_error.as_ref()),
        ];
        record.extend(parameters.iter().map(|p| cell(r.parameters.get(p))));
        w.write_record(&record)?;
    }
    let bytes = w.into_inner().map_err(|e| e.into_error())?;
    String::from_utf8(bytes).context("the samples table is not UTF-8")
}

/// Every accepted curve in one long table: `job_id,x,y` then every extra
/// series any curve has (empty where a curve lacks it), one line per point.
pub fn curves_csv(curves: &[(i64, &Curve)]) -> anyhow::Result<String> {
    let series: BTreeSet<&str> = curves
        .iter()
        .flat_map(|(_, c)| c.series.keys().map(String::as_str))
        .collect();
    let mut w = csv::Writer::from_writer(Vec::new());
    let header: Vec<&str> = ["job_id", "x", "y"]
        .into_iter()
        .chain(series.iter().copied())
        .collect();
    w.write_record(&header)?;
    for (job, c) in curves {
        for i in 0..c.x.len() {
            let mut record = vec![job.to_string(), c.x[i].to_string(), cell(c.y.get(i))];
            record.extend(
                series
                    .iter()
                    .map(|name| cell(c.series.get(*name).and_then(|s| s.get(i)))),
            );
            w.write_record(&record)?;
        }
    }
    let bytes = w.into_inner().map_err(|e| e.into_error())?;
    String::from_utf8(bytes).context("the curves table is not UTF-8")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(job: i64, state: &str) -> Row {
        Row {
            iteration: 0,
            index: job,
            target: "target".into(),
            job_id: job,
            status: state.into(),
            worker_id: None,
            worker: Some("node, 1".into()),
            attempts: 1,
            failures: 0,
            seed: 7,
            weight: None,
            misfit: None,
            last_error: None,
            parameters: [("k".to_string(), 0.5)].into(),
            curve: None,
        }
    }

    #[test]
    fn the_samples_csv_has_one_column_per_header_name_and_quotes_text() {
        let text = samples_csv(&[sample(1, "done"), sample(2, "queued")], &["k".into()]).unwrap();
        let mut reader = csv::Reader::from_reader(text.as_bytes());
        let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
        assert_eq!(header.len(), FIXED_COLUMNS.len() + 1);
        assert_eq!(header.last().map(String::as_str), Some("k"));
        let records: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
        assert_eq!(records.len(), 2);
        assert_eq!(
            &records[0][6], "node, 1",
            "a comma in a name stays one cell"
        );
        assert_eq!(&records[1][10], "", "no weight yet: an empty cell");
        assert_eq!(&records[1][13], "0.5");
    }

    #[test]
    fn the_curves_csv_leaves_a_missing_series_empty() {
        let a = Curve {
            x: vec![1.0, 2.0],
            y: vec![0.9, 0.8],
            series: [("e_macro".to_string(), vec![0.5, 0.4])].into(),
        };
        let b = Curve {
            x: vec![3.0],
            y: vec![0.7],
            series: BTreeMap::new(),
        };
        let text = curves_csv(&[(4, &a), (5, &b)]).unwrap();
        assert_eq!(
            text,
            "job_id,x,y,e_macro\n4,1,0.9,0.5\n4,2,0.8,0.4\n5,3,0.7,\n"
        );
    }
}
