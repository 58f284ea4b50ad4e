//! The chemical-loading outputs of a run folder (thesis ch. 5): the
//! analysis table (`analysis.md`, `analysis.csv`, like tables 5.1–5.5) and
//! its figures (`plots/e_log_sigma.svg` with the compression lines, like
//! figs. 5.2–5.6, and `plots/void_ratios.svg`, e, e_m and e_M along the run).

use crate::report::plots::{SIZE, finish_with_legend, plot_error, stress_chart, value_range};
use anyhow::Context;
use plotters::prelude::*;
use smectite_dem::analysis::branches::{Direction, FluidChange, Piece, pieces};
use smectite_dem::analysis::line::CompressionLine;
use smectite_dem::analysis::{AnalysisError, ChemicalAnalysis, analyse, table};
use smectite_dem::protocol::curve::{Curve, CurveRecord};
use std::path::{Path, PathBuf};

/// One column of the curve.
type Column = fn(&CurveRecord) -> f64;

/// Writes the analysis and its figures into `dir` when the run has a
/// chemical stage; returns the files written (none for a mechanical run).
pub fn write_if_chemical(curve: &Curve, dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let analysis = match analyse(curve) {
        Ok(a) => a,
        Err(AnalysisError::NoChemicalStage) => return Ok(Vec::new()),
    };
    let rows = table::rows(&analysis);
    let md_rows: Vec<(String, Vec<Option<f64>>)> = rows
        .iter()
        .map(|r| (r.label.clone(), vec![r.value]))
        .collect();
    let md = format!(
        "# Chemical loading\n\nLines e = N − λ log10(σ/1 kPa) in σ_zz; λ, N after the last fluid \
         change, λ0, N0 before the first; σC' by the Casagrande construction (see \
         `smectite_dem::analysis`). Stresses as simulated, not rescaled to the thesis's \
         σ_ref = 500 kPa at e0 (the `chemical_loading` example does that).\n\n{}",
        table::markdown(&["quantity", "value"], &md_rows)
    );
    let write = |name: &str, text: &str| -> anyhow::Result<PathBuf> {
        let path = dir.join(name);
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
        Ok(path)
    };
    let mut files = vec![
        write("analysis.md", &md)?,
        write("analysis.csv", &table::csv(&rows))?,
    ];
    let plots = dir.join("plots");
    std::fs::create_dir_all(&plots).with_context(|| format!("creating {}", plots.display()))?;
    let pieces = pieces(curve);
    let e_log_sigma = plots.join("e_log_sigma.svg");
    compression_figure(curve, &pieces, &analysis, &e_log_sigma)?;
    files.push(e_log_sigma);
    let along = plots.join("void_ratios.svg");
    void_ratio_figure(curve, &pieces, &along)?;
    files.push(along);
    Ok(files)
}

/// Colour and legend name of a piece of the run.
fn style(piece: &Piece) -> (RGBColor, &'static str) {
    match piece {
        Piece::Branch(Direction::Loading, _) => (BLACK, "loading"),
        Piece::Branch(Direction::Unloading, _) => (RGBColor(0, 130, 0), "unloading"),
        Piece::Chemical(FluidChange::Salinisation, _) => (RED, "salinisation"),
        Piece::Chemical(FluidChange::Desalinisation, _) => (BLUE, "desalinisation"),
    }
}

/// e–log σ_zz of the oedometric records with the fitted lines (figs. 5.2–5.6).
fn compression_figure(
    curve: &Curve,
    pieces: &[Piece],
    a: &ChemicalAnalysis,
    path: &Path,
) -> anyhow::Result<()> {
    let r = &curve.records;
    let start = pieces
        .first()
        .map_or(0, |p| p.range().start.saturating_sub(1));
    let shown = || r[start..].iter().filter(|x| x.sigma_zz_pa > 0.0);
    let (lo, hi) = shown()
        .map(|x| x.sigma_zz_pa / 1e3)
        .fold((f64::MAX, f64::MIN), |(a, b), s| (a.min(s), b.max(s)));
    let (xlo, xhi) = if lo < hi {
        (lo / 1.2, hi * 1.2)
    } else {
        (1.0, 10.0)
    };
    let (ylo, yhi) = value_range(shown().map(|x| x.e));
    let root = SVGBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(plot_error)?;
    let mut chart = stress_chart(
        &root,
        "void ratio against vertical stress",
        (xlo, xhi),
        (ylo, yhi),
        "void ratio e",
    )?;
    let mut labelled = Vec::new();
    for piece in pieces {
        let (colour, name) = style(piece);
        let range = piece.range();
        // Start each piece at the record before it, so the path is unbroken.
        let from = range.start.saturating_sub(1).max(start);
        let pts: Vec<(f64, f64)> = r[from..range.end]
            .iter()
            .filter(|x| x.sigma_zz_pa > 0.0)
            .map(|x| (x.sigma_zz_pa / 1e3, x.e))
            .collect();
        let series = chart
            .draw_series(LineSeries::new(pts, colour.stroke_width(2)))
            .map_err(plot_error)?;
        if !labelled.contains(&name) {
            labelled.push(name);
            series
                .label(name)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
        }
    }
    let lines = [
        (a.ncl_before, "NCL before", RGBColor(120, 120, 120)),
        (a.ncl_after, "NCL after", RGBColor(200, 120, 0)),
        (a.unloading, "unloading line (κ)", RGBColor(0, 130, 0)),
    ];
    for (line, name, colour) in lines {
        let Some(line) = line else { continue };
        chart
            .draw_series(DashedLineSeries::new(
                line_points(&line, xlo, xhi),
                6,
                4,
                colour.stroke_width(1),
            ))
            .map_err(plot_error)?
            .label(format!("{name}: slope {:.3}, N {:.3}", line.slope, line.n))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
    }
    let marks = [(Some(a.sigma0_pa), "σ0'"), (a.sigma_c_pa, "σC'")];
    for (sigma, name) in marks {
        let Some(s) = sigma else { continue };
        let s = s / 1e3;
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(s, ylo), (s, yhi)],
                BLACK.mix(0.4),
            )))
            .map_err(plot_error)?;
        chart
            .draw_series(std::iter::once(Text::new(
                format!("{name} = {s:.0} kPa"),
                (
                    s,
                    yhi - (yhi - ylo) * if name == "σ0'" { 0.05 } else { 0.1 },
                ),
                ("sans-serif", 14),
            )))
            .map_err(plot_error)?;
    }
    finish_with_legend(&mut chart, &root)
}

