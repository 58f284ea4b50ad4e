//! SVG figures (plotters, pure Rust): the best curves against the data, the
//! parameter samples of each iteration coloured by weight (thesis figs. 4.8
//! and 4.12), and e, e_M, e_m along the best run.

use super::load::CampaignData;
use super::summary::Summary;
use anyhow::{Context, anyhow};
use plotters::coord::combinators::LogCoord;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use smectite_api::{Curve, Scale};
use std::path::{Path, PathBuf};

/// Pixel size of every figure.
pub(crate) const SIZE: (u32, u32) = (800, 600);
/// How many of the heaviest runs the curve figure draws.
const BEST_CURVES: usize = 5;

pub(crate) fn plot_error<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("drawing: {e:?}")
}

/// A chart with a log vertical-stress axis [kPa] over `x` and a linear void
/// ratio axis over `y`, its mesh drawn: the start of every σ–e figure.
pub(crate) fn stress_chart<'a, 'b>(
    root: &'a DrawingArea<SVGBackend<'b>, plotters::coord::Shift>,
    caption: &str,
    (xlo, xhi): (f64, f64),
    (ylo, yhi): (f64, f64),
    y_desc: &str,
) -> anyhow::Result<ChartContext<'a, SVGBackend<'b>, Cartesian2d<LogCoord<f64>, RangedCoordf64>>> {
    let mut chart = ChartBuilder::on(root)
        .caption(caption, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d((xlo..xhi).log_scale(), ylo..yhi)
        .map_err(plot_error)?;
    chart
        .configure_mesh()
        .x_desc("vertical stress σ_zz (kPa)")
        .y_desc(y_desc)
        .draw()
        .map_err(plot_error)?;
    Ok(chart)
}

/// The common end of every figure: the legend, and the file written.
pub(crate) fn finish_with_legend<'a, 'b: 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, SVGBackend<'b>, CT>,
    root: &DrawingArea<SVGBackend<'b>, plotters::coord::Shift>,
) -> anyhow::Result<()> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(plot_error)?;
    root.present().map_err(plot_error)
}

/// Weight fraction t ∈ [0, 1] → light grey (light) to dark red (heavy).
fn weight_colour(t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0);
    let mix = |a: f64, b: f64| (a + (b - a) * t).round() as u8;
    RGBColor(mix(215.0, 150.0), mix(215.0, 0.0), mix(215.0, 20.0))
}

/// Stress range [kPa] spanning the data and the given curves, padded.
fn stress_range(curves: &[&Curve], data_kpa: &[f64]) -> (f64, f64) {
    let xs = curves
        .iter()
        .flat_map(|c| c.x.iter().map(|x| x / 1e3))
        .chain(data_kpa.iter().copied());
    let (lo, hi) = xs
        .filter(|x| *x > 0.0)
        .fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(x), b.max(x)));
    if lo > hi {
        (1.0, 10.0)
    } else {
        (lo / 1.5, hi * 1.5)
    }
}

pub(crate) fn value_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
    if lo > hi {
        (0.0, 1.0)
    } else {
        let pad = ((hi - lo) * 0.05).max(1e-3);
        (lo - pad, hi + pad)
    }
}

/// Positive-stress points of a curve in kPa.
fn points(x: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    x.iter()
        .zip(y)
        .filter(|(x, _)| **x > 0.0)
        .map(|(x, y)| (x / 1e3, *y))
        .collect()
}

/// The heaviest runs of the final posterior, heaviest first.
fn heaviest(data: &CampaignData) -> Vec<(f64, &Curve)> {
    let Some(p) = data.posterior() else {
        return Vec::new();
    };
    let samples = data.all_samples();
    let mut runs: Vec<(f64, &Curve)> = samples
        .iter()
        .enumerate()
        .filter_map(|(i, s)| Some((p.weights.get(i).copied()?, data.curves.get(&s.job_id)?)))
        .collect();
    runs.sort_by(|a, b| b.0.total_cmp(&a.0));
    runs.truncate(BEST_CURVES);
    runs
}

