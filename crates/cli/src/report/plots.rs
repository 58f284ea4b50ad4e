//! SVG figures (plotters, pure Rust): the best curves against the data, the
//! parameter samples of each iteration coloured by weight (thesis figs. 4.8
//! and 4.12), and e, e_M, e_m along the best run.

use super::axis::{CurveAxes, STRESS_DESC, XCoord};
use super::legend::{Legend, Mark};
use super::load::CampaignData;
use super::summary::Summary;
use anyhow::{Context, anyhow};
use plotters::coord::combinators::IntoLogRange;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use smectite_api::{Curve, Scale};
use std::path::{Path, PathBuf};

/// Pixel size of every figure: an 800 × 600 chart and the legend's column
/// to its right.
pub(crate) const SIZE: (u32, u32) = (800 + LEGEND_WIDTH, 600);
/// Width of the legend's column, right of the data so it covers none of it.
pub(crate) const LEGEND_WIDTH: u32 = 340;
/// How many of the heaviest runs the curve figure draws.
const BEST_CURVES: usize = 5;

pub(crate) fn plot_error<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("drawing: {e:?}")
}

/// The chart type of a campaign's curve figures (see [`CurveAxes`]).
pub(crate) type CurveChart<'a, 'b> =
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<XCoord, RangedCoordf64>>;

/// A chart with a log vertical-stress axis [kPa] over `x` and a linear void
/// ratio axis over `y`, its mesh drawn: the start of every σ–e figure.
pub(crate) fn stress_chart<'a, 'b>(
    root: &'a DrawingArea<SVGBackend<'b>, plotters::coord::Shift>,
    caption: &str,
    (xlo, xhi): (f64, f64),
    (ylo, yhi): (f64, f64),
    y_desc: &str,
) -> anyhow::Result<CurveChart<'a, 'b>> {
    let x = XCoord::Log((xlo..xhi).log_scale().into());
    chart_with_mesh(root, caption, x, ylo..yhi, (STRESS_DESC, y_desc))
}

/// A chart over `x` and a linear `y`, its mesh drawn with the axes' labels,
/// the legend's column kept free on its right.
pub(crate) fn chart_with_mesh<'a, 'b, X>(
    root: &'a DrawingArea<SVGBackend<'b>, plotters::coord::Shift>,
    caption: &str,
    x: X,
    y: std::ops::Range<f64>,
    (x_desc, y_desc): (&str, &str),
) -> anyhow::Result<ChartContext<'a, SVGBackend<'b>, Cartesian2d<X::CoordDescType, RangedCoordf64>>>
where
    X: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
{
    let mut chart = ChartBuilder::on(root)
        .caption(caption, ("sans-serif", 22))
        .margin(15)
        .margin_right(15 + LEGEND_WIDTH)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(x, y)
        .map_err(plot_error)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_labels(AXIS_LABELS)
        .y_labels(AXIS_LABELS)
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .max_light_lines(LIGHT_LINES)
        .draw()
        .map_err(plot_error)?;
    Ok(chart)
}

/// Labels per axis, and light grid lines between two labelled ones: a log
/// axis otherwise crowds its decade with labels and lines.
const AXIS_LABELS: usize = 8;
const LIGHT_LINES: usize = 9;

/// A tick or legend number: three significant digits (whole numbers from
/// 100 up), no trailing zeros, and powers of ten outside [0.01, 1e5).
pub(crate) fn tick(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        return "0".to_string();
    }
    if !(1e-2..1e5).contains(&a) {
        // Three significant digits in the mantissa too: a linear axis of
        // small values steps by 5e-5, which one digit would round away.
        let text = format!("{v:.2e}");
        let (mantissa, exponent) = text.split_once('e').expect("an exponent");
        return format!("{}e{exponent}", without_trailing_zeros(mantissa));
    }
    let digits = (2 - a.log10().floor() as i32).max(0) as usize;
    without_trailing_zeros(&format!("{v:.digits$}"))
}

