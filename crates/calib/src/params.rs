//! Free parameters: bounds, scale, and the maps between physical units, the scaled space
//! (log10 for log-scale parameters) and the unit cube in which the filter works.

use serde::{Deserialize, Serialize};

use crate::CalibError;
use crate::settings::MixtureSpace;

/// How a parameter is searched: uniformly in its own units or in log10 of them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Scale {
    /// Uniform prior and mixture fit in the physical units.
    Linear,
    /// Uniform prior and mixture fit in log10 of the physical units (needs `lo > 0`).
    Log,
}

/// One free parameter. The prior is uniform on `[lo, hi]` in the parameter's scaled space.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Parameter {
    /// The name the model knows the parameter by.
    pub name: String,
    /// Lower bound, physical units.
    pub lo: f64,
    /// Upper bound, physical units.
    pub hi: f64,
    /// Search scale.
    pub scale: Scale,
}

impl Parameter {
    /// A linear-scale parameter.
    pub fn linear(name: &str, lo: f64, hi: f64) -> Self {
        Self {
            name: name.to_owned(),
            lo,
            hi,
            scale: Scale::Linear,
        }
    }

    /// A log-scale parameter.
    pub fn log(name: &str, lo: f64, hi: f64) -> Self {
        Self {
            name: name.to_owned(),
            lo,
            hi,
            scale: Scale::Log,
        }
    }

    /// Checks the bounds: finite, `lo < hi`, and `lo > 0` on a log scale.
    pub fn validate(&self) -> Result<(), CalibError> {
        let fail = |problem: String| {
            Err(CalibError::Parameter {
                name: self.name.clone(),
                problem,
            })
        };
        if self.name.trim().is_empty() {
            return fail("name is empty; expected a non-empty name".into());
        }
        if !self.lo.is_finite() || !self.hi.is_finite() {
            return fail(format!("bounds [{}, {}] must be finite", self.lo, self.hi));
        }
        if self.lo >= self.hi {
            return fail(format!("lo = {} must be below hi = {}", self.lo, self.hi));
        }
        if self.scale == Scale::Log && self.lo <= 0.0 {
            return fail(format!("lo = {} must be positive on a log scale", self.lo));
        }
        Ok(())
    }

    /// Physical value to scaled space (identity, or log10).
    pub fn to_scaled(&self, value: f64) -> f64 {
        match self.scale {
            Scale::Linear => value,
            Scale::Log => value.log10(),
        }
    }

    /// Scaled space back to physical units.
    pub fn from_scaled(&self, scaled: f64) -> f64 {
        match self.scale {
            Scale::Linear => scaled,
            Scale::Log => 10f64.powf(scaled),
        }
    }

    /// The bounds in scaled space.
    pub fn scaled_bounds(&self) -> (f64, f64) {
        (self.to_scaled(self.lo), self.to_scaled(self.hi))
    }

    /// Physical value to the unit interval (0 at `lo`, 1 at `hi`, uniform prior there).
    pub fn to_unit(&self, value: f64) -> f64 {
        let (a, b) = self.scaled_bounds();
        (self.to_scaled(value) - a) / (b - a)
    }

    /// Unit interval back to physical units; clamped to the bounds so rounding never leaves them.
    pub fn from_unit(&self, unit: f64) -> f64 {
        let (a, b) = self.scaled_bounds();
        self.from_scaled(a + unit * (b - a)).clamp(self.lo, self.hi)
    }
}

/// Validates a parameter list: each parameter, at least one, and unique names.
pub fn validate_all(params: &[Parameter]) -> Result<(), CalibError> {
    if params.is_empty() {
        return Err(CalibError::Parameter {
            name: "(none)".into(),
            problem: "no free parameters given; expected at least one".into(),
        });
    }
    for (i, p) in params.iter().enumerate() {
        p.validate()?;
        if params[..i].iter().any(|q| q.name == p.name) {
            return Err(CalibError::Parameter {
                name: p.name.clone(),
                problem: "name appears twice; expected unique names".into(),
            });
        }
    }
    Ok(())
}

