//! The comparison as text: a Markdown table per run and one CSV row per run
//! and point.

use super::{CommonRescaling, RunComparison};
use smectite_dem::analysis::oedometer::Estimate;
use smectite_dem::analysis::table;
use std::path::Path;

/// Column headers of each run's Markdown table.
const HEADERS: [&str; 6] = [
    "σ_v (kPa)",
    "data e",
    "e as simulated",
    "error as simulated",
    "e rescaled",
    "error rescaled",
];

fn e_and_error(estimate: Option<Estimate>) -> [Option<f64>; 2] {
    [estimate.map(|s| s.e), estimate.map(|s| s.error)]
}

/// The whole `comparison.md`.
pub(crate) fn markdown(
    runs: &[RunComparison],
    common: Option<&CommonRescaling>,
    data: &Path,
    anchor_window: f64,
) -> String {
    let mut md = format!(
        "# Uniaxial stage against the measured points\n\nData: `{}`. Errors are e_sim − e_data; \
         – where the stage never reaches the stress. Rescaled: every simulated stress multiplied \
         by σ_ref/σ_res, σ_ref the fluid's lowest measured stress and σ_res the mean uniaxial \
         σ_zz within ±{anchor_window} of its void ratio (thesis §4.3).\n",
        data.display()
    );
    let common_headers = common.map(|c| {
        [
            format!("e with {}'s ×{:.4}", c.fluid, c.factor),
            "error".to_string(),
        ]
    });
    if let Some(c) = common {
        md += &format!(
            "\nThe last two columns rescale every run with the factor of the {} run, ×{:.4} \
             (thesis §4.4: the same stiffness for every fluid).\n",
            c.fluid, c.factor
        );
    }
    let mut headers: Vec<&str> = HEADERS.to_vec();
    if let Some(h) = &common_headers {
        headers.extend(h.iter().map(String::as_str));
    }
    for run in runs {
        md += &format!("\n## {}: `{}`\n\n", run.fluid, run.dir.display());
        md += &match run.comparison.rescaling {
            Some(r) => {
                let k1 = run.k1.map_or(String::new(), |k1| {
                    format!(
                        "; k1 {k1:.4e} N/m as simulated implies {:.4e} N/m",
                        r.implied_k1(k1)
                    )
                });
                format!(
                    "σ_res = {:.4} kPa at e = {} (σ_ref = {} kPa): factor σ_ref/σ_res = {:.4}{k1}.\n\n",
                    r.sigma_res_pa / 1e3,
                    r.e_ref,
                    r.sigma_ref_pa / 1e3,
                    r.factor
                )
            }
            None => "No uniaxial stress > 0 within the anchor window of the first point's void \
                     ratio: nothing to rescale.\n\n"
                .to_string(),
        };
        let rows: Vec<(String, Vec<Option<f64>>)> = run
            .comparison
            .points
            .iter()
            .map(|p| {
                let mut values = vec![Some(p.point.e)];
                values.extend(e_and_error(p.simulated));
                values.extend(e_and_error(p.rescaled));
                if let Some(c) = common {
                    values.extend(e_and_error(c.estimate(run, &p.point)));
                }
                (format!("{}", p.point.sigma_v_kpa), values)
            })
            .collect();
        md += &table::markdown(&headers, &rows);
    }
    md
}

/// A CSV field, quoted where it holds a separator or a quote.
fn field(text: &str) -> String {
    if text.contains([',', '"', '\n']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

/// The whole `comparison.csv` (empty cells where a value is undefined).
pub(crate) fn csv(runs: &[RunComparison], common: Option<&CommonRescaling>) -> String {
    let mut out = String::from(
        "fluid,run,sigma_v_kpa,e_data,e_simulated,error_simulated,e_rescaled,error_rescaled,\
         sigma_res_kpa,factor,k1_n_per_m,k1_implied_n_per_m,common_factor,e_common,error_common\n",
    );
    let number = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v}"));
    for run in runs {
        let r = run.comparison.rescaling;
        let implied = r.zip(run.k1).map(|(r, k1)| r.implied_k1(k1));
        for p in &run.comparison.points {
            let shared = common.and_then(|c| c.estimate(run, &p.point));
            let values = [
                Some(p.point.sigma_v_kpa),
                Some(p.point.e),
                p.simulated.map(|s| s.e),
                p.simulated.map(|s| s.error),
                p.rescaled.map(|s| s.e),
                p.rescaled.map(|s| s.error),
                r.map(|r| r.sigma_res_pa / 1e3),
                r.map(|r| r.factor),
                run.k1,
                implied,
                common.map(|c| c.factor),
                shared.map(|s| s.e),
                shared.map(|s| s.error),
            ];
            let cells: Vec<String> = values.into_iter().map(number).collect();
            out += &format!(
                "{},{},{}\n",
                field(&run.fluid),
                field(&run.dir.display().to_string()),
                cells.join(",")
            );
        }
    }
    out
}
