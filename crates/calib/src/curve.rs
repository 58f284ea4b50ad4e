//! Observed and simulated curves, and the misfit of one against the other.
//!
//! Curves are compared at the observed abscissae, interpolating the simulated curve linearly
//! in ln x. An observed point outside the simulated range (a run that stopped short, or
//! started late) is *missing*; it is scored, never dropped: its residual is the larger of
//! (a) the residual of the nearest simulated value held flat and (b) the largest residual
//! among the covered points. A run that stops short therefore never scores better than its
//! worst covered point; a run that covers no point at all is scored by the filter against
//! the other runs (never better than the worst run that covers some).
//!
//! A residual is scaled by its point's own scale: `|y_obs|` (a relative residual) by
//! default, or the point's standard deviation `y_err` when the target gives one. The
//! likelihood is then `N(y_obs, σ·diag(scale²))`: σ is a relative variance without `y_err`,
//! a common factor on the `y_err²` with it (σ = 1 takes them as given).

use serde::{Deserialize, Serialize};

use crate::CalibError;

/// The observed curve, e.g. vertical stress (Pa) → void ratio.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Target {
    /// Abscissae: positive, strictly increasing.
    pub x: Vec<f64>,
    /// Observations: finite, non-zero (residuals are relative to them).
    pub y: Vec<f64>,
    /// Standard deviation of each observation (y's units, positive), when known: residuals
    /// are then divided by it instead of `|y|`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y_err: Option<Vec<f64>>,
}

/// A simulated curve at any abscissae (unsorted and non-positive x are tolerated).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimCurve {
    /// Abscissae, same units as the target's.
    pub x: Vec<f64>,
    /// Simulated values.
    pub y: Vec<f64>,
}

impl Target {
    /// Checks lengths, positivity and ordering.
    pub fn validate(&self) -> Result<(), CalibError> {
        let fail = |field: &str, problem: String| {
            Err(CalibError::Curve {
                field: field.into(),
                problem,
            })
        };
        if self.x.is_empty() {
            return fail(
                "target.x",
                "empty; expected at least one observed point".into(),
            );
        }
        if self.x.len() != self.y.len() {
            return fail(
                "target.y",
                format!("{} values for {} abscissae", self.y.len(), self.x.len()),
            );
        }
        if let Some(i) = self.x.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
            return fail(
                "target.x",
                format!(
                    "x[{i}] = {}; expected positive finite (log x interpolation)",
                    self.x[i]
                ),
            );
        }
        if let Some(i) = self.x.windows(2).position(|w| w[1] <= w[0]) {
            return fail(
                "target.x",
                format!(
                    "x[{}] = {} does not increase; expected strictly increasing",
                    i + 1,
                    self.x[i + 1]
                ),
            );
        }
        if let Some(i) = self.y.iter().position(|v| !(v.is_finite() && *v != 0.0)) {
            return fail(
                "target.y",
                format!(
                    "y[{i}] = {}; expected finite and non-zero (relative residuals)",
                    self.y[i]
                ),
            );
        }
        if let Some(err) = &self.y_err {
            if err.len() != self.x.len() {
                return fail(
                    "target.y_err",
                    format!("{} values for {} abscissae", err.len(), self.x.len()),
                );
            }
            if let Some(i) = err.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
                return fail(
                    "target.y_err",
                    format!(
                        "y_err[{i}] = {}; expected a positive finite standard deviation",
                        err[i]
                    ),
                );
            }
        }
        Ok(())
    }

    /// The scale of point `j`'s residual: its `y_err`, else `|y|`.
    pub fn scale(&self, j: usize) -> f64 {
        self.y_err.as_ref().map_or(self.y[j].abs(), |e| e[j])
    }

    /// `Σ ln scale_j`, the log-determinant term of the likelihood's normalising constant.
    pub fn log_scale_sum(&self) -> f64 {
        (0..self.y.len()).map(|j| self.scale(j).ln()).sum()
    }
}

/// The residuals `(y_sim − y_obs) / |y_obs|` at every observed point, with missing
/// points scored as the module documentation states. `None` when the curve has no usable
/// point (every x ≤ 0) or a non-finite value: such a curve is treated as a failed run.
pub fn relative_residuals(target: &Target, sim: &SimCurve) -> Option<Vec<f64>> {
    scored_residuals(target, sim).map(|(r, _)| r)
}

/// [`relative_residuals`] with the number of observed points inside the simulated range
/// (endpoints included).
pub fn scored_residuals(target: &Target, sim: &SimCurve) -> Option<(Vec<f64>, usize)> {
    let points = point_residuals(target, sim)?;
    let covered = points.iter().filter(|p| p.covered).count();
    Some((held_residuals(&points, worst_covered(&points)), covered))
}

