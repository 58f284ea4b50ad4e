//! From a submitted campaign to the filter's inputs.

use smectite_api::{CreateCampaign, FilterSpec, Scale};
use smectite_calib::{FilterSettings, Parameter, SigmaRule, Target};

/// The filter settings a campaign runs with: the filter's defaults, the
/// submitted overrides, and the campaign seed.
pub(crate) fn filter_settings(spec: &CreateCampaign) -> FilterSettings {
    let mut s = FilterSettings {
        seed: spec.seed,
        ..FilterSettings::default()
    };
    let f = &spec.filter;
    apply_overrides(f, &mut s);
    if let Some(noise) = f.relative_noise {
        // The filter's σ is a relative variance; with y_err the noise is in
        // the residuals' scales already (`TargetSpec::residual_scales`).
        let with_err = spec.target_list().iter().any(|t| t.y_err.is_some());
        let sigma = if with_err { 1.0 } else { noise * noise };
        s.sigma_rule = SigmaRule::Fixed { sigma };
    }
    s
}

/// The `[filter]` overrides a campaign and a discovery share, onto `s`
/// (the noise, which each reads in its own way, is left to the caller).
pub(crate) fn apply_overrides(f: &FilterSpec, s: &mut FilterSettings) {
    if let Some(v) = f.samples_per_iteration {
        s.samples_per_iteration = v;
    }
    if let Some(v) = f.max_iterations {
        s.max_iterations = v;
    }
    if let Some(v) = f.ess_target {
        s.ess_target = v;
    }
    if let Some(v) = f.tolerance {
        s.tolerance = v;
    }
    if let Some(v) = f.emulator_weight {
        s.emulator_weight = v;
    }
    if let Some(v) = f.emulator_kernels {
        s.emulator_kernels = v;
    }
    if let Some(v) = f.replicate_fraction {
        s.replicate_fraction = v;
    }
}

/// The free parameters in the filter's terms, in submission order.
pub(crate) fn parameters(spec: &CreateCampaign) -> Vec<Parameter> {
    spec.parameters
        .iter()
        .map(|p| Parameter {
            name: p.name.clone(),
            lo: p.lo,
            hi: p.hi,
            scale: match p.scale {
                Scale::Linear => smectite_calib::Scale::Linear,
                Scale::Log => smectite_calib::Scale::Log,
            },
        })
        .collect()
}

/// Each observed curve in the filter's terms, the uncertainties as
/// submitted (for checking them), in target order.
pub(crate) fn observed(spec: &CreateCampaign) -> Vec<Target> {
    spec.target_list()
        .iter()
        .map(|t| Target {
            x: t.x.clone(),
            y: t.y.clone(),
            y_err: t.y_err.clone(),
        })
        .collect()
}

/// Each observed curve the filter weighs against: the submitted
/// uncertainties combined with `filter.relative_noise`.
pub(crate) fn parts(spec: &CreateCampaign) -> Vec<Target> {
    spec.target_list()
        .iter()
        .zip(observed(spec))
        .map(|(t, o)| Target {
            y_err: t.curve().residual_scales(spec.filter.relative_noise),
            ..o
        })
        .collect()
}

/// The one target the filter sees: the single curve, or every target's
/// points concatenated ([`smectite_calib::joint_target`]).
pub(crate) fn target(spec: &CreateCampaign) -> Target {
    smectite_calib::joint_target(&parts(spec))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(filter: serde_json::Value) -> CreateCampaign {
        serde_json::from_value(serde_json::json!({
            "name": "n",
            "model": {"kind": "synthetic"},
            "parameters": [{"name": "mu", "lo": 0.0, "hi": 1.0}],
            "target": {"x": [1.0], "y": [1.0]},
            "seed": 7,
            "filter": filter,
        }))
        .unwrap()
    }

    #[test]
    fn a_known_noise_fixes_the_likelihood_scale_to_its_square() {
        let s = filter_settings(&spec(serde_json::json!({"relative_noise": 0.02})));
        let SigmaRule::Fixed { sigma } = s.sigma_rule else {
            panic!("expected a fixed σ, got {:?}", s.sigma_rule)
        };
        // 0.02² in floating point.
        assert!((sigma - 4e-4).abs() < 1e-18, "{sigma}");
        let inferred = filter_settings(&spec(serde_json::json!({})));
        assert_eq!(inferred.sigma_rule, FilterSettings::default().sigma_rule);
    }

    #[test]
    fn the_emulator_and_replicate_switches_reach_the_filter_and_default_when_absent() {
        let s = filter_settings(&spec(
            serde_json::json!({"emulator_weight": 0.0, "replicate_fraction": 0.0}),
        ));
        assert_eq!((s.emulator_weight, s.replicate_fraction), (0.0, 0.0));
        // A campaign stored before the keys existed has neither: the filter's defaults.
        let d = FilterSettings::default();
        let s = filter_settings(&spec(serde_json::json!({})));
        assert_eq!(
            (s.emulator_weight, s.replicate_fraction),
            (d.emulator_weight, d.replicate_fraction)
        );
    }

    #[test]
    fn uncertainties_add_the_known_noise_in_quadrature_at_unit_scale() {
        let mut c = spec(serde_json::json!({"relative_noise": 0.04}));
        let t = c.target.as_mut().unwrap();
        t.y = vec![0.75];
        t.y_err = Some(vec![0.04]);
        // sqrt(0.04² + (0.04 × 0.75)²) = 0.04 × 1.25 = 0.05.
        let scale = target(&c).y_err.unwrap()[0];
        assert!((scale - 0.05).abs() < 1e-15, "{scale}");
        assert_eq!(
            filter_settings(&c).sigma_rule,
            SigmaRule::Fixed { sigma: 1.0 }
        );
        // Without the noise, the uncertainties as given and σ inferred.
        c.filter.relative_noise = None;
        assert_eq!(target(&c).y_err, Some(vec![0.04]));
        assert_eq!(
            filter_settings(&c).sigma_rule,
            FilterSettings::default().sigma_rule
        );
    }
}