/// Maps a point of the unit cube to physical units, parameter by parameter.
pub fn unit_to_physical(params: &[Parameter], unit: &[f64]) -> Vec<f64> {
    params
        .iter()
        .zip(unit)
        .map(|(p, &u)| p.from_unit(u))
        .collect()
}

/// Maps a point of the unit cube to scaled space, parameter by parameter.
pub fn unit_to_scaled(params: &[Parameter], unit: &[f64]) -> Vec<f64> {
    params
        .iter()
        .zip(unit)
        .map(|(p, &u)| {
            let (a, b) = p.scaled_bounds();
            a + u * (b - a)
        })
        .collect()
}

/// How close to a face the logit space takes a unit coordinate (`logit(1e-12) ≈ −27.6`): a
/// point on a face has no finite logit.
const LOGIT_EDGE: f64 = 1e-12;

/// Unit-cube point to the mixture's fit space: the identity for [`MixtureSpace::Scaled`];
/// for [`MixtureSpace::Physical`], log-scale parameters become `(x − lo)/(hi − lo)`; for
/// [`MixtureSpace::Logit`], `ln(u / (1 − u))` (u kept [`LOGIT_EDGE`] inside the faces).
pub fn to_fit_space(params: &[Parameter], space: MixtureSpace, unit: &[f64]) -> Vec<f64> {
    params
        .iter()
        .zip(unit)
        .map(|(p, &u)| match (space, p.scale) {
            (MixtureSpace::Physical, Scale::Log) => (p.from_unit(u) - p.lo) / (p.hi - p.lo),
            (MixtureSpace::Logit, _) => {
                let u = u.clamp(LOGIT_EDGE, 1.0 - LOGIT_EDGE);
                (u / (1.0 - u)).ln()
            }
            _ => u,
        })
        .collect()
}

/// The inverse of [`to_fit_space`].
pub fn from_fit_space(params: &[Parameter], space: MixtureSpace, fit: &[f64]) -> Vec<f64> {
    params
        .iter()
        .zip(fit)
        .map(|(p, &v)| match (space, p.scale) {
            (MixtureSpace::Physical, Scale::Log) => {
                p.to_unit(p.lo + v * (p.hi - p.lo)).clamp(0.0, 1.0)
            }
            (MixtureSpace::Logit, _) => 1.0 / (1.0 + (-v).exp()),
            _ => v,
        })
        .collect()
}