/// A compression line sampled across the figure's stress range [kPa].
fn line_points(line: &CompressionLine, xlo: f64, xhi: f64) -> Vec<(f64, f64)> {
    (0..=20)
        .map(|i| {
            let s = xlo * (xhi / xlo).powf(i as f64 / 20.0);
            (s, line.void_ratio_at(s * 1e3))
        })
        .collect()
}

/// e, e_M and e_m against the step over the oedometric part, the chemical
/// steps shaded.
fn void_ratio_figure(curve: &Curve, pieces: &[Piece], path: &Path) -> anyhow::Result<()> {
    let r = &curve.records;
    let start = pieces
        .first()
        .map_or(0, |p| p.range().start.saturating_sub(1));
    let shown = &r[start..];
    let steps = |i: usize| r[i].step as f64;
    let (xlo, xhi) = (steps(start), steps(r.len() - 1).max(steps(start) + 1.0));
    let (ylo, yhi) = value_range(shown.iter().flat_map(|x| [x.e, x.e_macro, x.e_micro]));
    let root = SVGBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(plot_error)?;
    let mut chart = ChartBuilder::on(&root)
        .caption("void ratios along the run", ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(xlo..xhi, ylo..yhi)
        .map_err(plot_error)?;
    chart
        .configure_mesh()
        .x_desc("step")
        .y_desc("void ratio")
        .draw()
        .map_err(plot_error)?;
    for piece in pieces.iter().filter(|p| matches!(p, Piece::Chemical(..))) {
        let (colour, _) = style(piece);
        let range = piece.range();
        let (a, b) = (steps(range.start.saturating_sub(1)), steps(range.end - 1));
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(a, ylo), (b, yhi)],
                colour.mix(0.12).filled(),
            )))
            .map_err(plot_error)?;
    }
    let series: [(&str, Column, RGBColor); 3] = [
        ("e", |x| x.e, BLACK),
        ("e_M (macro)", |x| x.e_macro, BLUE),
        ("e_m (micro)", |x| x.e_micro, RED),
    ];
    for (name, value, colour) in series {
        chart
            .draw_series(LineSeries::new(
                shown.iter().map(|x| (x.step as f64, value(x))),
                colour.stroke_width(2),
            ))
            .map_err(plot_error)?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
    }
    finish_with_legend(&mut chart, &root)
}

#[cfg(test)]
mod tests {
    use super::*;
    use smectite_dem::protocol::curve::{CHEMICAL_STAGE, UNIAXIAL_STAGE};

    fn record(stage: &str, sigma_kpa: f64, e: f64, delta0: f64) -> CurveRecord {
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

    #[test]
    fn a_chemical_run_gets_its_table_and_figures_and_a_mechanical_one_none() {
        let dir = tempfile::tempdir().unwrap();
        let mut records = vec![
            record(UNIAXIAL_STAGE, 500.0, 1.0, 0.123),
            record(UNIAXIAL_STAGE, 1000.0, 0.85, 0.123),
            record(UNIAXIAL_STAGE, 2000.0, 0.7, 0.123),
        ];
        let mechanical = Curve {
            records: records.clone(),
        };
        assert!(
            write_if_chemical(&mechanical, dir.path())
                .unwrap()
                .is_empty()
        );
        records.extend([
            record(CHEMICAL_STAGE, 2000.0, 0.6, 0.2),
            record(CHEMICAL_STAGE, 2000.0, 0.5, 0.251),
            record("reloading", 4000.0, 0.45, 0.251),
            record("reloading", 8000.0, 0.35, 0.251),
        ]);
        for (i, r) in records.iter_mut().enumerate() {
            r.step = 1000 * i as u64;
        }
        let files = write_if_chemical(&Curve { records }, dir.path()).unwrap();
        assert_eq!(files.len(), 4);
        let csv = std::fs::read_to_string(dir.path().join("analysis.csv")).unwrap();
        // Δe of the step: 0.5 − 0.7, to rounding.
        let de: f64 = csv
            .lines()
            .find_map(|l| l.strip_prefix("delta_e,"))
            .unwrap()
            .parse()
            .unwrap();
        assert!((de + 0.2).abs() < 1e-12, "{csv}");
        let svg = std::fs::read_to_string(dir.path().join("plots/e_log_sigma.svg")).unwrap();
        assert!(svg.contains("salinisation") && svg.contains("NCL before"));
    }
}
