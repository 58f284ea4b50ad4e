//! The chemical-loading analysis of a run folder (thesis ch. 5): the table
//! `analysis.md`, `analysis.csv` (like tables 5.1–5.5); the run's figures
//! draw its compression lines.

use anyhow::Context;
use smectite_dem::analysis::{AnalysisError, ChemicalAnalysis, analyse, table};
use smectite_dem::protocol::curve::Curve;
use std::path::Path;

/// Writes the analysis into `dir` when the run has a chemical stage and
/// returns it (`None` for a mechanical run, which gets no table).
pub fn write_if_chemical(curve: &Curve, dir: &Path) -> anyhow::Result<Option<ChemicalAnalysis>> {
    let analysis = match analyse(curve) {
        Ok(a) => a,
        Err(AnalysisError::NoChemicalStage) => return Ok(None),
    };
    let rows = table::rows(&analysis);
    let md_rows: Vec<(String, Vec<Option<f64>>)> = rows
        .iter()
        .map(|r| (r.label.clone(), vec![r.value]))
        .collect();
    let md = format!(
        "# Chemical loading\n\nLines e = N − λ log10(σ/1 kPa) in σ_zz; λ, N after the last fluid \
         change, λ0, N0 before the first; σC' by the Casagrande construction; Δe_m, Δe_M from \
         the aggregates' gyration volumes, eq. 3.1's (which drift by more than the fluid's \
         effect) labelled beside them (see `smectite_dem::analysis`). Stresses as simulated, not rescaled to the thesis's \
         σ_ref = 500 kPa at e0 (the `chemical_loading` example does that).\n\n{}",
        table::markdown(&["quantity", "value"], &md_rows)
    );
    for (name, text) in [("analysis.md", md), ("analysis.csv", table::csv(&rows))] {
        let path = dir.join(name);
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(Some(analysis))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use smectite_dem::protocol::curve::{CHEMICAL_STAGE, CurveRecord, UNIAXIAL_STAGE};

    /// A record of a dual-porosity run (e_m = 0.5).
    pub(crate) fn record(stage: &str, sigma_kpa: f64, e: f64, delta0: f64) -> CurveRecord {
        CurveRecord {
            stage: stage.into(),
            step: 0,
            time_s: 0.0,
            e,
            e_macro: e - 0.5,
            e_micro: 0.5,
            e_micro_gyration: 0.5,
            sigma_xx_pa: 0.0,
            sigma_yy_pa: 0.0,
            sigma_zz_pa: sigma_kpa * 1e3,
            sigma_mean_pa: 0.0,
            ke_over_ue: 0.0,
            inertia_number: 0.0,
            coordination: 0.0,
            delta0,
        }
    }

    /// A uniaxial stage to 2000 kPa, then (when `chemical`) a salinisation
    /// at 2000 kPa and a reloading; records 1000 steps apart.
    pub(crate) fn run(chemical: bool) -> Curve {
        let mut records = vec![
            record(UNIAXIAL_STAGE, 500.0, 1.0, 0.123),
            record(UNIAXIAL_STAGE, 1000.0, 0.85, 0.123),
            record(UNIAXIAL_STAGE, 2000.0, 0.7, 0.123),
        ];
        if chemical {
            records.extend([
                record(CHEMICAL_STAGE, 2000.0, 0.6, 0.2),
                record(CHEMICAL_STAGE, 2000.0, 0.5, 0.251),
                record("reloading", 4000.0, 0.45, 0.251),
                record("reloading", 8000.0, 0.35, 0.251),
            ]);
        }
        for (i, r) in records.iter_mut().enumerate() {
            r.step = 1000 * i as u64;
        }
        Curve { records }
    }

    #[test]
    fn a_chemical_run_gets_its_table_and_a_mechanical_one_none() {
        let dir = tempfile::tempdir().unwrap();
        assert!(
            write_if_chemical(&run(false), dir.path())
                .unwrap()
                .is_none()
        );
        assert!(!dir.path().join("analysis.csv").exists());
        let analysis = write_if_chemical(&run(true), dir.path()).unwrap();
        assert!(analysis.is_some());
        let csv = std::fs::read_to_string(dir.path().join("analysis.csv")).unwrap();
        // Δe of the step: 0.5 − 0.7, to rounding.
        let de: f64 = csv
            .lines()
            .find_map(|l| l.strip_prefix("delta_e,"))
            .unwrap()
            .parse()
            .unwrap();
        assert!((de + 0.2).abs() < 1e-12, "{csv}");
        assert!(dir.path().join("analysis.md").exists());
    }
}