/// `ln |∂v/∂u|` of [`to_fit_space`] at `unit`: a density on the fit space times its
/// exponential is a density on the unit cube. For a log parameter `x = 10^(a + u (b − a))`,
/// `∂v/∂u = x ln 10 (b − a) / (hi − lo)`; for the logit, `∂v/∂u = 1 / (u (1 − u))`.
pub fn fit_space_log_jacobian(params: &[Parameter], space: MixtureSpace, unit: &[f64]) -> f64 {
    match space {
        MixtureSpace::Scaled => 0.0,
        MixtureSpace::Logit => unit
            .iter()
            .map(|&u| {
                let u = u.clamp(LOGIT_EDGE, 1.0 - LOGIT_EDGE);
                -(u * (1.0 - u)).ln()
            })
            .sum(),
        MixtureSpace::Physical => params
            .iter()
            .zip(unit)
            .filter(|(p, _)| p.scale == Scale::Log)
            .map(|(p, &u)| {
                let (a, b) = p.scaled_bounds();
                (p.from_unit(u) * std::f64::consts::LN_10 * (b - a) / (p.hi - p.lo)).ln()
            })
            .sum(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_scale_maps_decades_evenly() {
        // 1e-3..1 spans three decades, so 1e-2 sits at one third and 1e-1 at two thirds.
        let p = Parameter::log("rk_c", 1e-3, 1.0);
        assert!((p.to_unit(1e-2) - 1.0 / 3.0).abs() < 1e-12);
        assert!((p.from_unit(2.0 / 3.0) - 0.1).abs() < 1e-12);
        assert_eq!(p.from_unit(1.0), 1.0);
    }

    #[test]
    fn round_trip_and_clamping() {
        let p = Parameter::linear("k1", 100.0, 5000.0);
        for v in [100.0, 1234.5, 5000.0] {
            assert!((p.from_unit(p.to_unit(v)) - v).abs() < 1e-9);
        }
        assert_eq!(p.from_unit(1.0 + 1e-15), 5000.0);
        assert_eq!(p.from_unit(-1e-15), 100.0);
    }

    #[test]
    fn physical_fit_space_round_trips_and_its_jacobian_integrates_to_one() {
        let ps = [
            Parameter::linear("k1", 100.0, 5000.0),
            Parameter::log("rk_c", 1e-3, 1.0),
        ];
        let u = [0.3, 0.6];
        let v = to_fit_space(&ps, MixtureSpace::Physical, &u);
        assert_eq!(v[0], 0.3);
        assert!((v[1] - (10f64.powf(-1.2) - 1e-3) / (1.0 - 1e-3)).abs() < 1e-12);
        let back = from_fit_space(&ps, MixtureSpace::Physical, &v);
        assert!((back[1] - 0.6).abs() < 1e-12);
        // ∫₀¹ |∂v/∂u| du = v(1) − v(0) = 1: midpoint rule on 10⁴ cells, error ≪ 1e-6.
        let n = 10_000;
        let integral: f64 = (0..n)
            .map(|i| {
                fit_space_log_jacobian(
                    &ps,
                    MixtureSpace::Physical,
                    &[0.5, (i as f64 + 0.5) / n as f64],
                )
                .exp()
            })
            .sum::<f64>()
            / n as f64;
        assert!((integral - 1.0).abs() < 1e-6, "{integral}");
        assert_eq!(fit_space_log_jacobian(&ps, MixtureSpace::Scaled, &u), 0.0);
    }

    #[test]
    fn logit_fit_space_round_trips_and_its_jacobian_integrates_to_one() {
        let ps = [
            Parameter::linear("a", 0.0, 1.0),
            Parameter::log("b", 1e-3, 1.0),
        ];
        let u = [0.2, 0.9];
        let v = to_fit_space(&ps, MixtureSpace::Logit, &u);
        assert!((v[0] - 0.25f64.ln()).abs() < 1e-15 && (v[1] - 9f64.ln()).abs() < 1e-14);
        let back = from_fit_space(&ps, MixtureSpace::Logit, &v);
        assert!((back[0] - 0.2).abs() < 1e-15 && (back[1] - 0.9).abs() < 1e-15);
        // The standard logistic density on the logit line is u(1 − u); times the Jacobian
        // 1/(u(1 − u)) it is the uniform density 1 on the cube, at every u.
        for u in [1e-6, 0.3, 0.999] {
            let l = fit_space_log_jacobian(&ps[..1], MixtureSpace::Logit, &[u]);
            assert!(((u * (1.0 - u)).ln() + l).abs() < 1e-12);
        }
        assert!(MixtureSpace::Logit.contains(&[-40.0, 40.0]));
        assert!(!MixtureSpace::Scaled.contains(&[-0.1, 0.5]));
    }

    #[test]
    fn validation_names_the_problem() {
        let err = Parameter::log("rk_c", 0.0, 1.0).validate().unwrap_err();
        assert!(err.to_string().contains("rk_c") && err.to_string().contains("positive"));
        assert!(Parameter::linear("mu", 1.0, 1.0).validate().is_err());
        let dup = [
            Parameter::linear("mu", 0.0, 1.0),
            Parameter::linear("mu", 0.0, 2.0),
        ];
        assert!(
            validate_all(&dup)
                .unwrap_err()
                .to_string()
                .contains("twice")
        );
        assert!(validate_all(&[]).is_err());
    }
}
