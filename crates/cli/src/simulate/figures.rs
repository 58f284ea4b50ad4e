//! The figures of every `smectite simulate` run, in `plots/`:
//! `e_log_sigma.svg`, e against log σ_zz over the oedometric records, by
//! branch (with a chemical run's compression lines and σ0', σC', like thesis
//! figs. 5.2–5.6), and `void_ratios.svg`, e (and e_M, e_m for a
//! dual-porosity sample) against the step, chemical steps shaded.

use crate::report::legend::{Legend, Mark};
use crate::report::plots::{
    SIZE, chart_with_mesh, has_micro_porosity, plot_error, stress_chart, value_range,
};
use anyhow::Context;
use plotters::prelude::*;
use smectite_dem::analysis::ChemicalAnalysis;
use smectite_dem::analysis::branches::{Direction, FluidChange, Piece, pieces};
use smectite_dem::analysis::line::CompressionLine;
use smectite_dem::protocol::curve::{Curve, CurveRecord};
use std::path::{Path, PathBuf};

/// One column of the curve.
type Column = fn(&CurveRecord) -> f64;

/// Writes the run's figures into `dir/plots`, with `analysis`'s lines when
/// the run had a chemical stage; returns the files written (none for a run
/// without records).
pub fn write(
    curve: &Curve,
    analysis: Option<&ChemicalAnalysis>,
    dir: &Path,
) -> anyhow::Result<Vec<PathBuf>> {
    if curve.records.is_empty() {
        return Ok(Vec::new());
    }
    let plots = dir.join("plots");
    std::fs::create_dir_all(&plots).with_context(|| format!("creating {}", plots.display()))?;
    let pieces = pieces(curve);
    let e_log_sigma = plots.join("e_log_sigma.svg");
    compression_figure(curve, &pieces, analysis, &e_log_sigma)?;
    let along = plots.join("void_ratios.svg");
    void_ratio_figure(curve, &pieces, &along)?;
    Ok(vec![e_log_sigma, along])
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
    analysis: Option<&ChemicalAnalysis>,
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
    let mut legend = Legend::default();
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
        chart
            .draw_series(LineSeries::new(pts, colour.stroke_width(2)))
            .map_err(plot_error)?;
        legend.add(name, Mark::Line(colour.stroke_width(2)));
    }
    let Some(a) = analysis else {
        return legend.finish(&root);
    };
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
            .map_err(plot_error)?;
        legend.add(
            format!("{name}: slope {:.3}, N {:.3}", line.slope, line.n),
            Mark::Dashed(colour.stroke_width(1)),
        );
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
    legend.finish(&root)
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
    let micro = has_micro_porosity(shown.iter().map(|x| x.e_micro));
    let (ylo, yhi) = value_range(shown.iter().flat_map(|x| {
        [x.e].into_iter().chain(
            micro
                .then_some([x.e_macro, x.e_micro])
                .into_iter()
                .flatten(),
        )
    }));
    let root = SVGBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(plot_error)?;
    let mut chart = chart_with_mesh(
        &root,
        "void ratios along the run",
        xlo..xhi,
        ylo..yhi,
        ("step", "void ratio"),
    )?;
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
    let mut series: Vec<(&str, Column, RGBColor)> = vec![("e", |x| x.e, BLACK)];
    // A single-porosity sample's e_M is e and its e_m 0: not drawn.
    if micro {
        series.push(("e_M (macro)", |x| x.e_macro, BLUE));
        series.push(("e_m (micro)", |x| x.e_micro, RED));
    }
    let mut legend = Legend::default();
    for (name, value, colour) in series {
        chart
            .draw_series(LineSeries::new(
                shown.iter().map(|x| (x.step as f64, value(x))),
                colour.stroke_width(2),
            ))
            .map_err(plot_error)?;
        legend.add(name, Mark::Line(colour.stroke_width(2)));
    }
    legend.finish(&root)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chemistry::tests::run;
    use crate::chemistry::write_if_chemical;

    fn figures(curve: &Curve) -> (String, String) {
        let dir = tempfile::tempdir().unwrap();
        let analysis = write_if_chemical(curve, dir.path()).unwrap();
        let files = write(curve, analysis.as_ref(), dir.path()).unwrap();
        assert_eq!(files.len(), 2);
        let read = |f: &str| std::fs::read_to_string(dir.path().join("plots").join(f)).unwrap();
        (read("e_log_sigma.svg"), read("void_ratios.svg"))
    }

    #[test]
    fn a_mechanical_run_gets_its_figures_without_compression_lines() {
        let (sigma, along) = figures(&run(false));
        assert!(sigma.contains("loading") && !sigma.contains("NCL before"));
        assert!(along.contains("e_M (macro)") && along.contains("e_m (micro)"));
    }

    #[test]
    fn a_chemical_run_draws_its_lines_and_shaded_steps() {
        let (sigma, _) = figures(&run(true));
        assert!(sigma.contains("salinisation") && sigma.contains("NCL before"));
    }

    #[test]
    fn a_single_porosity_run_draws_no_macro_or_micro_void_ratio() {
        let mut curve = run(false);
        for r in &mut curve.records {
            (r.e_macro, r.e_micro) = (r.e, 0.0);
        }
        let (_, along) = figures(&curve);
        assert!(!along.contains("e_M") && !along.contains("e_m"), "{along}");
    }

    #[test]
    fn a_run_without_records_gets_no_figures() {
        let dir = tempfile::tempdir().unwrap();
        let none = write(&Curve { records: vec![] }, None, dir.path()).unwrap();
        assert!(none.is_empty() && !dir.path().join("plots").exists());
    }
}
