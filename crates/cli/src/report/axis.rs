//! The axes of a campaign's curve figures, read from what its model observes:
//! a log vertical-stress axis in kPa by default, a linear one for the time,
//! step, strain or δ0 of a `dem_oedometer` or `spheres` observable, and the
//! ordinate's name.

use plotters::coord::combinators::{IntoLogRange, LogCoord};
use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use smectite_api::{ModelSpec, ObservableX, ObservableY};
use std::ops::Range;

/// The label of the default abscissa, σ_zz in kPa.
pub(crate) const STRESS_DESC: &str = "vertical stress σ_zz (kPa)";

/// How a campaign's curves (x, y as stored) are drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct CurveAxes {
    /// The abscissa's label.
    pub x_desc: &'static str,
    /// Factor from a stored x to the plotted one (Pa → kPa for stresses).
    pub x_factor: f64,
    /// Whether x is drawn on a log scale (then only positive x are drawn).
    pub x_log: bool,
    /// The abscissa's table column header.
    pub x_column: &'static str,
    /// The ordinate's label.
    pub y_desc: &'static str,
    /// The ordinate's symbol in tables.
    pub y_symbol: &'static str,
    /// Whether y is the void ratio e (else the curve's e_M and e_m series
    /// are not on its scale).
    pub y_is_void_ratio: bool,
}

impl CurveAxes {
    /// The axes of a campaign on `model`: its observable's for a
    /// `dem_oedometer` or `spheres` model, σ_zz (Pa) → e for the others.
    pub fn of(model: &ModelSpec) -> Self {
        let (x, y) = match model {
            ModelSpec::DemOedometer { observable, .. } | ModelSpec::Spheres { observable, .. } => {
                (observable.x, observable.y)
            }
            _ => (ObservableX::SigmaZzPa, ObservableY::E),
        };
        let (x_desc, x_column, x_factor, x_log) = match x {
            ObservableX::SigmaZzPa => (STRESS_DESC, "σ_v (kPa)", 1e-3, true),
            ObservableX::TimeS => (
                "simulated time since the first record (s)",
                "t (s)",
                1.0,
                false,
            ),
            ObservableX::Step => ("steps since the first record", "step", 1.0, false),
            ObservableX::Delta0 => ("penetration depth max δ0", "δ0", 1.0, false),
            ObservableX::AxialStrain => ("axial strain since the first record", "ε_zz", 1.0, false),
        };
        let (y_desc, y_symbol, y_is_void_ratio) = match y {
            ObservableY::E => ("void ratio e", "e", true),
            ObservableY::VolumetricStrain => ("volumetric strain (e0 − e)/(1 + e0)", "ε_v", false),
            ObservableY::SigmaZzPa => ("vertical stress σ_zz (Pa)", "σ_zz (Pa)", false),
        };
        Self {
            x_desc,
            x_factor,
            x_log,
            x_column,
            y_desc,
            y_symbol,
            y_is_void_ratio,
        }
    }

    /// The axes of several targets' joint curve: the point's number along the targets.
    pub fn joint() -> Self {
        Self {
            x_desc: "point of the joint target (the targets' points in order)",
            x_factor: 1.0,
            x_log: false,
            x_column: "point",
            ..Self::of(&ModelSpec::Analytic {
                effect: None,
                delay_ms: 0,
            })
        }
    }

    /// A stored x as a table shows it: a stress in whole kPa, any other
    /// value as given.
    pub fn x_text(&self, x: f64) -> String {
        if self.x_log {
            format!("{:.0}", x * self.x_factor)
        } else {
            format!("{}", x * self.x_factor)
        }
    }

    /// The plotted points of a stored curve (positive x only on a log axis).
    pub fn points(&self, x: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
        x.iter()
            .zip(y)
            .map(|(x, y)| (x * self.x_factor, *y))
            .filter(|(x, _)| !self.x_log || *x > 0.0)
            .collect()
    }