/// One observed point's residual before the rule for missing points: interpolated when
/// covered, else at the nearest simulated value held flat.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PointResidual {
    pub residual: f64,
    pub covered: bool,
}

/// Every observed point's [`PointResidual`], or `None` as in [`relative_residuals`].
pub(crate) fn point_residuals(target: &Target, sim: &SimCurve) -> Option<Vec<PointResidual>> {
    if sim.x.len() != sim.y.len() || sim.x.iter().chain(&sim.y).any(|v| !v.is_finite()) {
        return None;
    }
    let mut pts: Vec<(f64, f64)> = sim
        .x
        .iter()
        .zip(&sim.y)
        .filter(|(x, _)| **x > 0.0)
        .map(|(x, y)| (x.ln(), *y))
        .collect();
    if pts.is_empty() {
        return None;
    }
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (first, last) = (pts[0], pts[pts.len() - 1]);
    let points = target
        .x
        .iter()
        .zip(&target.y)
        .enumerate()
        .map(|(j, (&x, &obs))| {
            let lx = x.ln();
            let (y, covered) = if lx < first.0 {
                (first.1, false)
            } else if lx > last.0 {
                (last.1, false)
            } else {
                (interpolate(&pts, lx), true)
            };
            PointResidual {
                residual: (y - obs) / target.scale(j),
                covered,
            }
        });
    Some(points.collect())
}

/// The largest |residual| among the covered points (0 when none is covered).
pub(crate) fn worst_covered(points: &[PointResidual]) -> f64 {
    points
        .iter()
        .filter(|p| p.covered)
        .map(|p| p.residual.abs())
        .fold(0.0, f64::max)
}

/// The residuals with each missing point's raised to at least `worst` in magnitude (its
/// sign kept): a missing point never scores better than `worst`.
pub(crate) fn held_residuals(points: &[PointResidual], worst: f64) -> Vec<f64> {
    points
        .iter()
        .map(|p| {
            if p.covered || p.residual.abs() >= worst {
                p.residual
            } else {
                worst.copysign(p.residual)
            }
        })
        .collect()
}

/// Sum of squared residuals (the misfit S of the likelihood), or `None` as in
/// [`relative_residuals`].
pub fn misfit(target: &Target, sim: &SimCurve) -> Option<f64> {
    relative_residuals(target, sim).map(|r| r.iter().map(|v| v * v).sum())
}

