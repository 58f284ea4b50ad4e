//! A small budgeted Nelder–Mead minimiser on the unit cube (points are clamped into it),
//! for the re-fits of the absorbability check and the calibrator's starting mode.

/// The best point found and its value.
#[derive(Debug, Clone, PartialEq)]
pub struct Minimum {
    /// Best point, unit cube.
    pub x: Vec<f64>,
    /// Objective there.
    pub value: f64,
    /// Objective evaluations spent.
    pub evaluations: usize,
}

/// Minimises `f` from `start` with an initial simplex of edge `step`, spending at most
/// `budget` evaluations. Non-finite values count as +∞ (a failed run).
pub fn nelder_mead(
    mut f: impl FnMut(&[f64]) -> f64,
    start: &[f64],
    step: f64,
    budget: usize,
) -> Minimum {
    let d = start.len();
    let clamp = |x: Vec<f64>| x.into_iter().map(|v| v.clamp(0.0, 1.0)).collect::<Vec<_>>();
    let mut evals = 0;
    let mut eval = |x: &[f64], evals: &mut usize| {
        *evals += 1;
        let v = f(x);
        if v.is_finite() { v } else { f64::INFINITY }
    };
    let mut simplex: Vec<(Vec<f64>, f64)> = Vec::with_capacity(d + 1);
    let x0 = clamp(start.to_vec());
    let v0 = eval(&x0, &mut evals);
    simplex.push((x0.clone(), v0));
    for j in 0..d {
        let mut x = x0.clone();
        // Step inwards when the start sits near the upper face.
        x[j] += if x[j] + step <= 1.0 { step } else { -step };
        let x = clamp(x);
        let v = eval(&x, &mut evals);
        simplex.push((x, v));
    }
    let lerp = |a: &[f64], b: &[f64], t: f64| -> Vec<f64> {
        clamp(a.iter().zip(b).map(|(p, q)| p + t * (q - p)).collect())
    };
    while evals + 2 <= budget {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let worst = simplex[d].clone();
        let centroid: Vec<f64> = (0..d)
            .map(|j| simplex[..d].iter().map(|(x, _)| x[j]).sum::<f64>() / d as f64)
            .collect();
        let reflected = lerp(&centroid, &worst.0, -1.0);
        let vr = eval(&reflected, &mut evals);
        if vr < simplex[0].1 {
            let expanded = lerp(&centroid, &worst.0, -2.0);
            let ve = eval(&expanded, &mut evals);
            simplex[d] = if ve < vr {
                (expanded, ve)
            } else {
                (reflected, vr)
            };
        } else if vr < simplex[d - 1].1 {
            simplex[d] = (reflected, vr);
        } else {
            let contracted = lerp(&centroid, &worst.0, 0.5);
            let vc = eval(&contracted, &mut evals);
            if vc < worst.1 {
                simplex[d] = (contracted, vc);
            } else {
                // Shrink towards the best point; stop if the budget cannot pay for it.
                if evals + d > budget {
                    break;
                }
                let best = simplex[0].0.clone();
                for vertex in simplex.iter_mut().skip(1) {
                    let x = lerp(&best, &vertex.0, 0.5);
                    let v = eval(&x, &mut evals);
                    *vertex = (x, v);
                }
            }
        }
    }
    let (x, value) = simplex
        .into_iter()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .expect("the simplex has d + 1 ≥ 1 points");
    Minimum {
        x,
        value,
        evaluations: evals,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_an_interior_quadratic_minimum_within_its_budget() {
        let f = |x: &[f64]| (x[0] - 0.3).powi(2) + 10.0 * (x[1] - 0.7).powi(2);
        let m = nelder_mead(f, &[0.5, 0.5], 0.2, 200);
        assert!(m.evaluations <= 200);
        assert!(
            (m.x[0] - 0.3).abs() < 1e-3 && (m.x[1] - 0.7).abs() < 1e-3,
            "{m:?}"
        );
    }

    #[test]
    fn a_minimum_beyond_the_cube_ends_on_its_face() {
        let f = |x: &[f64]| (x[0] - 1.5).powi(2);
        let m = nelder_mead(f, &[0.5], 0.2, 60);
        assert!((m.x[0] - 1.0).abs() < 1e-9, "{m:?}");
    }
}