    /// The plotted x range spanning `points`, padded: by a factor 1.5 either
    /// side on a log axis, by 5 % of the span on a linear one.
    pub fn x_range(&self, points: &[(f64, f64)]) -> (f64, f64) {
        let (lo, hi) = points
            .iter()
            .map(|p| p.0)
            .filter(|x| x.is_finite())
            .fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(x), b.max(x)));
        match (lo <= hi, self.x_log) {
            (false, true) => (1.0, 10.0),
            (false, false) => (0.0, 1.0),
            (true, true) => (lo / 1.5, hi * 1.5),
            (true, false) => {
                // A single point still needs a span to draw on.
                let pad = match (hi - lo) * 0.05 {
                    0.0 => hi.abs().max(1.0) * 0.05,
                    pad => pad,
                };
                (lo - pad, hi + pad)
            }
        }
    }

    /// The x coordinate over `(lo, hi)` (plotted units).
    pub fn x_coord(&self, (lo, hi): (f64, f64)) -> XCoord {
        if self.x_log {
            XCoord::Log((lo..hi).log_scale().into())
        } else {
            XCoord::Linear((lo..hi).into())
        }
    }
}

/// An x coordinate that is logarithmic or linear, chosen at run time, so one
/// chart type serves every observable.
pub(crate) enum XCoord {
    /// A log axis (stresses).
    Log(LogCoord<f64>),
    /// A linear axis.
    Linear(RangedCoordf64),
}

impl Ranged for XCoord {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        match self {
            XCoord::Log(c) => c.map(value, limit),
            XCoord::Linear(c) => c.map(value, limit),
        }
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        match self {
            XCoord::Log(c) => {
                let r = c.range();
                log_key_points(
                    r.start,
                    r.end,
                    hint.max_num_points(),
                    hint.weight().allow_light_points(),
                )
            }
            XCoord::Linear(c) => c.key_points(hint),
        }
    }

    fn range(&self) -> Range<f64> {
        match self {
            XCoord::Log(c) => c.range(),
            XCoord::Linear(c) => c.range(),
        }
    }
}

/// Mantissas of the ticks of a log axis, coarsest first: decades, then
/// 1-2-5, then every digit.
const LOG_MANTISSAS: [&[f64]; 3] = [
    &[1.0],
    &[1.0, 2.0, 5.0],
    &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0],
];

/// The ticks m·10^k of a log axis over `lo..hi` (0 < lo < hi): the coarsest
/// mantissa set giving at least 3 ticks and at most `max` (the finest for
/// the light grid lines). A span too short for 3 such ticks (under a factor
/// of about 3) gets linear ticks: on it, log and linear nearly agree.
pub(crate) fn log_key_points(lo: f64, hi: f64, max: usize, light: bool) -> Vec<f64> {
    let ticks = |mantissas: &[f64]| -> Vec<f64> {
        let mut out = Vec::new();
        for k in lo.log10().floor() as i32..=hi.log10().ceil() as i32 {
            for m in mantissas {
                // Written as m·10^k (not m·10f64.powi) so 0.2 is exactly "0.2".
                let v: f64 = format!("{m}e{k}").parse().expect("a number");
                if (lo..=hi).contains(&v) {
                    out.push(v);
                }
            }
        }
        out
    };
    let sets = LOG_MANTISSAS.map(ticks);
    let fits = |t: &&Vec<f64>| t.len() <= max.max(1);
    let chosen = if light {
        sets.iter().rev().find(fits)
    } else {
        sets.iter().find(|t| t.len() >= 3 && fits(t))
    };
    match chosen {
        Some(t) => t.clone(),
        None if sets[0].len() > max => sets[0]
            .iter()
            .step_by(sets[0].len().div_ceil(max.max(1)))
            .copied()
            .collect(),
        None => RangedCoordf64::from(lo..hi).key_points(max),
    }
}