fn best_curves(data: &CampaignData, summary: &Summary, path: &Path) -> anyhow::Result<()> {
    let target = &data.campaign.spec.target;
    let data_kpa: Vec<f64> = target.x.iter().map(|x| x / 1e3).collect();
    let runs = heaviest(data);
    let best = data.curves.get(&summary.best_job);
    let mut all: Vec<&Curve> = runs.iter().map(|r| r.1).collect();
    all.extend(best);
    let (xlo, xhi) = stress_range(&all, &data_kpa);
    let (ylo, yhi) = value_range(
        all.iter()
            .flat_map(|c| c.y.iter().copied())
            .chain(target.y.iter().copied()),
    );
    let root = SVGBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(plot_error)?;
    let mut chart = stress_chart(
        &root,
        "best runs against the data",
        (xlo, xhi),
        (ylo, yhi),
        "void ratio e",
    )?;
    let wmax = runs.first().map_or(1.0, |r| r.0.max(f64::MIN_POSITIVE));
    for (w, c) in runs.iter().rev() {
        chart
            .draw_series(LineSeries::new(
                points(&c.x, &c.y),
                weight_colour(w / wmax).stroke_width(2),
            ))
            .map_err(plot_error)?
            .label(format!("weight {w:.3}"))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], weight_colour(w / wmax))
            });
    }
    if let Some(c) = best {
        chart
            .draw_series(LineSeries::new(points(&c.x, &c.y), BLUE.stroke_width(2)))
            .map_err(plot_error)?
            .label(format!("most probable (job {})", summary.best_job))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE));
    }
    finish_stress_plot(chart, &root, &data_kpa, &target.y, "measured")
}

fn void_ratios(data: &CampaignData, summary: &Summary, path: &Path) -> anyhow::Result<()> {
    let Some(c) = data.curves.get(&summary.best_job) else {
        return Ok(());
    };
    let target = &data.campaign.spec.target;
    let data_kpa: Vec<f64> = target.x.iter().map(|x| x / 1e3).collect();
    let series = [
        ("e", &c.y, BLACK),
        ("e_M (macro)", c.series.get("e_macro").unwrap_or(&c.y), BLUE),
    ];
    let micro = c.series.get("e_micro");
    let (xlo, xhi) = stress_range(&[c], &data_kpa);
    let values =
        c.y.iter()
            .chain(c.series.values().flatten())
            .chain(&target.y)
            .copied();
    let (ylo, yhi) = value_range(values);
    let root = SVGBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(plot_error)?;
    let caption = format!(
        "void ratios along the most probable run (job {})",
        summary.best_job
    );
    let mut chart = stress_chart(&root, &caption, (xlo, xhi), (ylo, yhi), "void ratio")?;
    let mut lines: Vec<(&str, &Vec<f64>, RGBColor)> = series.to_vec();
    if let Some(m) = micro {
        lines.push(("e_m (micro)", m, RED));
    }
    for (name, y, colour) in lines {
        chart
            .draw_series(LineSeries::new(points(&c.x, y), colour.stroke_width(2)))
            .map_err(plot_error)?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
    }
    finish_stress_plot(chart, &root, &data_kpa, &target.y, "measured e")
}

/// The common end of the σ–e figures: the measured points, the legend, and
/// the file written.
fn finish_stress_plot<'a, 'b: 'a>(
    mut chart: ChartContext<'a, SVGBackend<'b>, Cartesian2d<LogCoord<f64>, RangedCoordf64>>,
    root: &DrawingArea<SVGBackend<'b>, plotters::coord::Shift>,
    data_kpa: &[f64],
    measured: &[f64],
    label: &str,
) -> anyhow::Result<()> {
    chart
        .draw_series(
            data_kpa
                .iter()
                .zip(measured)
                .map(|(x, y)| Circle::new((*x, *y), 5, BLACK.filled())),
        )
        .map_err(plot_error)?
        .label(label)
        .legend(|(x, y)| Circle::new((x + 10, y), 5, BLACK.filled()));
    finish_with_legend(&mut chart, root)
}

