//! The analysis as rows like the thesis's tables 5.1–5.5, written as
//! Markdown or CSV. The keys of the rows the thesis has are the column names
//! of `shared/data/thesis/chemical_loading.csv` (λ, κ and N are those of the
//! NCL after the change, stresses in kPa). Δe_m and Δe_M come from the
//! aggregates' gyration volumes, with eq. 3.1's beside them (`_eq31` keys):
//! see the `analysis` module for why.

use super::ChemicalAnalysis;
use super::branches::FluidChange;

/// One quantity of the table.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Machine name (CSV key).
    pub key: String,
    /// Human name (Markdown).
    pub label: String,
    /// Its value, if the run defines it.
    pub value: Option<f64>,
}

fn row(key: impl Into<String>, label: impl Into<String>, value: Option<f64>) -> Row {
    Row {
        key: key.into(),
        label: label.into(),
        value,
    }
}

/// The rows of one run: lines, each step, the total, σ0', σC' and their ratio.
pub fn rows(a: &ChemicalAnalysis) -> Vec<Row> {
    let mut out = vec![
        row("lambda", "λ (NCL after)", a.ncl_after.map(|l| l.slope)),
        row("kappa", "κ (unloading)", a.unloading.map(|l| l.slope)),
        row("N", "N (NCL after)", a.ncl_after.map(|l| l.n)),
        row(
            "lambda_before",
            "λ0 (NCL before)",
            a.ncl_before.map(|l| l.slope),
        ),
        row("N_before", "N0 (NCL before)", a.ncl_before.map(|l| l.n)),
    ];
    for (i, s) in a.steps.iter().enumerate() {
        let tag = match s.change {
            FluidChange::Salinisation => "S",
            FluidChange::Desalinisation => "D",
        };
        let n = i + 1;
        let what = format!("step {n}, δ0 {:.3}→{:.3}", s.delta0_from, s.delta0_to);
        let c = s.change_of;
        out.push(row(
            format!("step{n}_delta_e"),
            format!("Δe^{tag} ({what})"),
            Some(c.e),
        ));
        out.push(row(
            format!("step{n}_delta_e_micro"),
            format!("Δe_m^{tag} (gyration volumes)"),
            Some(c.e_micro),
        ));
        out.push(row(
            format!("step{n}_delta_e_macro"),
            format!("Δe_M^{tag} (gyration volumes)"),
            Some(c.e_macro),
        ));
        out.push(row(
            format!("step{n}_delta_e_micro_eq31"),
            format!("Δe_m^{tag} (eq. 3.1 volumes, drifts)"),
            Some(c.e_micro_eq31),
        ));
        out.push(row(
            format!("step{n}_delta_e_macro_eq31"),
            format!("Δe_M^{tag} (eq. 3.1 volumes, drifts)"),
            Some(c.e_macro_eq31),
        ));
        out.push(row(
            format!("step{n}_sigma_spread"),
            format!("largest σ_zz deviation from its mean during step {n} (relative)"),
            Some(s.sigma_zz_spread),
        ));
    }
    out.extend([
        row("delta_e", "Δe (total)", Some(a.total.e)),
        row(
            "delta_e_micro",
            "Δe_m (total, gyration volumes)",
            Some(a.total.e_micro),
        ),
        row(
            "delta_e_macro",
            "Δe_M (total, gyration volumes)",
            Some(a.total.e_macro),
        ),
        row(
            "delta_e_micro_eq31",
            "Δe_m (total, eq. 3.1 volumes, drifts)",
            Some(a.total.e_micro_eq31),
        ),
        row(
            "delta_e_macro_eq31",
            "Δe_M (total, eq. 3.1 volumes, drifts)",
            Some(a.total.e_macro_eq31),
        ),
        row("sigma0_kpa", "σ0' (kPa)", Some(a.sigma0_pa / 1e3)),
        row("sigmaC_kpa", "σC' (kPa)", a.sigma_c_pa.map(|s| s / 1e3)),
        row("sigmaC_over_sigma0", "σC'/σ0'", a.sigma_ratio()),
    ]);
    out
}

fn cell(v: Option<f64>) -> String {
    match v {
        Some(v) if v.abs() >= 100.0 => format!("{v:.0}"),
        Some(v) => format!("{v:.3}"),
        None => "–".into(),
    }
}

/// A Markdown table: a label column then one column of values per header.
pub fn markdown(headers: &[&str], rows: &[(String, Vec<Option<f64>>)]) -> String {
    let mut md = format!("| {} |\n", headers.join(" | "));
    md += &format!("|{}\n", "---|".repeat(headers.len()));
    for (label, values) in rows {
        let cells: Vec<String> = values.iter().map(|v| cell(*v)).collect();
        md += &format!("| {label} | {} |\n", cells.join(" | "));
    }
    md
}

/// `quantity,value` lines of one run (empty value where undefined).
pub fn csv(rows: &[Row]) -> String {
    let mut out = String::from("quantity,value\n");
    for r in rows {
        let v = r.value.map_or(String::new(), |v| format!("{v}"));
        out += &format!("{},{v}\n", r.key);
    }
    out
}
