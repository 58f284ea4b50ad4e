//! Several observed curves fitted together as one target.
//!
//! The filter weighs one residual vector per parameter set. Several experiments (one
//! curve each, run as separate simulations) become one target indexed by point: the
//! joint target's abscissae are `1, 2, …, m` over the concatenated points, its scales are
//! each part's own ([`Target::scale`]), and a parameter set's joint curve holds, at each
//! index, the value whose residual is the part's residual ([`crate::relative_residuals`],
//! missing points included). The joint misfit is therefore the sum of the parts' misfits
//! and the joint log-likelihood the sum of theirs, under one noise model, so the evidence
//! stays defined. A single part is used as it is.

use crate::curve::{SimCurve, Target, scored_residuals};

/// The joint target of `parts` (at least one): the part itself when there is one, else
/// the points concatenated in order at abscissae `1..=m`, with each point's scale as
/// its part gives it.
pub fn joint_target(parts: &[Target]) -> Target {
    if let [one] = parts {
        return one.clone();
    }
    let y: Vec<f64> = parts.iter().flat_map(|p| p.y.iter().copied()).collect();
    let with_err = parts.iter().any(|p| p.y_err.is_some());
    Target {
        x: (1..=y.len()).map(|i| i as f64).collect(),
        y_err: with_err.then(|| {
            parts
                .iter()
                .flat_map(|p| (0..p.y.len()).map(|j| p.scale(j)))
                .collect()
        }),
        y,
    }
}

/// The curve of one parameter set against [`joint_target`]`(parts)`, from one simulated
/// curve per part (`None` = that run failed). `None` when any run failed, is unusable or
/// reaches none of its part's points: the parameter set failed.
pub fn joint_curve(parts: &[Target], sims: &[Option<SimCurve>]) -> Option<SimCurve> {
    if parts.len() != sims.len() {
        return None;
    }
    if let ([_], [sim]) = (parts, sims) {
        return sim.clone();
    }
    let mut y = Vec::with_capacity(parts.iter().map(|p| p.y.len()).sum());
    for (part, sim) in parts.iter().zip(sims) {
        let (r, covered) = scored_residuals(part, sim.as_ref()?)?;
        if covered == 0 {
            return None;
        }
        y.extend((0..r.len()).map(|j| part.y[j] + r[j] * part.scale(j)));
    }
    Some(SimCurve {
        x: (1..=y.len()).map(|i| i as f64).collect(),
        y,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{misfit, relative_residuals};

    fn water() -> Target {
        Target {
            x: vec![500.0, 1000.0, 2000.0],
            y: vec![0.96, 0.93, 0.85],
            y_err: None,
        }
    }

    fn nacl() -> Target {
        Target {
            x: vec![500.0, 1000.0, 2000.0],
            y: vec![0.72, 0.68, 0.60],
            y_err: None,
        }
    }

    fn sim(y: [f64; 3]) -> SimCurve {
        SimCurve {
            x: vec![400.0, 800.0, 1600.0, 2400.0],
            y: vec![y[0], y[1], y[2], y[2] - 0.02],
        }
    }

    #[test]
    fn the_joint_residuals_are_each_parts_own_in_order() {
        let parts = [water(), nacl()];
        let sims = [sim([0.97, 0.92, 0.86]), sim([0.70, 0.69, 0.63])];
        let runs = sims.clone().map(Some);
        let t = joint_target(&parts);
        t.validate().unwrap();
        assert_eq!(t.x, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let joint = relative_residuals(&t, &joint_curve(&parts, &runs).unwrap()).unwrap();
        let own: Vec<f64> = parts
            .iter()
            .zip(&sims)
            .flat_map(|(p, s)| relative_residuals(p, s).unwrap())
            .collect();
        // y + r·scale − y, divided by scale again: a few ulps of y/scale ≈ 1.
        for (a, b) in joint.iter().zip(&own) {
            assert!((a - b).abs() < 1e-14, "{joint:?} against {own:?}");
        }
        // So the joint misfit is the sum of the parts' misfits, and so is −2 ln L at one σ.
        let sum = misfit(&parts[0], &sims[0]).unwrap() + misfit(&parts[1], &sims[1]).unwrap();
        let m = misfit(&t, &joint_curve(&parts, &runs).unwrap()).unwrap();
        assert!((m - sum).abs() < 1e-14 * sum.max(1.0), "{m} against {sum}");
        // Relative residuals keep the relative scale |y|: the normalising term adds up.
        let logs = parts[0].log_scale_sum() + parts[1].log_scale_sum();
        assert!((t.log_scale_sum() - logs).abs() < 1e-12);
    }

    #[test]
    fn uncertainties_of_one_part_keep_the_others_relative_scale() {
        let with_err = Target {
            y_err: Some(vec![0.01, 0.02, 0.04]),
            ..nacl()
        };
        let t = joint_target(&[water(), with_err]);
        let scales: Vec<f64> = (0..6).map(|j| t.scale(j)).collect();
        assert_eq!(scales, [0.96, 0.93, 0.85, 0.01, 0.02, 0.04]);
    }

    #[test]
    fn a_parameter_set_fails_when_any_of_its_runs_fails_or_misses_its_part() {
        let parts = [water(), nacl()];
        let good = Some(sim([0.96, 0.93, 0.85]));
        assert!(joint_curve(&parts, &[good.clone(), None]).is_none());
        // Stopped at 300 kPa: below every NaCl point, it covers none of them.
        let short = SimCurve {
            x: vec![100.0, 300.0],
            y: vec![0.8, 0.75],
        };
        assert!(joint_curve(&parts, &[good.clone(), Some(short)]).is_none());
        assert!(joint_curve(&parts, std::slice::from_ref(&good)).is_none());
        // One part is passed through untouched.
        assert_eq!(joint_target(&parts[..1]), water());
        assert_eq!(joint_curve(&parts[..1], std::slice::from_ref(&good)), good);
    }
}
