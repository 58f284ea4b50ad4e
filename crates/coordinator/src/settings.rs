//! From a submitted campaign to the filter's inputs.

use smectite_api::{CreateCampaign, Scale};
use smectite_calib::{FilterSettings, Parameter, SigmaRule, Target};

/// The filter settings a campaign runs with: the filter's defaults, the
/// submitted overrides, and the campaign seed.
pub(crate) fn filter_settings(spec: &CreateCampaign) -> FilterSettings {
    let mut s = FilterSettings {
        seed: spec.seed,
        ..FilterSettings::default()
    };
    let f = &spec.filter;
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
    if let Some(noise) = f.relative_noise {
        // The filter's σ is a relative variance.
        s.sigma_rule = SigmaRule::Fixed {
            sigma: noise * noise,
        };
    }
    s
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

/// The observed curve in the filter's terms.
pub(crate) fn target(spec: &CreateCampaign) -> Target {
    Target {
        x: spec.target.x.clone(),
        y: spec.target.y.clone(),
    }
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
}