/// A decimal number's text without the zeros (and point) ending its fraction.
fn without_trailing_zeros(text: &str) -> String {
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text.to_string()
    }
}

/// A chart of a campaign's curves: the x axis of `axes` over `x` (plotted
/// units) and a linear `y` labelled `y_desc`, its mesh drawn.
pub(crate) fn curve_chart<'a, 'b>(
    root: &'a DrawingArea<SVGBackend<'b>, plotters::coord::Shift>,
    caption: &str,
    axes: &CurveAxes,
    x: (f64, f64),
    (ylo, yhi): (f64, f64),
    y_desc: &str,
) -> anyhow::Result<CurveChart<'a, 'b>> {
    chart_with_mesh(
        root,
        caption,
        axes.x_coord(x),
        ylo..yhi,
        (axes.x_desc, y_desc),
    )
}

/// Weight fraction t ∈ [0, 1] → light grey (light) to dark red (heavy).
fn weight_colour(t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0);
    let mix = |a: f64, b: f64| (a + (b - a) * t).round() as u8;
    RGBColor(mix(215.0, 150.0), mix(215.0, 0.0), mix(215.0, 20.0))
}

/// Whether a run's e_m shows an intra-aggregate porosity: a single-porosity
/// sample's aggregates are its spheres, so its e_m is 0 (to rounding) and its
/// e_M is e, and neither is worth a line or a legend entry.
pub(crate) fn has_micro_porosity(mut e_micro: impl Iterator<Item = f64>) -> bool {
    e_micro.any(|e| e.abs() > 1e-6)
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

/// The heaviest runs of the final posterior other than job `except` (drawn
/// apart), heaviest first, as (weight, job, curve); runs of weight 0 carry
/// nothing to show.
fn heaviest(data: &CampaignData, except: i64) -> Vec<(f64, i64, &Curve)> {
    let Some(p) = data.posterior() else {
        return Vec::new();
    };
    let samples = data.all_samples();
    let mut runs: Vec<(f64, i64, &Curve)> = samples
        .iter()
        .enumerate()
        .filter(|(_, s)| s.job_id != except)
        .filter_map(|(i, s)| {
            let w = p.weights.get(i).copied().filter(|w| *w > 0.0)?;
            Some((w, s.job_id, data.curves.get(&s.job_id)?))
        })
        .collect();
    runs.sort_by(|a, b| b.0.total_cmp(&a.0));
    runs.truncate(BEST_CURVES);
    runs
}

fn best_curves(data: &CampaignData, summary: &Summary, path: &Path) -> anyhow::Result<()> {
    let target = &data.campaign.spec.target_list()[0].curve();
    let axes = CurveAxes::of(&data.campaign.spec.model);
    let measured = axes.points(&target.x, &target.y);
    // ±1 standard deviation of each measured point, when the target has them.
    let bars: Vec<[(f64, f64); 2]> = match &target.y_err {
        Some(err) => measured
            .iter()
            .zip(err)
            .map(|(&(x, y), e)| [(x, y - e), (x, y + e)])
            .collect(),
        None => Vec::new(),
    };
    let runs: Vec<_> = heaviest(data, summary.best_job)
        .into_iter()
        .map(|(w, job, c)| (w, job, axes.points(&c.x, &c.y)))
        .collect();
    let best = data
        .curves
        .get(&summary.best_job)
        .map(|c| axes.points(&c.x, &c.y));
    let all: Vec<(f64, f64)> = runs
        .iter()
        .map(|r| &r.2)
        .chain(&best)
        .chain([&measured])
        .flatten()
        .chain(bars.iter().flatten())
        .copied()
        .collect();
    let root = SVGBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(plot_error)?;
    let mut chart = curve_chart(
        &root,
        "best runs against the data",
        &axes,
        axes.x_range(&all),
        value_range(all.iter().map(|p| p.1)),
        axes.y_desc,
    )?;
    let wmax = runs.first().map_or(1.0, |r| r.0.max(f64::MIN_POSITIVE));
    let mut legend = Legend::default();
    if let Some(points) = best {
        chart
            .draw_series(LineSeries::new(points, BLUE.stroke_width(2)))
            .map_err(plot_error)?;
        legend.add(
            format!("most probable (job {})", summary.best_job),
            Mark::Line(BLUE.stroke_width(2)),
        );
    }
    // Heaviest last, on top; listed heaviest first.
    for (w, _, points) in runs.iter().rev() {
        let colour = weight_colour(w / wmax);
        chart
            .draw_series(LineSeries::new(points.clone(), colour.stroke_width(2)))
            .map_err(plot_error)?;
    }
    for (w, job, _) in &runs {
        let style = weight_colour(w / wmax).stroke_width(2);
        legend.add(format!("job {job}, weight {}", tick(*w)), Mark::Line(style));
    }
    chart
        .draw_series(bars.into_iter().map(|b| PathElement::new(b, BLACK)))
        .map_err(plot_error)?;
    let label = match target.y_err {
        Some(_) => "measured (± 1 s.d.)",
        None => "measured",
    };
    finish_curve_plot(chart, &root, &measured, label, legend)
}

fn void_ratios(data: &CampaignData, summary: &Summary, path: &Path) -> anyhow::Result<()> {
    let Some(c) = data.curves.get(&summary.best_job) else {
        return Ok(());
    };
    let target = &data.campaign.spec.target_list()[0].curve();
    let axes = CurveAxes::of(&data.campaign.spec.model);
    // The curve's y and the measured points are void ratios only when the
    // observable's y is e; e_M and e_m always are.
    let line = |name, y: &[f64], colour| (name, axes.points(&c.x, y), colour);
    let mut lines = Vec::new();
    if axes.y_is_void_ratio {
        lines.push(line("e", &c.y, BLACK));
    }
    // Only a run reporting an intra-aggregate porosity has an e_M and e_m.
    if let (Some(macro_e), Some(micro_e)) = (c.series.get("e_macro"), c.series.get("e_micro"))
        && has_micro_porosity(micro_e.iter().copied())
    {
        lines.push(line("e_M (macro)", macro_e, BLUE));
        lines.push(line("e_m (micro)", micro_e, RED));
    }
    let measured = match axes.y_is_void_ratio {
        true => axes.points(&target.x, &target.y),
        false => Vec::new(),
    };
    let all: Vec<(f64, f64)> = lines
        .iter()
        .flat_map(|l| &l.1)
        .chain(&measured)
        .copied()
        .collect();
    let root = SVGBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(plot_error)?;
    let caption = format!(
        "void ratios along the most probable run (job {})",
        summary.best_job
    );
    let x = axes.x_range(&all);
    let y = value_range(all.iter().map(|p| p.1));
    let mut chart = curve_chart(&root, &caption, &axes, x, y, "void ratio")?;
    let mut legend = Legend::default();
    for (name, points, colour) in lines {
        chart
            .draw_series(LineSeries::new(points, colour.stroke_width(2)))
            .map_err(plot_error)?;
        legend.add(name, Mark::Line(colour.stroke_width(2)));
    }
    finish_curve_plot(chart, &root, &measured, "measured e", legend)
}

/// The common end of the curve figures: the measured points (plotted units),
/// the legend, and the file written.
pub(crate) fn finish_curve_plot<'a, 'b: 'a>(
    mut chart: CurveChart<'a, 'b>,
    root: &DrawingArea<SVGBackend<'b>, plotters::coord::Shift>,
    measured: &[(f64, f64)],
    label: &str,
    mut legend: Legend,
) -> anyhow::Result<()> {
    if !measured.is_empty() {
        chart
            .draw_series(measured.iter().map(|p| Circle::new(*p, 5, BLACK.filled())))
            .map_err(plot_error)?;
        legend.add(label, Mark::Dot(BLACK.filled()));
    }
    legend.finish(root)
}

