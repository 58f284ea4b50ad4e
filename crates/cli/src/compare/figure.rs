//! `uniaxial_vs_data.svg`: e against log σ_zz of every run's uniaxial stage,
//! rescaled (solid) and as simulated (thin, faded), with its fluid's measured
//! points; one colour per run.

use super::{CommonRescaling, RunComparison};
use crate::report::legend::{Legend, Mark};
use crate::report::plots::{SIZE, plot_error, stress_chart, tick, value_range};
use plotters::prelude::*;
use smectite_dem::protocol::curve::UNIAXIAL_STAGE;
use std::path::{Path, PathBuf};

/// Colours of the runs, in `--run` order (repeated past the sixth).
const PALETTE: [RGBColor; 6] = [
    RGBColor(0, 90, 200),
    RGBColor(200, 30, 30),
    RGBColor(0, 140, 60),
    RGBColor(220, 130, 0),
    RGBColor(130, 50, 160),
    RGBColor(90, 90, 90),
];

/// (σ_zz × factor [kPa], e) of a run's uniaxial records with positive stress.
fn stage_points(run: &RunComparison, factor: f64) -> Vec<(f64, f64)> {
    run.curve
        .stage(UNIAXIAL_STAGE)
        .filter(|r| r.sigma_zz_pa > 0.0)
        .map(|r| (r.sigma_zz_pa * factor / 1e3, r.e))
        .collect()
}

/// Writes the figure to `path` and returns it. With a common factor every
/// run is drawn rescaled by it, otherwise by its own.
pub(crate) fn write(
    runs: &[RunComparison],
    common: Option<&CommonRescaling>,
    path: &Path,
) -> anyhow::Result<PathBuf> {
    // Per run: its colour, the rescaled stage and its legend (if it can be
    // rescaled), the stage as simulated, and its data.
    let drawn: Vec<_> = runs
        .iter()
        .zip(PALETTE.iter().cycle())
        .map(|(run, colour)| {
            let rescaled = match common {
                Some(c) => Some((c.factor, format!("×{} ({}'s)", tick(c.factor), c.fluid))),
                None => run
                    .comparison
                    .rescaling
                    .map(|r| (r.factor, format!("×{}", tick(r.factor)))),
            }
            .map(|(factor, label)| (stage_points(run, factor), label));
            let data: Vec<(f64, f64)> = run
                .comparison
                .points
                .iter()
                .map(|p| (p.point.sigma_v_kpa, p.point.e))
                .collect();
            (run, *colour, rescaled, stage_points(run, 1.0), data)
        })
        .collect();
    let all = || {
        drawn.iter().flat_map(|(_, _, rescaled, simulated, data)| {
            rescaled
                .iter()
                .flat_map(|(points, _)| points)
                .chain(simulated)
                .chain(data)
        })
    };
    // Padded in log10 σ, so the stress axis is padded by a factor either side.
    let (lo, hi) = value_range(all().map(|p| p.0.log10()));
    let (ylo, yhi) = value_range(all().map(|p| p.1));
    let root = SVGBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(plot_error)?;
    let mut chart = stress_chart(
        &root,
        "uniaxial stage against the measured points",
        (10f64.powf(lo), 10f64.powf(hi)),
        (ylo, yhi),
        "void ratio e",
    )?;
    let mut legend = Legend::default();
    for (run, colour, rescaled, simulated, data) in drawn {
        let fluid = &run.fluid;
        if let Some((points, factor)) = rescaled {
            chart
                .draw_series(LineSeries::new(points, colour.stroke_width(2)))
                .map_err(plot_error)?;
            legend.add(
                format!("{fluid}, rescaled {factor}"),
                Mark::Line(colour.stroke_width(2)),
            );
        }
        let faded = colour.mix(0.5);
        chart
            .draw_series(LineSeries::new(simulated, faded.stroke_width(1)))
            .map_err(plot_error)?;
        legend.add(
            format!("{fluid}, as simulated"),
            Mark::Line(faded.stroke_width(1)),
        );
        chart
            .draw_series(data.into_iter().map(|p| Circle::new(p, 5, colour.filled())))
            .map_err(plot_error)?;
        legend.add(format!("{fluid}, measured"), Mark::Dot(colour.filled()));
    }
    legend.finish(&root)?;
    Ok(path.to_path_buf())
}
