//! Checks what a request asks the coordinator to store before anything is:
//! every failure is a 422 naming the field and what was expected. The
//! counts of collections are bounded while the body is parsed
//! (`smectite_api::limits`); lengths and ranges are checked here.

mod spheres;
pub(crate) mod targets;

use crate::ApiError;
use crate::settings::{filter_settings, parameters};
use smectite_api::limits::{
    MAX_DEM_PARTICLES, MAX_ERROR_LEN, MAX_ITERATIONS, MAX_KEY_LEN, MAX_NAME_LEN, MAX_TEXT_LEN,
    MAX_TIMEOUT_S, check_len, is_blank,
};
use smectite_api::{
    CreateCampaign, CreateDiscovery, Curve, Diagnostics, MAX_DISCOVERY_RUNS, ModelSpec, Observable,
    ObservableX, RESERVED_PLACEHOLDERS, RegisterWorker, Scale, SimulatorNoiseSpec,
    StiffnessScaling, TemplatePart, UnbalancedBrace, parse_template, scoped,
};
use smectite_calib::EMULATOR_PARTICLES;
use smectite_dem::protocol::spec::{AxisDrive, Protocol};
use smectite_dem::sample::parameters::{ModelParameters, domain};
use std::collections::BTreeSet;

/// Bounds that keep one submission from exhausting the coordinator.
const MAX_SAMPLES_PER_ITERATION: usize = 10_000;
const MAX_LEASE_SECONDS: f64 = MAX_TIMEOUT_S as f64;
/// The relative noise a campaign may state: its square must stay a normal float.
const RELATIVE_NOISE: std::ops::RangeInclusive<f64> = 1e-6..=10.0;
/// The most templates a DEM sample may generate.
const MAX_TEMPLATES: usize = 1_000;
/// The largest strain-rate factor (the thesis rate is 1).
const MAX_STRAIN_RATE_SCALE: f64 = 1_000.0;
/// The most jobs a worker may say it runs at once.
const MAX_SLOTS: u32 = 1_000;

/// A 422 for a string outside `min..=max` characters.
fn length(field: &str, value: &str, min: usize, max: usize) -> Result<(), ApiError> {
    check_len(field, value, min, max).map_err(ApiError::invalid)
}

/// Validates `spec` (the filter re-checks its own domain at start).
/// A discovery: its base model, parameters and target(s) as a campaign's, and its
/// presets' lengths (the rest is [`crate::discovery::plan::Plan::new`]'s).
pub(crate) fn discovery(req: &CreateDiscovery) -> Result<(), ApiError> {
    let d = &req.discover;
    if let Some(p) = &d.micro_porosity_preset {
        length("discover.micro_porosity_preset", p, 1, MAX_KEY_LEN)?;
    }
    for (target, p) in d.micro_porosity_presets.iter().flatten() {
        length(
            &format!("discover.micro_porosity_presets.{target}"),
            p,
            1,
            MAX_KEY_LEN,
        )?;
    }
    // The schema's upper bounds (the lower ones are the plan's, with its reasons).
    for (field, value, most) in [
        ("discover.scatter_runs", d.scatter_runs, 1000),
        ("discover.replicates", d.replicates, 10_000),
        ("discover.max_runs", d.max_runs, MAX_DISCOVERY_RUNS),
        ("discover.absorb_evaluations", d.absorb_evaluations, 10_000),
        ("discover.absorb_seeds", d.absorb_seeds, 100),
    ] {
        if let Some(v) = value.filter(|v| *v > most) {
            return Err(ApiError::invalid(format!(
                "{field}: {v}; expected at most {most}"
            )));
        }
    }
    let noise = [
        ("discover.observation", d.observation),
        (
            "discover.simulator",
            match d.simulator {
                Some(SimulatorNoiseSpec::Given(v)) => Some(v),
                _ => None,
            },
        ),
    ];
    for (field, value) in noise {
        if let Some(v) = value.filter(|v| !(0.0..=10.0).contains(v)) {
            return Err(ApiError::invalid(format!(
                "{field}: {v}; expected a relative std from 0 to 10"
            )));
        }
    }
    campaign(&req.campaign())
}