/// A parameter as plotted (log10 for log-scale parameters): its axis name and range.
fn axis(data: &CampaignData, j: usize) -> (String, (f64, f64)) {
    let p = &data.campaign.spec.parameters[j];
    match p.scale {
        Scale::Log => (format!("log10 {}", p.name), (p.lo.log10(), p.hi.log10())),
        Scale::Linear => (p.name.clone(), (p.lo, p.hi)),
    }
}

/// A value of parameter `j` on its axis.
fn on_axis(data: &CampaignData, j: usize, v: f64) -> f64 {
    match data.campaign.spec.parameters[j].scale {
        Scale::Log => v.log10(),
        Scale::Linear => v,
    }
}

fn samples(data: &CampaignData, iteration: usize, path: &Path) -> anyhow::Result<()> {
    let params = &data.campaign.spec.parameters;
    let weights = data
        .iteration_weights(iteration)
        .context("the iteration has no posterior")?;
    let wmax = weights
        .iter()
        .copied()
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let it = &data.iterations[iteration];
    let pairs: Vec<(usize, usize)> = if params.len() == 1 {
        vec![(0, 0)]
    } else {
        (0..params.len())
            .flat_map(|a| (a + 1..params.len()).map(move |b| (a, b)))
            .collect()
    };
    let cols = pairs.len().min(3);
    let rows = pairs.len().div_ceil(cols);
    let root = SVGBackend::new(path, (SIZE.0, SIZE.1 * rows as u32 / 2 + 80)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_error)?;
    let title = format!(
        "iteration {}: samples coloured by weight (dark = heavy)",
        it.row.iteration
    );
    let root = root
        .titled(&title, ("sans-serif", 20))
        .map_err(plot_error)?;
    // Lightest first, so the heavy samples are drawn on top.
    let mut order: Vec<usize> = (0..it.samples.len()).collect();
    order.sort_by(|a, b| weights[*a].total_cmp(&weights[*b]));
    for (area, &(a, b)) in root.split_evenly((rows, cols)).iter().zip(&pairs) {
        let (xname, xr) = axis(data, a);
        let (yname, yr) = if a == b {
            ("weight".to_string(), (0.0, wmax * 1.05))
        } else {
            axis(data, b)
        };
        let mut chart = ChartBuilder::on(area)
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(50)
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .x_desc(xname)
            .y_desc(yname)
            .x_labels(5)
            .y_labels(5)
            .draw()
            .map_err(plot_error)?;
        let dots = order.iter().filter_map(|&i| {
            let s = &it.samples[i];
            let x = on_axis(data, a, *s.parameters.get(&params[a].name)?);
            let y = if a == b {
                weights[i]
            } else {
                on_axis(data, b, *s.parameters.get(&params[b].name)?)
            };
            Some(Circle::new(
                (x, y),
                4,
                weight_colour(weights[i] / wmax).filled(),
            ))
        });
        chart.draw_series(dots).map_err(plot_error)?;
    }
    root.present().map_err(plot_error)
}

/// Writes every figure into `dir`; returns the files written.
pub fn write_all(
    data: &CampaignData,
    summary: &Summary,
    dir: &Path,
) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut files = Vec::new();
    let curves = dir.join("best_curves.svg");
    best_curves(data, summary, &curves)?;
    files.push(curves);
    if data.curves.contains_key(&summary.best_job) {
        let e = dir.join("void_ratios_best_run.svg");
        void_ratios(data, summary, &e)?;
        files.push(e);
    }
    for (i, it) in data
        .iterations
        .iter()
        .enumerate()
        .filter(|(_, it)| it.posterior.is_some())
    {
        let f = dir.join(format!("samples_iteration_{}.svg", it.row.iteration));
        samples(data, i, &f)?;
        files.push(f);
    }
    Ok(files)
}