/// The unit of a calibration parameter of `smectite_dem::sample::parameters`
/// ("–" for a ratio), or `None` for a name it does not define.
fn unit(name: &str) -> Option<&'static str> {
    Some(match name {
        "k1" => "N/m",
        "r" => "m",
        "density" => "kg/m³",
        "rk_c" | "rk_t" | "mu" | "D_s" | "delta0" | "restitution" => "–",
        _ => return None,
    })
}

/// A parameter as plotted (log10 for log-scale parameters): its axis name,
/// with its unit when known, and range.
fn axis(data: &CampaignData, j: usize) -> (String, (f64, f64)) {
    let p = &data.campaign.spec.parameters[j];
    let name = match unit(&p.name) {
        Some(u) => format!("{} ({u})", p.name),
        None => p.name.clone(),
    };
    match p.scale {
        Scale::Log => (format!("log10 {name}"), (p.lo.log10(), p.hi.log10())),
        Scale::Linear => (name, (p.lo, p.hi)),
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
        // Room for a tick label of tick()'s at most 7 characters and the
        // axis name beside it.
        let mut chart = ChartBuilder::on(area)
            .margin(10)
            .margin_right(20)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .x_desc(xname)
            .y_desc(yname)
            .x_labels(4)
            .y_labels(5)
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&|v| tick(*v))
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

#[cfg(test)]
mod tests {
    use super::*;
    use smectite_api::CampaignStatus;
    use smectite_store::CampaignRow;
    use std::collections::BTreeMap;

    #[test]
    fn tick_labels_keep_three_significant_digits_without_trailing_zeros() {
        for (v, text) in [
            (500.0, "500"),
            (2000.0, "2000"),
            (0.5, "0.5"),
            (0.86, "0.86"),
            (1.25, "1.25"),
            (0.0, "0"),
            (1e6, "1e6"),
            (2e-5, "2e-5"),
            (1.5e-4, "1.5e-4"),
            (1.25e6, "1.25e6"),
        ] {
            assert_eq!(tick(v), text, "{v}");
        }
    }

    /// A finished campaign on `model` with target `x` → `y` and one run
    /// (job 7) through the same points.
    fn campaign(model: serde_json::Value, x: &[f64], y: &[f64]) -> (CampaignData, Summary) {
        let spec = serde_json::json!({"name": "c", "model": model,
            "parameters": [{"name": "mu", "lo": 0.02, "hi": 0.5}],
            "target": {"x": x, "y": y}, "seed": 1});
        let campaign = CampaignRow {
            id: 1,
            spec: serde_json::from_value(spec).unwrap(),
            status: CampaignStatus::Finished,
            iteration: 0,
            stop_reason: None,
            created_at: 0.0,
        };
        let series = BTreeMap::from([
            ("e_macro".to_string(), vec![0.6; x.len()]),
            ("e_micro".to_string(), vec![0.3; x.len()]),
        ]);
        let run = Curve {
            x: x.to_vec(),
            y: y.to_vec(),
            series,
        };
        let data = CampaignData {
            campaign,
            iterations: Vec::new(),
            curves: BTreeMap::from([(7, run)]),
        };
        let summary = Summary {
            iteration: 0,
            ess: 1.0,
            low_ess: true,
            min_ess: 2.0,
            sigma: 1.0,
            log_evidence: None,
            modes: Vec::new(),
            rows: Vec::new(),
            best_job: 7,
            errors: Vec::new(),
        };
        (data, summary)
    }

    /// The horizontal centres of the SVG's circles, in drawing order.
    fn circle_xs(svg: &str) -> Vec<f64> {
        svg.split("<circle cx=\"")
            .skip(1)
            .map(|rest| rest.split('"').next().unwrap().parse().unwrap())
            .collect()
    }

    /// The SVG's texts (plotters writes each on a line of its own).
    fn texts(svg: &str) -> Vec<&str> {
        svg.lines()
            .map(str::trim)
            .filter(|l| !l.is_empty() && !l.starts_with('<'))
            .collect()
    }

    /// Draws `figure` into a temporary SVG and returns its text.
    fn drawn(
        figure: fn(&CampaignData, &Summary, &Path) -> anyhow::Result<()>,
        (data, summary): &(CampaignData, Summary),
    ) -> String {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("figure.svg");
        figure(data, summary, &path).unwrap();
        std::fs::read_to_string(path).unwrap()
    }

    #[test]
    fn a_time_observable_is_drawn_on_a_linear_time_axis_labelled_from_the_observable() {
        let model = serde_json::json!({"kind": "dem_oedometer", "preset": "DW_NC_Sa_Mo_1600",
            "clusters": 16, "particles_per_cluster": 20,
            "observable": {"stages": ["chemical"], "x": "time_s", "y": "volumetric_strain"}});
        let time = campaign(model, &[1e-4, 2e-4, 3e-4], &[0.05, 0.08, 0.1]);
        let svg = drawn(best_curves, &time);
        let labels = texts(&svg);
        assert!(
            labels.contains(&"simulated time since the first record (s)"),
            "{labels:?}"
        );
        assert!(
            labels.contains(&"volumetric strain (e0 − e)/(1 + e0)"),
            "{labels:?}"
        );
        assert!(!labels.contains(&STRESS_DESC), "{labels:?}");
        // Equal steps in time are equal steps on a linear axis (on a log
        // axis they would shrink by ln 1.5 / ln 2); pixels are integers, so
        // the gaps agree to a pixel.
        let xs = circle_xs(&svg);
        assert_eq!(
            xs.len(),
            4,
            "three measured points and the legend's: {xs:?}"
        );
        assert!(((xs[1] - xs[0]) - (xs[2] - xs[1])).abs() <= 1.0, "{xs:?}");
        // The time ticks (the only labels between 1e-5 and 1e-3 s here) read
        // as increasing times: none is rounded onto its neighbour.
        let ticks: Vec<f64> = labels
            .iter()
            .filter_map(|l| l.parse().ok())
            .filter(|t| (1e-5..1e-3).contains(t))
            .collect();
        assert!(ticks.len() >= 3, "{labels:?}");
        assert!(ticks.windows(2).all(|w| w[0] < w[1]), "{labels:?}");
        // The run's y is a strain: only e_M and e_m are void ratios, and the
        // measured strains are not drawn on the void-ratio figure.
        let svg = drawn(void_ratios, &time);
        let labels = texts(&svg);
        assert!(labels.contains(&"simulated time since the first record (s)"));
        assert!(
            labels.contains(&"e_M (macro)") && !labels.contains(&"e"),
            "{labels:?}"
        );
        assert!(circle_xs(&svg).is_empty(), "no measured points: {labels:?}");
    }

    #[test]
    fn the_default_observable_keeps_the_log_stress_axis_in_kpa() {
        let stress = campaign(
            serde_json::json!({"kind": "synthetic"}),
            &[1e5, 1e6, 1e7],
            &[1.0, 0.9, 0.8],
        );
        let svg = drawn(best_curves, &stress);
        let labels = texts(&svg);
        assert!(labels.contains(&STRESS_DESC) && labels.contains(&"void ratio e"));
        // Each point ten times the last: equal gaps on a log axis.
        let xs = circle_xs(&svg);
        assert!(((xs[1] - xs[0]) - (xs[2] - xs[1])).abs() <= 1.0, "{xs:?}");
        let svg = drawn(void_ratios, &stress);
        let labels = texts(&svg);
        assert!(
            labels.contains(&"e") && labels.contains(&"measured e"),
            "{labels:?}"
        );
    }
}