pub(crate) fn campaign(spec: &CreateCampaign) -> Result<(), ApiError> {
    let bad = |m: String| Err(ApiError::invalid(m));
    length("name", &spec.name, 1, MAX_NAME_LEN)?;
    if is_blank(&spec.name) {
        return bad("name: expected a non-blank string".into());
    }
    if spec.parameters.is_empty() {
        return bad("parameters: expected at least one free parameter".into());
    }
    let mut free = BTreeSet::new();
    for (i, p) in spec.parameters.iter().enumerate() {
        let field = format!("parameters[{i}] ({:?})", p.name);
        length(&format!("parameters[{i}].name"), &p.name, 1, MAX_KEY_LEN)?;
        if is_blank(&p.name) {
            return bad(format!("parameters[{i}].name: expected a non-blank name"));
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
        length(&format!("fixed.{name}: the name"), name, 1, MAX_KEY_LEN)?;
        if free.contains(name.as_str()) {
            return bad(format!(
                "fixed.{name}: also a free parameter; expected each name in one place"
            ));
        }
        if !v.is_finite() {
            return bad(format!("fixed.{name}: expected a finite number"));
        }
    }
    targets::check(spec)?;
    for k in 0..spec.target_count() {
        // What target k's jobs receive, by bare name (scoped ones resolved).
        let names = spec.job_parameters(k, &vec![0.0; spec.parameters.len()]);
        let known: BTreeSet<&str> = names.keys().map(String::as_str).collect();
        let free_k: BTreeSet<&str> = spec
            .parameters
            .iter()
            .map(|p| scoped(&p.name))
            .filter(|(_, t)| t.is_none_or(|t| t == spec.target_name(k)))
            .map(|(bare, _)| bare)
            .collect();
        let resolved = spec.model_for(k).map_err(|e| {
            ApiError::invalid(format!("targets[{k}].model: {e}; expected keys of `model`"))
        })?;
        model(&resolved, spec, &known, &free_k).map_err(|e| targets::on_target(spec, k, e))?;
    }
    if let Some(noise) = spec.filter.relative_noise
        && !RELATIVE_NOISE.contains(&noise)
    {
        return bad(format!(
            "filter.relative_noise: {noise}; expected a relative standard deviation from {} to {} (e.g. 0.02)",
            RELATIVE_NOISE.start(),
            RELATIVE_NOISE.end()
        ));
    }
    for (field, value, range) in [
        ("emulator_weight", spec.filter.emulator_weight, 0.0..=1.0),
        (
            "replicate_fraction",
            spec.filter.replicate_fraction,
            0.0..=0.5,
        ),
    ] {
        if let Some(v) = value
            && !range.contains(&v)
        {
            return bad(format!(
                "filter.{field}: {v}; expected a fraction from {} to {}",
                range.start(),
                range.end()
            ));
        }
    }
    if let Some(k) = spec.filter.emulator_kernels
        && k > EMULATOR_PARTICLES
    {
        return bad(format!(
            "filter.emulator_kernels: {k}; expected 0 (a mixture) to {EMULATOR_PARTICLES} (the emulated posterior's draws)"
        ));
    }
    let s = filter_settings(spec);
    if !(2..=MAX_SAMPLES_PER_ITERATION).contains(&s.samples_per_iteration) {
        return bad(format!(
            "filter.samples_per_iteration: expected 2 to {MAX_SAMPLES_PER_ITERATION}"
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

/// The number of iterations one `extend` asks for.
pub(crate) fn extend_iterations(iterations: u32) -> Result<(), ApiError> {
    if !(1..=MAX_ITERATIONS).contains(&(iterations as usize)) {
        return Err(ApiError::invalid(format!(
            "iterations: expected 1 to {MAX_ITERATIONS}, got {iterations}"
        )));
    }
    Ok(())
}

/// A worker's registration: names, labels and slots within bounds.
pub(crate) fn worker(w: &RegisterWorker) -> Result<(), ApiError> {
    length("name", &w.name, 1, MAX_NAME_LEN)?;
    if is_blank(&w.name) {
        return Err(ApiError::invalid("name: expected a non-blank worker name"));
    }
    length("host", &w.host, 0, MAX_NAME_LEN)?;
    if !(1..=MAX_SLOTS).contains(&w.slots) {
        return Err(ApiError::invalid(format!(
            "slots: expected 1 to {MAX_SLOTS}, got {}",
            w.slots
        )));
    }
    for (k, v) in &w.labels {
        length(&format!("labels.{k}: the key"), k, 1, MAX_KEY_LEN)?;
        length(&format!("labels.{k}"), v, 0, MAX_TEXT_LEN)?;
    }
    Ok(())
}

/// A posted curve must be non-empty, rectangular and finite to be scored;
/// its series names and the warnings beside it are bounded.
pub(crate) fn result(c: &Curve, d: &Diagnostics) -> Result<(), ApiError> {
    if c.x.is_empty() {
        return Err(ApiError::invalid("curve.x: expected at least one point"));
    }
    if c.x.len() != c.y.len() {
        return Err(ApiError::invalid(format!(
            "curve: x has {} points and y {}; expected equal lengths",
            c.x.len(),
            c.y.len()
        )));
    }
    for (name, s) in &c.series {
        length(
            &format!("curve.series.{name}: the name"),
            name,
            1,
            MAX_KEY_LEN,
        )?;
        if s.len() != c.x.len() {
            return Err(ApiError::invalid(format!(
                "curve.series.{name}: {} values for {} points; expected one per point",
                s.len(),
                c.x.len()
            )));
        }
    }
    if c.x.iter().chain(&c.y).any(|v| !v.is_finite()) {
        return Err(ApiError::invalid("curve: x and y must be finite numbers"));
    }
    if d.wall_time_s.is_nan() || d.wall_time_s < 0.0 {
        return Err(ApiError::invalid(
            "diagnostics.wall_time_s: expected a number >= 0",
        ));
    }
    for (i, w) in d.warnings.iter().enumerate() {
        length(&format!("diagnostics.warnings[{i}]"), w, 0, MAX_TEXT_LEN)?;
    }
    Ok(())
}

/// A worker's error text, kept as the job's last error.
pub(crate) fn failure_text(error: &str) -> Result<(), ApiError> {
    length("error", error, 0, MAX_ERROR_LEN)
}

/// Checks a target's model against the parameter names it will receive
/// (`free` the free ones among them).
fn model(
    model: &ModelSpec,
    spec: &CreateCampaign,
    known: &BTreeSet<&str>,
    free: &BTreeSet<&str>,
) -> Result<(), ApiError> {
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
            length("model.program", program, 1, MAX_TEXT_LEN)?;
            if is_blank(program) {
                return Err(ApiError::invalid(
                    "model.program: expected a non-blank executable",
                ));
            }
            timeout("model.timeout_s", *timeout_s)?;
            length("model.x_column", x_column, 1, MAX_KEY_LEN)?;
            length("model.y_column", y_column, 1, MAX_KEY_LEN)?;
            if let Some(clash) = RESERVED_PLACEHOLDERS.iter().find(|r| known.contains(*r)) {
                return Err(ApiError::invalid(format!(
                    "parameters: {clash:?} clashes with a reserved placeholder {RESERVED_PLACEHOLDERS:?}; rename it"
                )));
            }
            for (i, arg) in args.iter().enumerate() {
                length(&format!("model.args[{i}]"), arg, 0, MAX_TEXT_LEN)?;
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
            particles_per_cluster,
            templates,
            strain_rate_scale,
            stiffness,
            observable,
            timeout_s,
        } => {
            length("model.preset", preset, 1, MAX_KEY_LEN)?;
            // The mechanical names, or the chemical-loading grammar's.
            let mut p = smectite_dem::protocol::presets::lookup(preset)
                .map_err(|e| ApiError::invalid(format!("model.preset: {e}")))?;
            // Setting each name on the preset's parameters is the DEM's own check.
            for name in known {
                p.model
                    .set(name, 1.0)
                    .map_err(|e| ApiError::invalid(format!("parameters: {e}")))?;
            }
            domains(spec)?;
            let dual = matches!(p.model, ModelParameters::DualPorosity(_));
            sample(*clusters, *particles_per_cluster, *templates, dual)?;
            if !(*strain_rate_scale > 0.0 && *strain_rate_scale <= MAX_STRAIN_RATE_SCALE) {
                return Err(ApiError::invalid(format!(
                    "model.strain_rate_scale: {strain_rate_scale}; expected a positive factor up to {MAX_STRAIN_RATE_SCALE}"
                )));
            }
            timeout("model.timeout_s", *timeout_s)?;
            stiffness_mode(stiffness, known, free)?;
            observable_fits_protocol(observable, &p.protocol)?;
        }
        ModelSpec::Spheres {
            data,
            law,
            protocol,
            observable,
            timeout_s,
            seed_velocity_std,
        } => {
            if let Some(v) = seed_velocity_std.filter(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(ApiError::invalid(format!(
                    "model.seed_velocity_std: {v}; expected a positive speed in m/s"
                )));
            }
            let protocol = spheres::check(data, law, protocol, known)?;
            domains(spec)?;
            timeout("model.timeout_s", *timeout_s)?;
            if observable.x == ObservableX::Delta0 {
                return Err(ApiError::invalid(
                    "model.observable.x: delta0 is the pore fluid of clusters; plain spheres have none",
                ));
            }
            observable_fits_protocol(observable, &protocol)?;
        }
        ModelSpec::Analytic { effect, delay_ms } => {
            let mut names = vec!["lambda", "p_c"];
            if let Some(e) = effect {
                names.push(smectite_discover::testbed::effect_parameter(e).ok_or_else(|| {
                    ApiError::invalid(format!(
                        "model.effect: {e:?} is not an effect of the analytic test-bed; expected hardening, second_porosity, bond_stress, creep or bump"
                    ))
                })?);
            }
            if let Some(u) = known.iter().find(|n| !names.contains(n)) {
                return Err(ApiError::invalid(format!(
                    "parameters: {u:?} is not a parameter of the analytic model; expected {names:?}"
                )));
            }
            if *delay_ms > 60_000 {
                return Err(ApiError::invalid(format!(
                    "model.delay_ms: {delay_ms}; expected at most 60000"
                )));
            }
        }
    }
    Ok(())
}

/// The observable against the stages of `protocol`: names it has, and for
/// an axial-strain abscissa stages that hold x and y fixed (where the
/// volumetric strain is the z strain).
fn observable_fits_protocol(observable: &Observable, protocol: &Protocol) -> Result<(), ApiError> {
    let stages: Vec<&str> = protocol.stages.iter().map(|s| s.name.as_str()).collect();
    for (i, stage) in observable.stages.iter().enumerate() {
        length(
            &format!("model.observable.stages[{i}]"),
            stage,
            1,
            MAX_KEY_LEN,
        )?;
    }
    observable.validate(&stages).map_err(ApiError::invalid)?;
    if observable.x == ObservableX::AxialStrain {
        let lateral = |axes: &[AxisDrive; 3]| axes[..2].iter().all(|a| *a == AxisDrive::Fixed);
        if let Some(s) = protocol
            .stages
            .iter()
            .find(|s| observable.stages.contains(&s.name) && !lateral(&s.axes))
        {
            return Err(ApiError::invalid(format!(
                "model.observable.x: axial_strain is read from the void ratio, so it needs x and y fixed; \
                 stage {:?} moves them",
                s.name
            )));
        }
    }
    Ok(())
}

/// A wall-clock limit from 1 s to a week.
fn timeout(field: &str, seconds: u64) -> Result<(), ApiError> {
    if !(1..=MAX_TIMEOUT_S).contains(&seconds) {
        return Err(ApiError::invalid(format!(
            "{field}: {seconds}; expected 1 to {MAX_TIMEOUT_S} seconds"
        )));
    }
    Ok(())
}

/// The sample a worker will build: bounded in size, and for clusters of
/// glued spheres at least two spheres per cluster and one template.
fn sample(
    clusters: usize,
    per_cluster: usize,
    templates: usize,
    dual: bool,
) -> Result<(), ApiError> {
    let bad = |m: String| Err(ApiError::invalid(m));
    if clusters == 0 {
        return bad("model.clusters: expected at least 1".into());
    }
    if dual && per_cluster < 2 {
        return bad(format!(
            "model.particles_per_cluster: {per_cluster}; a cluster of glued spheres needs at least 2"
        ));
    }
    if dual && !(1..=MAX_TEMPLATES).contains(&templates) {
        return bad(format!(
            "model.templates: {templates}; expected 1 to {MAX_TEMPLATES}"
        ));
    }
    let particles = if dual {
        clusters.saturating_mul(per_cluster)
    } else {
        clusters
    };
    if particles > MAX_DEM_PARTICLES {
        return bad(format!(
            "model.clusters × model.particles_per_cluster: {particles} particles; expected at most {MAX_DEM_PARTICLES}"
        ));
    }
    Ok(())
}

/// Each free parameter's bounds and each fixed value inside the name's
/// physical domain (`smectite_dem::sample::parameters::domain`).
fn domains(spec: &CreateCampaign) -> Result<(), ApiError> {
    for (i, p) in spec.parameters.iter().enumerate() {
        if let Some(d) = domain(scoped(&p.name).0)
            && !(d.contains(p.lo) && d.contains(p.hi))
        {
            return Err(ApiError::invalid(format!(
                "parameters[{i}] ({:?}): bounds [{}, {}] leave its physical domain; expected both {d}",
                p.name, p.lo, p.hi
            )));
        }
    }
    for (name, v) in &spec.fixed {
        if let Some(d) = domain(scoped(name).0)
            && !d.contains(*v)
        {
            return Err(ApiError::invalid(format!(
                "fixed.{name}: {v} is outside its physical domain; expected {d}"
            )));
        }
    }
    Ok(())
}

/// The stiffness mode against where k1 comes from: anchored chooses k1
/// itself (a submitted one would be overwritten), rescaled needs one.
fn stiffness_mode(
    mode: &StiffnessScaling,
    known: &BTreeSet<&str>,
    free: &BTreeSet<&str>,
) -> Result<(), ApiError> {
    let positive = |field: &str, v: f64| {
        if v > 0.0 && v.is_finite() {
            Ok(())
        } else {
            Err(ApiError::invalid(format!(
                "{field}: {v}; expected a positive stiffness [N/m]"
            )))
        }
    };
    let free_k1 = free.contains("k1");
    let fixed_k1 = known.contains("k1") && !free_k1;
    match *mode {
        StiffnessScaling::Simulated => Ok(()),
        StiffnessScaling::Rescaled { reference_k1 } => {
            positive("model.stiffness.reference_k1", reference_k1)?;
            if !(free_k1 || fixed_k1) {
                return Err(ApiError::invalid(
                    "model.stiffness: the rescaled mode scales the stresses by k1/reference_k1; \
                     expected k1 as a free or fixed parameter",
                ));
            }
            Ok(())
        }
        StiffnessScaling::Anchored {
            reference_k1,
            void_ratio,
            stress_pa,
        } => {
            positive("model.stiffness.reference_k1", reference_k1)?;
            if !(void_ratio > 0.0 && void_ratio.is_finite()) {
                return Err(ApiError::invalid(format!(
                    "model.stiffness.void_ratio: {void_ratio}; expected a positive void ratio"
                )));
            }
            if !(stress_pa > 0.0 && stress_pa.is_finite()) {
                return Err(ApiError::invalid(format!(
                    "model.stiffness.stress_pa: {stress_pa}; expected a positive stress [Pa]"
                )));
            }
            if free_k1 || fixed_k1 {
                let place = if free_k1 { "parameters" } else { "fixed" };
                return Err(ApiError::invalid(format!(
                    "{place}: k1 is chosen by the anchored stiffness mode (model.stiffness) and \
                     would be ignored; remove it, or use mode = \"rescaled\" to search k1"
                )));
            }
            Ok(())
        }
    }
}
