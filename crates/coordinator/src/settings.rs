//! From a submitted campaign to the filter's inputs.

use smectite_api::{CreateCampaign, Scale};
use smectite_calib::{FilterSettings, Parameter, Target};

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
