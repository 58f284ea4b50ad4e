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
//!
//! A run that reaches none of one part's points is scored as one target's run that stops
//! short: that part's points at the nearest simulated value held flat, never better than
//! the worst covered point of the whole joint run (the parts' residuals share one scale,
//! the noise model's). A parameter set whose runs cover no point of any part fails: its
//! joint curve could not carry that to the filter, which would otherwise score it no
//! better than the worst run that covers some.

use crate::curve::{SimCurve, Target, held_residuals, point_residuals, worst_covered};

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
/// curve per part (`None` = that run failed), with missing points scored as the module
/// documentation states. `None` when any run failed or is unusable, or when the runs cover
/// no point of any part: the parameter set failed.
pub fn joint_curve(parts: &[Target], sims: &[Option<SimCurve>]) -> Option<SimCurve> {
    if parts.len() != sims.len() {
        return None;
    }
    if let ([_], [sim]) = (parts, sims) {
        return sim.clone();
    }
    let points = parts
        .iter()
        .zip(sims)
        .map(|(part, sim)| point_residuals(part, sim.as_ref()?))
        .collect::<Option<Vec<_>>>()?;
    if points.iter().flatten().all(|p| !p.covered) {
        return None;
    }
    let run_worst = points.iter().map(|p| worst_covered(p)).fold(0.0, f64::max);
    let mut y = Vec::with_capacity(parts.iter().map(|p| p.y.len()).sum());
    for (part, points) in parts.iter().zip(&points) {
        let worst = if points.iter().any(|p| p.covered) {
            worst_covered(points)
        } else {
            run_worst
        };
        let r = held_residuals(points, worst);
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

    /// Stopped at 300 kPa with `e` = `last`: below every point, it covers none of them.
    fn short(last: f64) -> SimCurve {
        SimCurve {
            x: vec![100.0, 300.0],
            y: vec![0.8, last],
        }
    }

    #[test]
    fn a_parameter_set_fails_when_any_of_its_runs_fails_or_it_covers_no_point() {
        let parts = [water(), nacl()];
        let good = Some(sim([0.96, 0.93, 0.85]));
        assert!(joint_curve(&parts, &[good.clone(), None]).is_none());
        let unusable = SimCurve {
            x: vec![0.0],
            y: vec![0.7],
        };
        assert!(joint_curve(&parts, &[good.clone(), Some(unusable)]).is_none());
        assert!(joint_curve(&parts, &[Some(short(0.9)), Some(short(0.7))]).is_none());
        assert!(joint_curve(&parts, std::slice::from_ref(&good)).is_none());
        // One part is passed through untouched.
        assert_eq!(joint_target(&parts[..1]), water());
        assert_eq!(joint_curve(&parts[..1], std::slice::from_ref(&good)), good);
    }

    #[test]
    fn a_part_the_run_does_not_reach_is_held_at_its_nearest_value() {
        let parts = [water(), nacl()];
        let t = joint_target(&parts);
        let water_run = sim([0.97, 0.92, 0.86]);
        let own = relative_residuals(&parts[0], &water_run).unwrap();
        // Held at 0.75, NaCl's residuals (0.75 − y)/y are each worse than the water
        // run's worst (0.032 at 1000 kPa): they stay.
        let runs = [Some(water_run), Some(short(0.75))];
        let joint = joint_curve(&parts, &runs).expect("scored, not failed");
        let r = relative_residuals(&t, &joint).unwrap();
        let held = [0.03 / 0.72, 0.07 / 0.68, 0.15 / 0.60];
        for (got, want) in r.iter().zip(own.iter().chain(&held)) {
            assert!((got - want).abs() < 1e-14, "{r:?}");
        }
        // The run reaches the water's points, so the filter counts it as covering.
        assert!(crate::curve::scored_residuals(&t, &joint).unwrap().1 > 0);
    }

    #[test]
    fn an_unreached_part_never_scores_better_than_the_runs_worst_covered_point() {
        let parts = [water(), nacl()];
        let t = joint_target(&parts);
        let water_run = sim([0.97, 0.92, 0.86]);
        let own = relative_residuals(&parts[0], &water_run).unwrap();
        let worst = own.iter().map(|r| r.abs()).fold(0.0, f64::max);
        assert!(worst > 0.0);
        // Held at 0.68 the NaCl's 1000 kPa point would fit exactly; it takes the worst
        // covered water residual, as a missing point of one target takes its own.
        let runs = [Some(water_run.clone()), Some(short(0.68))];
        let r = relative_residuals(&t, &joint_curve(&parts, &runs).unwrap()).unwrap();
        assert!((r[4] - worst).abs() < 1e-14, "{r:?}");
        assert!((r[3] + 0.04 / 0.72).abs() < 1e-14 && (r[5] - 0.08 / 0.60).abs() < 1e-14);
        // So a run that misses a part never beats the same run reaching it exactly.
        let reached = [Some(water_run), Some(sim([0.72, 0.68, 0.60]))];
        let m_reached = misfit(&t, &joint_curve(&parts, &reached).unwrap()).unwrap();
        for last in [0.60, 0.64, 0.68, 0.72] {
            let runs = [reached[0].clone(), Some(short(last))];
            let m = misfit(&t, &joint_curve(&parts, &runs).unwrap()).unwrap();
            assert!(m > m_reached, "held at {last}: {m} against {m_reached}");
        }
    }
}