/// Linear interpolation in the first coordinate of points sorted by it; `t` lies in range.
fn interpolate(pts: &[(f64, f64)], t: f64) -> f64 {
    let k = pts.partition_point(|p| p.0 < t);
    if k == 0 {
        return pts[0].1;
    }
    let (a, b) = (pts[k - 1], pts[k.min(pts.len() - 1)]);
    // At a knot its own value, exactly (a + (b − a) need not round to b).
    if b.0 == a.0 || b.0 == t {
        b.1
    } else {
        a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn target() -> Target {
        Target {
            x: vec![1.0, 10.0, 100.0],
            y: vec![1.0, 2.0, 4.0],
            y_err: None,
        }
    }

    #[test]
    fn interpolates_linearly_in_log_x() {
        // y = ln x sampled at 1 and 1000 is exact under log-x interpolation: at 10 it gives ln 10.
        let t = Target {
            x: vec![10.0, 100.0],
            y: vec![10f64.ln(), 100f64.ln()],
            y_err: None,
        };
        let sim = SimCurve {
            x: vec![1000.0, 1.0],
            y: vec![1000f64.ln(), 0.0],
        };
        let r = relative_residuals(&t, &sim).unwrap();
        assert!(r.iter().all(|v| v.abs() < 1e-12), "{r:?}");
    }

    #[test]
    fn relative_residuals_by_hand() {
        let sim = SimCurve {
            x: vec![1.0, 10.0, 100.0],
            y: vec![1.1, 2.0, 3.0],
        };
        let r = relative_residuals(&target(), &sim).unwrap();
        assert!((r[0] - 0.1).abs() < 1e-12 && r[1].abs() < 1e-12 && (r[2] + 0.25).abs() < 1e-12);
        assert!((misfit(&target(), &sim).unwrap() - (0.01 + 0.0625)).abs() < 1e-12);
    }

    #[test]
    fn stopped_short_is_penalised_not_dropped() {
        // Stops at x = 10: the point at 100 is missing. Held flat it would be (2 - 4)/4 = -0.5,
        // worse than the covered worst 0.1, so it keeps -0.5.
        let sim = SimCurve {
            x: vec![1.0, 10.0],
            y: vec![1.1, 2.0],
        };
        let r = relative_residuals(&target(), &sim).unwrap();
        assert!((r[2] + 0.5).abs() < 1e-12);
        // If the held value happens to match, the missing point still gets the worst covered one.
        let sim = SimCurve {
            x: vec![1.0, 10.0],
            y: vec![1.1, 4.0],
        };
        let r = relative_residuals(&target(), &sim).unwrap();
        assert!((r[1] - 1.0).abs() < 1e-12 && (r[2] - 1.0).abs() < 1e-12);
        // A short curve never scores better than the same curve run to the end.
        let full = SimCurve {
            x: vec![1.0, 10.0, 100.0],
            y: vec![1.1, 2.0, 4.0],
        };
        let short = SimCurve {
            x: vec![1.0, 10.0],
            y: vec![1.1, 2.0],
        };
        assert!(misfit(&target(), &short).unwrap() > misfit(&target(), &full).unwrap());
    }

    #[test]
    fn unusable_curves_and_targets() {
        assert!(
            misfit(
                &target(),
                &SimCurve {
                    x: vec![0.0],
                    y: vec![1.0]
                }
            )
            .is_none()
        );
        assert!(
            misfit(
                &target(),
                &SimCurve {
                    x: vec![1.0],
                    y: vec![f64::NAN]
                }
            )
            .is_none()
        );
        let bad = Target {
            x: vec![1.0, 1.0],
            y: vec![1.0, 1.0],
            y_err: None,
        };
        assert!(bad.validate().unwrap_err().to_string().contains("target.x"));
        let bad = Target {
            x: vec![1.0],
            y: vec![0.0],
            y_err: None,
        };
        assert!(bad.validate().unwrap_err().to_string().contains("target.y"));
        target().validate().unwrap();
    }

    #[test]
    fn each_residual_is_divided_by_its_own_uncertainty() {
        let sim = SimCurve {
            x: vec![1.0, 10.0, 100.0],
            y: vec![1.1, 2.2, 3.0],
        };
        // y_err = |y| is the relative residual exactly.
        let same = Target {
            y_err: Some(vec![1.0, 2.0, 4.0]),
            ..target()
        };
        assert_eq!(
            relative_residuals(&same, &sim),
            relative_residuals(&target(), &sim)
        );
        // By hand: (1.1 − 1)/0.05 = 2, (2.2 − 2)/0.4 = 0.5, (3 − 4)/0.5 = −2.
        let t = Target {
            y_err: Some(vec![0.05, 0.4, 0.5]),
            ..target()
        };
        let r = relative_residuals(&t, &sim).unwrap();
        for (got, want) in r.iter().zip([2.0, 0.5, -2.0]) {
            assert!((got - want).abs() < 1e-12, "{r:?}");
        }
        assert!((misfit(&t, &sim).unwrap() - 8.25).abs() < 1e-12);
        assert!((t.log_scale_sum() - (0.05f64 * 0.4 * 0.5).ln()).abs() < 1e-12);
        // A missing point is compared in the same (scaled) units: held flat,
        // (2.2 − 4)/0.5 = −3.6, worse than the covered worst 2, so it stays.
        let short = SimCurve {
            x: vec![1.0, 10.0],
            y: vec![1.1, 2.2],
        };
        let r = relative_residuals(&t, &short).unwrap();
        assert!((r[2] + 3.6).abs() < 1e-12, "{r:?}");
        // Held flat at 4 it would be 0; it takes the covered worst, (4 − 2)/0.4 = 5.
        let short = SimCurve {
            x: vec![1.0, 10.0],
            y: vec![1.1, 4.0],
        };
        let r = relative_residuals(&t, &short).unwrap();
        assert!((r[2] - 5.0).abs() < 1e-12, "{r:?}");
    }

    #[test]
    fn a_bad_uncertainty_is_refused_naming_the_point() {
        for (err, says) in [
            (vec![0.1, 0.1], "2 values for 3"),
            (vec![0.1, 0.0, 0.1], "y_err[1] = 0"),
            (vec![0.1, 0.1, f64::NAN], "y_err[2] = NaN"),
        ] {
            let t = Target {
                y_err: Some(err),
                ..target()
            };
            let e = t.validate().unwrap_err().to_string();
            assert!(e.contains("target.y_err") && e.contains(says), "{e}");
        }
    }
}
