//! A simulated oedometer curve against measured (σ_v, e) points: the void
//! ratio of the uniaxial stage at each measured stress, as simulated and
//! after the thesis's σ_ref/σ_res normalisation (§4.3).
//!
//! The normalisation multiplies every simulated stress by σ_ref/σ_res, where
//! σ_ref is the stress of the first (lowest-stress) measured point and σ_res
//! the uniaxial σ_zz at that point's void ratio e0, averaged over the records
//! within ±`anchor_window` of e0 ([`Curve::mean_sigma_zz_near_void_ratio`])
//! so that a small sample's fluctuations do not set it. Stresses scale
//! linearly with the contact stiffness k1 at fixed void ratio, so the factor
//! is also the k1 the curve implies: k1 × factor ([`Rescaling::implied_k1`]).

pub mod measured;

use crate::protocol::curve::{Curve, UNIAXIAL_STAGE};
pub use measured::{MeasuredData, MeasuredPoint};

/// The simulated void ratio at a measured stress and its error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// Void ratio of the uniaxial stage at the measured stress.
    pub e: f64,
    /// e − e_data.
    pub error: f64,
}

/// One measured point and the curve there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointComparison {
    /// The measured point.
    pub point: MeasuredPoint,
    /// At σ_zz = σ_v as simulated; `None` where the stage never reaches it.
    pub simulated: Option<Estimate>,
    /// At σ_zz × factor = σ_v; `None` where the rescaled stage never reaches
    /// it or there is no rescaling.
    pub rescaled: Option<Estimate>,
}

/// The normalisation through the first measured point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rescaling {
    /// σ_ref, the first point's stress [Pa].
    pub sigma_ref_pa: f64,
    /// e0, the first point's void ratio.
    pub e_ref: f64,
    /// σ_res, the mean uniaxial σ_zz within the anchor window of e0 [Pa].
    pub sigma_res_pa: f64,
    /// σ_ref/σ_res, the factor on every simulated stress.
    pub factor: f64,
}

impl Rescaling {
    /// The stiffness that puts the curve through the first point, for a
    /// curve simulated at `k1` (stresses are proportional to k1).
    pub fn implied_k1(&self, k1: f64) -> f64 {
        k1 * self.factor
    }
}

/// A curve against a set of measured points.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    /// One entry per measured point, in the order given.
    pub points: Vec<PointComparison>,
    /// `None` where no uniaxial record lies within the anchor window of e0
    /// or their mean σ_zz is not positive.
    pub rescaling: Option<Rescaling>,
}

/// Why a curve cannot be compared.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CompareError {
    /// No record belongs to the uniaxial stage.
    #[error("the curve has no `uniaxial` stage records; expected an oedometric run")]
    NoUniaxialStage,
    /// The list of measured points is empty.
    #[error("no measured points: expected at least one (σ_v, e)")]
    NoPoints,
    /// A measured point with a stress that is not positive or a void ratio that is not finite.
    #[error(
        "measured point {index}: σ_v = {sigma_v_kpa} kPa, e = {e}: expected a positive finite stress and a finite void ratio"
    )]
    BadPoint {
        /// Its position in the list.
        index: usize,
        /// Its stress [kPa].
        sigma_v_kpa: f64,
        /// Its void ratio.
        e: f64,
    },
    /// A negative or non-finite anchor window.
    #[error("anchor_window = {0}: expected a finite void-ratio half-width ≥ 0")]
    BadWindow(f64),
}

