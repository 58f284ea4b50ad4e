//! Candidate effects as data: a name, the extra parameters it adds to the base model (each
//! with its prior and the null value at which the extension is the base model, if any),
//! and the model kinds it can extend.

use serde::{Deserialize, Serialize};
use smectite_calib::Parameter;

use crate::DiscoverError;

/// One extra parameter of a candidate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExtraParameter {
    /// Name, bounds and scale of the prior (uniform in its scaled space).
    pub prior: Parameter,
    /// The value at which the extended model is the base model (may sit on or beyond a
    /// bound: 0 on a log prior means "off"); `None` for a structural extension, which is
    /// the base at no value of its parameters (`micro_porosity`: clusters instead of
    /// single spheres).
    pub null: Option<f64>,
}

/// A candidate effect.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    /// The name reports and campaign files use, e.g. `rolling_resistance`.
    pub name: String,
    /// What the effect does, one line.
    pub description: String,
    /// The parameters it adds.
    pub extra: Vec<ExtraParameter>,
    /// The model kinds it can extend.
    pub kinds: Vec<String>,
}

fn extra(prior: Parameter, null: f64) -> ExtraParameter {
    ExtraParameter {
        prior,
        null: Some(null),
    }
}

/// An extra parameter of a structural extension: no value of it gives the base.
fn structural(prior: Parameter) -> ExtraParameter {
    ExtraParameter { prior, null: None }
}

fn candidate(
    name: &str,
    description: &str,
    extra: Vec<ExtraParameter>,
    kinds: &[&str],
) -> Candidate {
    Candidate {
        name: name.into(),
        description: description.into(),
        extra,
        kinds: kinds.iter().map(|k| (*k).into()).collect(),
    }
}

/// The model kind of the analytic test-bed ([`crate::testbed`]).
pub const ANALYTIC: &str = "analytic";

/// The analytic test-bed's effects (see [`crate::testbed`] for their formulas).
pub fn analytic_catalogue() -> Vec<Candidate> {
    vec![
        candidate(
            "hardening",
            "the compression index falls with stress: e gains h·L², L = ln(1 + σ/p_c)",
            vec![extra(Parameter::linear("h", 0.0, 0.01), 0.0)],
            &[ANALYTIC],
        ),
        candidate(
            "second_porosity",
            "a second pore class collapses at high stress: e loses m·ln(1 + σ/σ_m), σ_m = 1000 kPa",
            vec![extra(Parameter::linear("m", 0.0, 0.1), 0.0)],
            &[ANALYTIC],
        ),
        candidate(
            "bond_stress",
            "bonds carry a stress b before the skeleton yields: p_c → p_c + b (the base can re-tune p_c to mimic it)",
            vec![extra(Parameter::linear("b", 0.0, 60.0), 0.0)],
            &[ANALYTIC],
        ),
    ]
}

/// The DEM effects. `micro_porosity` takes the dual-porosity model's names from the engine
/// (`delta0`, `rk_c` in `smectite_dem::ModelParameters::set`), and so do the
/// dual-porosity model's inter-aggregate effects (`mu_r`, `cohesion_energy_density`); `mu_r` and
/// `cohesion_energy_density` are the plain-sphere model's calibration names
/// (`SphereModel::set`, LIGGGHTS `rolling_friction cdt` and `cohesion sjkr`); `hertz` is
/// that model's `normal = hertz` switch, which has no continuous parameter (and its k_n
/// is in N/m², so a simulator must map the base's k_n onto it).
pub fn dem_catalogue() -> Vec<Candidate> {
    vec![
        candidate(
            "micro_porosity",
            "single spheres become deformable clusters of glued spheres (thesis ch. 4)",
            // δ0 → 0 or rk_c → 0 is not the single-porosity model (no value is: the
            // clusters stay), so neither has a null.
            vec![
                structural(Parameter::linear("delta0", 0.01, 0.3)),
                structural(Parameter::log("rk_c", 1e-3, 1.0)),
            ],
            &["single_porosity"],
        ),
        candidate(
            "rolling_resistance",
            "a resisting torque limited by μ_r |F_n| R_eff (LIGGGHTS rolling_friction cdt)",
            vec![extra(Parameter::linear("mu_r", 0.0, 0.5), 0.0)],
            &["plain_sphere"],
        ),
        candidate(
            "cohesion",
            "an attractive normal force ∝ contact area while in contact (LIGGGHTS cohesion sjkr)",
            vec![extra(
                Parameter::log("cohesion_energy_density", 1e3, 1e7),
                0.0,
            )],
            &["plain_sphere"],
        ),
        candidate(
            "inter_aggregate_rolling",
            "rolling resistance between particles of different aggregates: a rolling spring whose torque is limited to 2 R_eff μ_r |f_n|",
            vec![extra(Parameter::linear("mu_r", 0.0, 0.5), 0.0)],
            &["dual_porosity"],
        ),
        candidate(
            "inter_aggregate_cohesion",
            "an attractive force k_coh·A (contact area) between particles of different aggregates; at 1e8 J/m³ it halves the inter-aggregate spring's net force",
            vec![extra(
                Parameter::log("cohesion_energy_density", 1e6, 1e8),
                0.0,
            )],
            &["dual_porosity"],
        ),
        candidate(
            "hertz",
            "Hertzian normal and Mindlin tangential contact instead of linear springs (LAMMPS gran/hertz/history): a switch, no extra parameter",
            vec![],
            &["plain_sphere"],
        ),
    ]
}

