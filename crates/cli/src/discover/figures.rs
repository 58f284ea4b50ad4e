//! The discovery's SVG figures, drawn with the campaign report's chart helpers:
//! `fit.svg`, the data with the base and the extended model's posterior-predictive bands
//! (mean ± 2 std), and `residuals.svg`, the standardised residuals before and after
//! against the noise band (|z| ≤ 1 and 2).

use crate::report::axis::CurveAxes;
use crate::report::legend::{Legend, Mark};
use crate::report::plots::{
    CurveChart, SIZE, curve_chart, finish_curve_plot, plot_error, value_range,
};
use plotters::prelude::*;
use smectite_discover::DiscoveryReport;
use smectite_discover::report::ModelReport;
use std::path::{Path, PathBuf};

/// The figure files, as `report.md` links them.
pub const FIT: &str = "fit.svg";
/// See [`FIT`].
pub const RESIDUALS: &str = "residuals.svg";

/// The base (blue) and the model after (red), with their labels.
fn models(report: &DiscoveryReport) -> Vec<(&ModelReport, RGBColor, String)> {
    let mut out = vec![(&report.base, BLUE, "base".to_string())];
    if let Some(m) = after(report) {
        out.push((m, RED, format!("with `{}`", m.name)));
    }
    out
}

/// The extended model the verdict points at.
fn after(report: &DiscoveryReport) -> Option<&ModelReport> {
    let name = report.disagreement.after_model.as_ref()?;
    report.candidate(name)?.model.as_ref()
}

/// Writes both figures into `dir`; returns their paths.
pub fn write(
    report: &DiscoveryReport,
    axes: &CurveAxes,
    dir: &Path,
) -> anyhow::Result<Vec<PathBuf>> {
    let fit = dir.join(FIT);
    let residuals = dir.join(RESIDUALS);
    fit_figure(report, axes, &fit)?;
    residual_figure(report, axes, &residuals)?;
    Ok(vec![fit, residuals])
}

/// A band as a closed outline: the upper edge left to right, the lower right to left.
fn band(axes: &CurveAxes, x: &[f64], lo: &[f64], hi: &[f64]) -> Vec<(f64, f64)> {
    let mut outline = axes.points(x, hi);
    let mut lower = axes.points(x, lo);
    lower.reverse();
    outline.extend(lower);
    outline
}

fn draw_band(
    chart: &mut CurveChart<'_, '_>,
    outline: Vec<(f64, f64)>,
    mean: Vec<(f64, f64)>,
    colour: RGBColor,
    label: &str,
    legend: &mut Legend,
) -> anyhow::Result<()> {
    chart
        .draw_series(std::iter::once(Polygon::new(
            outline,
            colour.mix(0.18).filled(),
        )))
        .map_err(plot_error)?;
    chart
        .draw_series(LineSeries::new(mean, colour.stroke_width(2)))
        .map_err(plot_error)?;
    legend.add(label, Mark::Line(colour.stroke_width(2)));
    Ok(())
}

fn fit_figure(report: &DiscoveryReport, axes: &CurveAxes, path: &Path) -> anyhow::Result<()> {
    let x = &report.data.x;
    let measured = axes.points(x, &report.data.y);
    let drawn: Vec<_> = models(report)
        .into_iter()
        .map(|(m, colour, label)| {
            let lo: Vec<f64> = m
                .predictive_mean
                .iter()
                .zip(&m.predictive_std)
                .map(|(u, s)| u - 2.0 * s)
                .collect();
            let hi: Vec<f64> = m
                .predictive_mean
                .iter()
                .zip(&m.predictive_std)
                .map(|(u, s)| u + 2.0 * s)
                .collect();
            let outline = band(axes, x, &lo, &hi);
            let mean = axes.points(x, &m.predictive_mean);
            (
                outline,
                mean,
                colour,
                format!("{label}: predictive mean ± 2 std"),
            )
        })
        .collect();
    let all: Vec<(f64, f64)> = drawn
        .iter()
        .flat_map(|d| d.0.iter())
        .chain(&measured)
        .copied()
        .collect();
    let root = SVGBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(plot_error)?;
    let mut chart = curve_chart(
        &root,
        "data and posterior-predictive bands",
        axes,
        axes.x_range(&all),
        value_range(all.iter().map(|p| p.1)),
        axes.y_desc,
    )?;
    let mut legend = Legend::default();
    for (outline, mean, colour, label) in drawn {
        draw_band(&mut chart, outline, mean, colour, &label, &mut legend)?;
    }
    finish_curve_plot(chart, &root, &measured, "measured", legend)
}

fn residual_figure(report: &DiscoveryReport, axes: &CurveAxes, path: &Path) -> anyhow::Result<()> {
    let x = &report.data.x;
    let lines: Vec<_> = models(report)
        .into_iter()
        .map(|(m, colour, label)| (axes.points(x, &m.z), colour, label))
        .collect();
    let xs: Vec<(f64, f64)> = lines.iter().flat_map(|l| l.0.iter()).copied().collect();
    let (xlo, xhi) = axes.x_range(&xs);
    let (zlo, zhi) = value_range(xs.iter().map(|p| p.1).chain([-2.5, 2.5]));
    let root = SVGBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(plot_error)?;
    let mut chart = curve_chart(
        &root,
        "standardised residuals against the noise band",
        axes,
        (xlo, xhi),
        (zlo, zhi),
        "standardised residual (y − μ)/s",
    )?;
    let mut legend = Legend::default();
    for (k, colour) in [
        (2.0, RGBColor(235, 235, 235)),
        (1.0, RGBColor(205, 205, 205)),
    ] {
        let outline = vec![(xlo, k), (xhi, k), (xhi, -k), (xlo, -k)];
        chart
            .draw_series(std::iter::once(Polygon::new(outline, colour.filled())))
            .map_err(plot_error)?;
        legend.add(format!("|z| ≤ {k}"), Mark::Line(colour.stroke_width(8)));
    }
    for (points, colour, label) in lines {
        chart
            .draw_series(LineSeries::new(points.clone(), colour.stroke_width(2)))
            .map_err(plot_error)?;
        legend.add(label, Mark::Line(colour.stroke_width(2)));
        chart
            .draw_series(
                points
                    .into_iter()
                    .map(|p| Circle::new(p, 4, colour.filled())),
            )
            .map_err(plot_error)?;
    }
    drop(chart);
    legend.finish(&root)
}
