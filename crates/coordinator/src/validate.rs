//! Checks a submitted campaign before anything is stored; every failure is
//! a 422 naming the field and what was expected.

use crate::ApiError;
use crate::settings::{filter_settings, parameters, target};
use smectite_api::{
    CreateCampaign, ModelSpec, RESERVED_PLACEHOLDERS, Scale, TemplatePart, UnbalancedBrace,
    parse_template,
};
use std::collections::BTreeSet;

/// Bounds that keep one submission from exhausting the coordinator.
const MAX_SAMPLES_PER_ITERATION: usize = 10_000;
const MAX_ITERATIONS: usize = 1_000;
const MAX_LEASE_SECONDS: f64 = 7.0 * 86_400.0;

/// Validates `spec` (the filter re-checks its own domain at start).
pub(crate) fn campaign(spec: &CreateCampaign) -> Result<(), ApiError> {
    let bad = |m: String| Err(ApiError::invalid(m));
    if spec.name.trim().is_empty() {
        return bad("name: expected a non-empty string".into());
    }
    if spec.parameters.is_empty() {
        return bad("parameters: expected at least one free parameter".into());
    }
    let mut free = BTreeSet::new();
    for (i, p) in spec.parameters.iter().enumerate() {
        let field = format!("parameters[{i}] ({:?})", p.name);
        if p.name.trim().is_empty() {
            return bad(format!("parameters[{i}].name: expected a non-empty name"));
        }
        if !free.insert(p.name.as_str()) {
            return bad(format!(
                "{field}: the name appears twice; expected distinct names"
            ));
        }
        if !p.lo.is_finite() || !p.hi.is_finite() {
            return bad(format!("{field}: lo and hi must be finite numbers"));
        }
        if p.lo >= p.hi {
            return bad(format!(
                "{field}: lo = {} >= hi = {}; expected lo < hi",
                p.lo, p.hi
            ));
        }
        if p.scale == Scale::Log && p.lo <= 0.0 {
            return bad(format!(
                "{field}: a log scale needs lo > 0, got lo = {}",
                p.lo
            ));
        }
    }
    for (name, v) in &spec.fixed {
        if free.contains(name.as_str()) {
            return bad(format!(
                "fixed.{name}: also a free parameter; expected each name in one place"
            ));
        }
        if !v.is_finite() {
            return bad(format!("fixed.{name}: expected a finite number"));
        }
    }
    let known: BTreeSet<&str> = free
        .iter()
        .copied()
        .chain(spec.fixed.keys().map(String::as_str))
        .collect();
    model(&spec.model, &known)?;
    let t = &spec.target;
    if t.x.is_empty() {
        return bad("target.x: expected at least one point".into());
    }
    if t.x.len() != t.y.len() {
        return bad(format!(
            "target: x has {} points and y {}; expected equal lengths",
            t.x.len(),
            t.y.len()
        ));
    }
    target(spec)
        .validate()
        .map_err(|e| ApiError::invalid(format!("target: {e}")))?;
    if let Some(noise) = spec.filter.relative_noise
        && !(noise > 0.0 && noise.is_finite())
    {
        return bad(format!(
            "filter.relative_noise: {noise}; expected a positive finite relative standard deviation (e.g. 0.02)"
        ));
    }
    let s = filter_settings(spec);
    if !(1..=MAX_SAMPLES_PER_ITERATION).contains(&s.samples_per_iteration) {
        return bad(format!(
            "filter.samples_per_iteration: expected 1 to {MAX_SAMPLES_PER_ITERATION}"
        ));
    }
    if !(1..=MAX_ITERATIONS).contains(&s.max_iterations) {
        return bad(format!(
            "filter.max_iterations: expected 1 to {MAX_ITERATIONS}"
        ));
    }
    s.validate()
        .map_err(|e| ApiError::invalid(format!("filter: {e}")))?;
    for p in parameters(spec) {
        p.validate()
            .map_err(|e| ApiError::invalid(format!("parameters: {e}")))?;
    }
    if spec.max_attempts == 0 {
        return bad("max_attempts: expected at least 1".into());
    }
    if spec.max_lease_expiries == 0 {
        return bad("max_lease_expiries: expected at least 1".into());
    }
    if !(1.0..=MAX_LEASE_SECONDS).contains(&spec.lease_seconds) {
        return bad(format!(
            "lease_seconds: expected 1 to {MAX_LEASE_SECONDS} seconds"
        ));
    }
    Ok(())
}