/// The uniaxial stage of `curve` at every point of `points`, as simulated
/// and rescaled through the lowest-stress point (see the module docs).
pub fn compare(
    curve: &Curve,
    points: &[MeasuredPoint],
    anchor_window: f64,
) -> Result<Comparison, CompareError> {
    if !(anchor_window.is_finite() && anchor_window >= 0.0) {
        return Err(CompareError::BadWindow(anchor_window));
    }
    if let Some((index, p)) = points.iter().enumerate().find(|(_, p)| !p.is_valid()) {
        return Err(CompareError::BadPoint {
            index,
            sigma_v_kpa: p.sigma_v_kpa,
            e: p.e,
        });
    }
    let first = points
        .iter()
        .min_by(|a, b| a.sigma_v_kpa.total_cmp(&b.sigma_v_kpa))
        .ok_or(CompareError::NoPoints)?;
    if curve.stage(UNIAXIAL_STAGE).next().is_none() {
        return Err(CompareError::NoUniaxialStage);
    }
    let rescaling = curve
        .mean_sigma_zz_near_void_ratio(UNIAXIAL_STAGE, first.e, anchor_window)
        .filter(|s| *s > 0.0)
        .map(|sigma_res_pa| {
            let sigma_ref_pa = first.sigma_v_kpa * 1e3;
            Rescaling {
                sigma_ref_pa,
                e_ref: first.e,
                sigma_res_pa,
                factor: sigma_ref_pa / sigma_res_pa,
            }
        });
    let points = points
        .iter()
        .map(|p| PointComparison {
            point: *p,
            simulated: estimate(curve, p, 1.0),
            rescaled: rescaling.and_then(|r| estimate(curve, p, r.factor)),
        })
        .collect();
    Ok(Comparison { points, rescaling })
}

