//! A `spheres` model: the data file reads as atom style sphere, the law's
//! values lie in their physical domains and every parameter is one of its
//! calibration names, and the protocol can run (no stage asks for a stress
//! its step limit cannot reach from the sample at rest).

use super::length;
use crate::ApiError;
use smectite_api::limits::{
    MAX_KEY_LEN, MAX_SAMPLE_EVERY, MAX_SPHERE_DATA_LEN, MAX_STAGE_STEPS, is_blank,
};
use smectite_api::{SphereLaw, SphereProtocol, same_shape};
use smectite_dem::io::lammps_data::parse_data_file;
use smectite_dem::protocol::spec::Protocol;
use smectite_dem::sample::parameters::domain;
use smectite_dem::spheres::SphereModel;
use smectite_dem::spheres::reach::check_reachable;
use std::collections::BTreeSet;

/// Checks the model's parts against the parameter names `known` it will
/// receive; returns the engine's protocol for the observable's checks.
pub(super) fn check(
    data: &str,
    law: &SphereLaw,
    protocol: &SphereProtocol,
    known: &BTreeSet<&str>,
) -> Result<Protocol, ApiError> {
    length("model.data", data, 1, MAX_SPHERE_DATA_LEN)?;
    // The message names `model.data`, the line and what was expected.
    let sample =
        parse_data_file(data, "model.data").map_err(|e| ApiError::invalid(e.to_string()))?;
    law_values(law)?;
    let engine = |e: String| ApiError::invalid(format!("model.law: {e}"));
    let mut model: SphereModel = same_shape(law).map_err(engine)?;
    model.contact_law().map_err(|e| engine(e.to_string()))?;
    // Setting each name is the engine's own check of the law's names.
    for name in known {
        model
            .set(name, 1.0)
            .map_err(|e| ApiError::invalid(format!("parameters: {e}")))?;
    }
    stages(protocol)?;
    let p: Protocol =
        same_shape(protocol).map_err(|e| ApiError::invalid(format!("model.protocol: {e}")))?;
    p.validate()
        .map_err(|e| ApiError::invalid(format!("model.protocol: {e}")))?;
    // A threshold the sample cannot reach within its step limit, refused
    // now rather than as a failed job (`smectite_dem::spheres::reach`).
    check_reachable(&sample, &p).map_err(|e| ApiError::invalid(format!("model.protocol: {e}")))?;
    Ok(p)
}

/// Each value of the law inside the physical domain of its calibration name.
fn law_values(law: &SphereLaw) -> Result<(), ApiError> {
    let mut values = vec![
        ("kn", "kn", law.kn),
        ("kt", "kt", law.kt),
        ("gamma_n", "gamma_n", law.gamma_n),
        ("mu", "mu", law.mu),
        ("dt", "dt", law.dt),
    ];
    if let Some(r) = law.effects.rolling_cdt {
        values.push(("effects.rolling_cdt.mu_r", "mu_r", r.mu_r));
    }
    if let Some(c) = law.effects.cohesion_sjkr {
        values.push((
            "effects.cohesion_sjkr.energy_density",
            "cohesion_energy_density",
            c.energy_density,
        ));
    }
    for (field, name, v) in values {
        if let Some(d) = domain(name)
            && !d.contains(v)
        {
            return Err(ApiError::invalid(format!(
                "model.law.{field}: {v} is outside the physical domain of {name}; expected {d}"
            )));
        }
    }
    if let Some(skin) = law.skin
        && !(skin > 0.0 && skin.is_finite())
    {
        return Err(ApiError::invalid(format!(
            "model.law.skin: {skin}; expected a positive length [m]"
        )));
    }
    Ok(())
}

/// Stage names and the step counts within the bounds the schema states.
fn stages(protocol: &SphereProtocol) -> Result<(), ApiError> {
    if !(1..=MAX_SAMPLE_EVERY).contains(&protocol.sample_every) {
        return Err(ApiError::invalid(format!(
            "model.protocol.sample_every: {}; expected 1 to {MAX_SAMPLE_EVERY} steps",
            protocol.sample_every
        )));
    }
    if protocol.stages.is_empty() {
        return Err(ApiError::invalid(
            "model.protocol.stages: expected at least one stage",
        ));
    }
    for (i, stage) in protocol.stages.iter().enumerate() {
        let at = format!("model.protocol.stages[{i}]");
        length(&format!("{at}.name"), &stage.name, 1, MAX_KEY_LEN)?;
        if is_blank(&stage.name) {
            return Err(ApiError::invalid(format!(
                "{at}.name: expected a non-blank name"
            )));
        }
        if !(1..=MAX_STAGE_STEPS).contains(&stage.max_steps) {
            return Err(ApiError::invalid(format!(
                "{at}.max_steps: {}; expected 1 to {MAX_STAGE_STEPS}",
                stage.max_steps
            )));
        }
        if stage.until.is_empty() {
            return Err(ApiError::invalid(format!(
                "{at}.until: expected at least one stop condition"
            )));
        }
    }
    Ok(())
}