/// Checks the model against the parameter names it will receive.
fn model(model: &ModelSpec, known: &BTreeSet<&str>) -> Result<(), ApiError> {
    match model {
        ModelSpec::Synthetic {} => {
            let names = smectite_calib::synthetic::NAMES;
            if let Some(u) = known.iter().find(|n| !names.contains(n)) {
                return Err(ApiError::invalid(format!(
                    "parameters: {u:?} is not a parameter of the synthetic model; expected one of {names:?}"
                )));
            }
            if let Some(m) = names.iter().find(|n| !known.contains(*n)) {
                return Err(ApiError::invalid(format!(
                    "parameters: the synthetic model needs {m:?}, as a free or a fixed parameter"
                )));
            }
        }
        ModelSpec::Command {
            program,
            args,
            timeout_s,
            x_column,
            y_column,
        } => {
            if program.trim().is_empty() {
                return Err(ApiError::invalid(
                    "model.program: expected a non-empty executable",
                ));
            }
            if *timeout_s == 0 {
                return Err(ApiError::invalid(
                    "model.timeout_s: expected at least 1 second",
                ));
            }
            if x_column.is_empty() || y_column.is_empty() {
                return Err(ApiError::invalid(
                    "model.x_column, model.y_column: expected column names",
                ));
            }
            if let Some(clash) = RESERVED_PLACEHOLDERS.iter().find(|r| known.contains(*r)) {
                return Err(ApiError::invalid(format!(
                    "parameters: {clash:?} clashes with a reserved placeholder {RESERVED_PLACEHOLDERS:?}; rename it"
                )));
            }
            for (i, arg) in args.iter().enumerate() {
                let parts = parse_template(arg).map_err(|UnbalancedBrace| {
                    ApiError::invalid(format!(
                        "model.args[{i}] ({arg:?}): unbalanced brace; write {{{{ or }}}} for a literal brace"
                    ))
                })?;
                if let Some(name) = parts.iter().find_map(|part| match part {
                    TemplatePart::Placeholder(n)
                        if !RESERVED_PLACEHOLDERS.contains(&n.as_str())
                            && !known.contains(n.as_str()) =>
                    {
                        Some(n)
                    }
                    _ => None,
                }) {
                    return Err(ApiError::invalid(format!(
                        "model.args[{i}]: unknown placeholder {{{name}}}; expected a parameter name or one of {RESERVED_PLACEHOLDERS:?}"
                    )));
                }
            }
        }
        ModelSpec::DemOedometer {
            preset,
            clusters,
            strain_rate_scale,
            observable,
            ..
        } => {
            // The mechanical names, or the chemical-loading grammar's.
            let mut p = smectite_dem::protocol::presets::lookup(preset)
                .map_err(|e| ApiError::invalid(format!("model.preset: {e}")))?;
            // Setting each name on the preset's parameters is the DEM's own check.
            for name in known {
                p.model
                    .set(name, 1.0)
                    .map_err(|e| ApiError::invalid(format!("parameters: {e}")))?;
            }
            if *clusters == 0 {
                return Err(ApiError::invalid("model.clusters: expected at least 1"));
            }
            if !(strain_rate_scale.is_finite() && *strain_rate_scale > 0.0) {
                return Err(ApiError::invalid(
                    "model.strain_rate_scale: expected a positive number",
                ));
            }
            let stages: Vec<&str> = p.protocol.stages.iter().map(|s| s.name.as_str()).collect();
            observable.validate(&stages).map_err(ApiError::invalid)?;
        }
    }
    Ok(())
}