/// Every candidate the library knows.
pub fn catalogue() -> Vec<Candidate> {
    let mut all = analytic_catalogue();
    all.extend(dem_catalogue());
    all
}

/// The candidates to try on a model `kind`: the `requested` names (the campaign's
/// `discover.candidates`), or every candidate of `known` that extends the kind when `None`.
/// An unknown name, a candidate the kind cannot take, a repeated name or a kind no
/// candidate extends is refused with the field named.
pub fn select(
    known: &[Candidate],
    kind: &str,
    requested: Option<&[String]>,
) -> Result<Vec<Candidate>, DiscoverError> {
    let Some(names) = requested else {
        let chosen: Vec<Candidate> = known
            .iter()
            .filter(|c| c.kinds.iter().any(|k| k == kind))
            .cloned()
            .collect();
        if chosen.is_empty() {
            return Err(DiscoverError::field(
                "model.kind",
                format!(
                    "no candidate effect extends `{kind}`; expected one of {}",
                    kinds(known)
                ),
            ));
        }
        return Ok(chosen);
    };
    if names.is_empty() {
        return Err(DiscoverError::field(
            "discover.candidates",
            "empty; expected at least one candidate (or leave it out for every one the model kind supports)",
        ));
    }
    let mut out: Vec<Candidate> = Vec::with_capacity(names.len());
    for (i, name) in names.iter().enumerate() {
        let field = format!("discover.candidates[{i}]");
        let c = known.iter().find(|c| &c.name == name).ok_or_else(|| {
            let all: Vec<&str> = known.iter().map(|c| c.name.as_str()).collect();
            DiscoverError::field(
                &field,
                format!(
                    "unknown candidate `{name}`; expected one of {}",
                    all.join(", ")
                ),
            )
        })?;
        if !c.kinds.iter().any(|k| k == kind) {
            return Err(DiscoverError::field(
                &field,
                format!(
                    "candidate `{name}` cannot extend model kind `{kind}`; it extends {}",
                    c.kinds.join(", ")
                ),
            ));
        }
        if out.iter().any(|o| &o.name == name) {
            return Err(DiscoverError::field(
                &field,
                format!("candidate `{name}` appears twice; expected each once"),
            ));
        }
        out.push(c.clone());
    }
    Ok(out)
}

fn kinds(known: &[Candidate]) -> String {
    let mut ks: Vec<&str> = known
        .iter()
        .flat_map(|c| c.kinds.iter().map(String::as_str))
        .collect();
    ks.sort_unstable();
    ks.dedup();
    ks.join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_catalogue_prior_is_valid_and_nests_the_base_at_its_null() {
        for c in catalogue() {
            for e in &c.extra {
                e.prior.validate().unwrap();
                // The null is the lower bound (or below it, on a log prior): the effect is off there.
                if let Some(null) = e.null {
                    assert!(null <= e.prior.lo, "{}: {}", c.name, e.prior.name);
                }
            }
        }
    }

    #[test]
    fn default_selection_is_every_candidate_of_the_kind() {
        let names: Vec<String> = select(&catalogue(), "plain_sphere", None)
            .unwrap()
            .into_iter()
            .map(|c| c.name)
            .collect();
        assert_eq!(names, ["rolling_resistance", "cohesion", "hertz"]);
        let dual: Vec<String> = select(&catalogue(), "dual_porosity", None)
            .unwrap()
            .into_iter()
            .map(|c| c.name)
            .collect();
        assert_eq!(
            dual,
            ["inter_aggregate_rolling", "inter_aggregate_cohesion"]
        );
    }

    #[test]
    fn refusals_name_the_field() {
        let all = catalogue();
        let ask = |names: &[&str], kind: &str| {
            let owned: Vec<String> = names.iter().map(|s| (*s).into()).collect();
            select(&all, kind, Some(&owned)).unwrap_err().to_string()
        };
        let e = ask(&["cohesion", "magnetism"], "plain_sphere");
        assert!(
            e.starts_with("discover.candidates[1]: unknown candidate `magnetism`"),
            "{e}"
        );
        let e = ask(&["hertz"], "single_porosity");
        assert!(e.starts_with("discover.candidates[0]: candidate `hertz` cannot extend model kind `single_porosity`"), "{e}");
        let e = ask(&["hertz", "hertz"], "plain_sphere");
        assert!(e.contains("twice"), "{e}");
        assert!(ask(&[], "plain_sphere").starts_with("discover.candidates:"));
        let e = select(&all, "single_sphere", None).unwrap_err().to_string();
        assert!(
            e.starts_with("model.kind: no candidate effect extends `single_sphere`"),
            "{e}"
        );
    }
}