/// The uniaxial void ratio at `point`'s stress with every simulated stress
/// multiplied by `factor`, and its error; `None` where the stage never
/// reaches that stress. A factor taken from another run is how the thesis
/// validates the saline sample with the water-calibrated stiffness (§4.4).
pub fn estimate(curve: &Curve, point: &MeasuredPoint, factor: f64) -> Option<Estimate> {
    curve
        .void_ratio_at_sigma_zz(UNIAXIAL_STAGE, point.sigma_v_kpa * 1e3 / factor)
        .map(|e| Estimate {
            e,
            error: e - point.e,
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::curve::CurveRecord;

    /// The exact line e = A − B log10(σ/kPa) the synthetic data lie on.
    const A: f64 = 2.0;
    const B: f64 = 0.2;
    /// The synthetic curve's stresses are the line's divided by this.
    const SOFT: f64 = 2.0;

    fn line_e(kpa: f64) -> f64 {
        A - B * kpa.log10()
    }

    fn record(stage: &str, step: u64, e: f64, sigma_zz_pa: f64) -> CurveRecord {
        CurveRecord {
            stage: stage.into(),
            step,
            e,
            sigma_zz_pa,
            sigma_mean_pa: sigma_zz_pa,
            ..CurveRecord::default()
        }
    }

    /// An isotropic stage (which must be ignored), then a uniaxial stage on
    /// the line with every stress divided by `SOFT`: records at the line's
    /// 125·2^k kPa, k = 0..6, so every stress looked up below is a record's
    /// own stress and the linear interpolation between records is exact
    /// there. Consecutive records are B·log10 2 = 0.060 apart in e, so a
    /// window of 0.02 holds one record.
    fn curve() -> Curve {
        let mut records = vec![record("isotropic", 0, line_e(500.0), 1e9)];
        for k in 0..7 {
            let kpa = 125.0 * 2f64.powi(k);
            records.push(record(
                UNIAXIAL_STAGE,
                k as u64 + 1,
                line_e(kpa),
                kpa * 1e3 / SOFT,
            ));
        }
        Curve { records }
    }

    fn point(sigma_v_kpa: f64, e: f64) -> MeasuredPoint {
        MeasuredPoint { sigma_v_kpa, e }
    }

    // Tolerance 1e-12 in e: the values are O(1) and pass through a handful of
    // floating-point operations (log10, one interpolation step).
    const TOL: f64 = 1e-12;

    #[test]
    fn the_rescaling_through_the_first_point_recovers_the_line() {
        let off = 0.05;
        let points = [
            point(1000.0, line_e(1000.0)),
            point(500.0, line_e(500.0)),
            point(2000.0, line_e(2000.0) - off),
        ];
        let c = compare(&curve(), &points, 0.02).unwrap();
        let r = c.rescaling.unwrap();
        // The anchor is the lowest-stress point whatever its position; the
        // only record in its window carries 500/SOFT kPa, so the factor is SOFT.
        assert_eq!(r.sigma_ref_pa, 500e3);
        assert_eq!(r.e_ref, line_e(500.0));
        assert_eq!(r.sigma_res_pa, 500e3 / SOFT);
        assert_eq!(r.factor, SOFT);
        assert_eq!(r.implied_k1(327.0), 327.0 * SOFT);
        let errors: Vec<f64> = c.points.iter().map(|p| p.rescaled.unwrap().error).collect();
        assert!(errors[0].abs() < TOL, "{errors:?}");
        assert!(errors[1].abs() < TOL, "{errors:?}");
        assert!((errors[2] - off).abs() < TOL, "{errors:?}");
        assert!((c.points[0].rescaled.unwrap().e - line_e(1000.0)).abs() < TOL);
    }

    #[test]
    fn as_simulated_the_curve_is_softer_by_the_stress_factor() {
        // At σ_v the soft curve is where the line is at SOFT·σ_v: the error
        // is −B log10 SOFT.
        let points = [point(500.0, line_e(500.0)), point(1000.0, line_e(1000.0))];
        let c = compare(&curve(), &points, 0.02).unwrap();
        for p in &c.points {
            let s = p.simulated.unwrap();
            assert!((s.error + B * SOFT.log10()).abs() < TOL, "{p:?}");
            assert!(
                (s.e - line_e(p.point.sigma_v_kpa * SOFT)).abs() < TOL,
                "{p:?}"
            );
        }
    }

    #[test]
    fn a_stress_the_stage_never_reaches_gives_none() {
        // The stage ends at 8000/SOFT kPa as simulated, at 8000 kPa rescaled:
        // 6000 kPa is reached only after the rescaling, 10^5 kPa never.
        let points = [
            point(500.0, line_e(500.0)),
            point(6000.0, 0.5),
            point(1e5, 0.1),
        ];
        let c = compare(&curve(), &points, 0.02).unwrap();
        assert!(c.points[0].simulated.is_some());
        assert_eq!(c.points[1].simulated, None);
        assert!(c.points[1].rescaled.is_some());
        assert_eq!(c.points[2].simulated, None);
        assert_eq!(c.points[2].rescaled, None);
    }

    #[test]
    fn the_anchor_stress_is_the_mean_over_the_window() {
        // A window of 0.07 holds the records at 250, 500 and 1000 kPa (line
        // stresses), 0.060 either side of e0.
        let c = compare(&curve(), &[point(500.0, line_e(500.0))], 0.07).unwrap();
        let r = c.rescaling.unwrap();
        let mean_pa = (250e3 + 500e3 + 1000e3) / 3.0 / SOFT;
        assert!((r.sigma_res_pa - mean_pa).abs() < 1e-9 * mean_pa);
        assert_eq!(r.factor, 500e3 / r.sigma_res_pa);
    }

    #[test]
    fn no_uniaxial_record_near_the_first_void_ratio_means_no_rescaling() {
        // e0 = 3 lies above the whole stage (its highest e is line_e(125) ≈ 1.58).
        let points = [point(100.0, 3.0), point(1000.0, line_e(1000.0))];
        let c = compare(&curve(), &points, 0.02).unwrap();
        assert_eq!(c.rescaling, None);
        assert!(c.points.iter().all(|p| p.rescaled.is_none()));
        assert!(c.points[1].simulated.is_some());
    }

    #[test]
    fn a_non_positive_anchor_stress_means_no_rescaling() {
        let mut curve = curve();
        for r in &mut curve.records {
            r.sigma_zz_pa = -r.sigma_zz_pa;
        }
        let c = compare(&curve, &[point(500.0, line_e(500.0))], 0.02).unwrap();
        assert_eq!(c.rescaling, None);
    }

    #[test]
    fn bad_input_is_refused_by_name() {
        let good = [point(500.0, 0.9)];
        let no_stage = Curve {
            records: vec![record("isotropic", 0, 1.0, 1e5)],
        };
        assert_eq!(
            compare(&no_stage, &good, 0.02),
            Err(CompareError::NoUniaxialStage)
        );
        assert_eq!(compare(&curve(), &[], 0.02), Err(CompareError::NoPoints));
        assert_eq!(
            compare(&curve(), &good, -0.1),
            Err(CompareError::BadWindow(-0.1))
        );
        let bad = compare(&curve(), &[point(500.0, 0.9), point(0.0, 0.9)], 0.02).unwrap_err();
        assert!(matches!(bad, CompareError::BadPoint { index: 1, .. }));
        assert!(bad.to_string().contains("positive finite stress"), "{bad}");
    }
}