impl ValueFormatter<f64> for XCoord {
    fn format_ext(&self, value: &f64) -> String {
        match self {
            XCoord::Log(c) => c.format_ext(value),
            XCoord::Linear(c) => c.format_ext(value),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use smectite_api::Observable;

    fn dem(x: ObservableX, y: ObservableY) -> ModelSpec {
        ModelSpec::DemOedometer {
            preset: "DW_NC_Sa_Mo_1600".into(),
            clusters: 16,
            particles_per_cluster: 20,
            templates: 3,
            strain_rate_scale: 10.0,
            stiffness: Default::default(),
            observable: Observable {
                stages: vec!["chemical".into()],
                x,
                y,
            },
            timeout_s: 3600,
        }
    }

    #[test]
    fn the_stress_axis_is_log_kpa_and_the_others_are_linear_in_their_own_units() {
        let stress = CurveAxes::of(&ModelSpec::Synthetic {});
        assert_eq!(
            (stress.x_desc, stress.x_factor, stress.x_log),
            (STRESS_DESC, 1e-3, true)
        );
        assert_eq!(
            stress,
            CurveAxes::of(&dem(ObservableX::SigmaZzPa, ObservableY::E))
        );
        let time = CurveAxes::of(&dem(ObservableX::TimeS, ObservableY::VolumetricStrain));
        assert!(time.x_desc.contains("time") && time.x_desc.contains("(s)"));
        assert_eq!(
            (time.x_factor, time.x_log, time.y_is_void_ratio),
            (1.0, false, false)
        );
        assert!(time.y_desc.contains("volumetric strain"));
        for x in [ObservableX::Step, ObservableX::Delta0] {
            let axes = CurveAxes::of(&dem(x, ObservableY::E));
            assert!(!axes.x_log && axes.x_desc != STRESS_DESC, "{x:?}");
        }
    }

    #[test]
    fn a_log_axis_gets_at_least_three_ticks_on_round_numbers() {
        // The campaign default's 500–2000 kPa, padded by 1.5: 1-2-5 ticks.
        assert_eq!(
            log_key_points(333.3, 3000.0, 8, false),
            vec![500.0, 1000.0, 2000.0]
        );
        // Three decades: the decades alone.
        assert_eq!(
            log_key_points(1.0, 1000.0, 8, false),
            vec![1.0, 10.0, 100.0, 1000.0]
        );
        // Many decades: no more than asked for.
        let wide = log_key_points(1e-3, 1e9, 5, false);
        assert!(wide.len() >= 3 && wide.len() <= 5, "{wide:?}");
        // Under a factor of 3: linear ticks, still at least 3.
        let narrow = log_key_points(900.0, 1100.0, 8, false);
        assert!(narrow.len() >= 3, "{narrow:?}");
        assert!(narrow.iter().all(|v| (900.0..=1100.0).contains(v)));
        // The light grid takes every digit when it fits.
        assert_eq!(log_key_points(333.3, 3000.0, 20, true).len(), 9);
    }

    #[test]
    fn a_time_axis_keeps_its_first_record_and_spans_its_values() {
        let time = CurveAxes::of(&dem(ObservableX::TimeS, ObservableY::VolumetricStrain));
        let points = time.points(&[0.0, 1e-4, 2e-4], &[0.0, 0.05, 0.1]);
        assert_eq!(points, vec![(0.0, 0.0), (1e-4, 0.05), (2e-4, 0.1)]);
        // Padded by 5 % of the 2e-4 s span (1e-5 s), up to rounding.
        let (lo, hi) = time.x_range(&points);
        assert!(
            (lo + 1e-5).abs() < 1e-18 && (hi - 2.1e-4).abs() < 1e-18,
            "{lo} {hi}"
        );
        let stress = CurveAxes::of(&ModelSpec::Synthetic {});
        let points = stress.points(&[0.0, 1e5, 1e6], &[1.0, 0.9, 0.8]);
        assert_eq!(
            points,
            vec![(100.0, 0.9), (1000.0, 0.8)],
            "kPa, positive only"
        );
        assert_eq!(stress.x_range(&points), (100.0 / 1.5, 1500.0));
    }
}
