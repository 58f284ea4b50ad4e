//! Several targets per campaign: each a named observed curve with its own model
//! settings, sharing the campaign's free parameters. One parameter set runs one job per
//! target; its likelihood is the sum of the targets' (the filter sees the residuals of
//! every target concatenated).
//!
//! A parameter or fixed name `name@target` applies to that target only, as `name`, and
//! overrides an unscoped `name` there (δ0 per fluid: `delta0@nacl`).

use crate::limits::{MAX_TARGET_POINTS, bounded_vec, optional_bounded_vec};
use crate::{CreateCampaign, ModelSpec, TargetSpec};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use std::collections::BTreeMap;
use utoipa::ToSchema;

/// The name a campaign's single `target` goes by.
pub const SINGLE_TARGET_NAME: &str = "target";

/// One of the observed curves a campaign fits together.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct NamedTarget {
    /// Its name (distinct within the campaign, without `@`): jobs, figures and
    /// exports carry it, and `parameter@name` scopes a parameter to it.
    #[schema(min_length = 1, max_length = 64, pattern = "^[^@ \t\r\n]+$")]
    pub name: String,
    /// Abscissae, as `TargetSpec.x`.
    #[serde(deserialize_with = "bounded_vec::<_, _, MAX_TARGET_POINTS>")]
    #[schema(min_items = 1, max_items = 10000)]
    pub x: Vec<f64>,
    /// Observed ordinates, as many as `x`.
    #[serde(deserialize_with = "bounded_vec::<_, _, MAX_TARGET_POINTS>")]
    #[schema(min_items = 1, max_items = 10000)]
    pub y: Vec<f64>,
    /// Standard deviations of the ordinates, as `TargetSpec.y_err`: given for
    /// every target of a campaign or for none.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "optional_bounded_vec::<_, MAX_TARGET_POINTS>"
    )]
    #[schema(min_items = 1, max_items = 10000)]
    pub y_err: Option<Vec<f64>>,
    /// Model keys for this target's jobs, merged over the campaign's `model`
    /// (a nested table key by key, e.g. `{"preset": "febex-nacl-nc"}`);
    /// `kind` cannot change.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<Object>)]
    pub model: Option<Map<String, Value>>,
}

impl NamedTarget {
    /// The observed curve alone.
    pub fn curve(&self) -> TargetSpec {
        TargetSpec {
            x: self.x.clone(),
            y: self.y.clone(),
            y_err: self.y_err.clone(),
        }
    }
}

/// A parameter name split at its scope: `("delta0", Some("nacl"))` for `delta0@nacl`.
pub fn scoped(name: &str) -> (&str, Option<&str>) {
    match name.split_once('@') {
        Some((bare, target)) => (bare, Some(target)),
        None => (name, None),
    }
}

impl CreateCampaign {
    /// The campaign's targets in order: `targets`, or the single `target`
    /// named [`SINGLE_TARGET_NAME`] (none when neither is given).
    pub fn target_list(&self) -> Vec<NamedTarget> {
        match &self.target {
            Some(t) if self.targets.is_empty() => vec![NamedTarget {
                name: SINGLE_TARGET_NAME.into(),
                x: t.x.clone(),
                y: t.y.clone(),
                y_err: t.y_err.clone(),
                model: None,
            }],
            _ => self.targets.clone(),
        }
    }

    /// How many jobs one parameter set runs (at least 1).
    pub fn target_count(&self) -> usize {
        self.targets.len().max(1)
    }

    /// The name of target `k` ([`SINGLE_TARGET_NAME`] for a single `target`).
    pub fn target_name(&self, k: usize) -> &str {
        self.targets
            .get(k)
            .map_or(SINGLE_TARGET_NAME, |t| t.name.as_str())
    }

    /// The model target `k`'s jobs run: the campaign's, with the target's
    /// `model` keys merged over it. The error says what is wrong with the
    /// merged table (the caller names the field).
    pub fn model_for(&self, k: usize) -> Result<ModelSpec, String> {
        let Some(patch) = self.targets.get(k).and_then(|t| t.model.as_ref()) else {
            return Ok(self.model.clone());
        };
        if patch.contains_key("kind") {
            return Err("kind: a target keeps the campaign's model kind".into());
        }
        let mut merged = serde_json::to_value(&self.model).map_err(|e| e.to_string())?;
        merge(&mut merged, patch);
        serde_json::from_value(merged).map_err(|e| e.to_string())
    }

    /// The parameters of target `k`'s job for the free values `values` (in
    /// `parameters` order): fixed and free merged, a name scoped to `k`
    /// replacing the bare one, names scoped to other targets left out.
    pub fn job_parameters(&self, k: usize, values: &[f64]) -> BTreeMap<String, f64> {
        let free = self.parameters.iter().map(|p| &p.name).zip(values.iter());
        let all = self.fixed.iter().chain(free).map(|(n, v)| (n.as_str(), *v));
        for_target(self.target_name(k), all)
    }
}

/// Values by bare name for target `target` from `name` or `name@target` ones: a name
/// scoped to `target` replaces the bare one, names scoped to other targets are left out.
pub fn for_target<'a>(
    target: &str,
    values: impl IntoIterator<Item = (&'a str, f64)>,
) -> BTreeMap<String, f64> {
    let all: Vec<(&str, f64)> = values.into_iter().collect();
    let mut out = BTreeMap::new();
    // Bare names first, so that a scoped one replaces them.
    for scoped_pass in [false, true] {
        for (full, v) in &all {
            match scoped(full) {
                (bare, None) if !scoped_pass => {
                    out.insert(bare.to_string(), *v);
                }
                (bare, Some(t)) if scoped_pass && t == target => {
                    out.insert(bare.to_string(), *v);
                }
                _ => {}
            }
        }
    }
    out
}

/// JSON merge: objects key by key, anything else replaced.
fn merge(base: &mut Value, patch: &Map<String, Value>) {
    let Value::Object(base) = base else {
        *base = Value::Object(patch.clone());
        return;
    };
    for (k, v) in patch {
        match (base.get_mut(k), v) {
            (Some(b @ Value::Object(_)), Value::Object(p)) => merge(b, p),
            _ => {
                base.insert(k.clone(), v.clone());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_fluids() -> CreateCampaign {
        serde_json::from_value(serde_json::json!({
            "name": "two",
            "model": {"kind": "dem_oedometer", "preset": "febex-water-nc", "clusters": 16,
                      "particles_per_cluster": 20,
                      "stiffness": {"mode": "anchored", "reference_k1": 327.0,
                                    "void_ratio": 0.96, "stress_pa": 5e5}},
            "parameters": [{"name": "mu", "lo": 0.02, "hi": 0.5},
                           {"name": "delta0@nacl", "lo": 0.1, "hi": 0.4}],
            "fixed": {"D_s": 1.2, "delta0": 0.123, "D_s@water": 1.3},
            "targets": [
                {"name": "water", "x": [5e5, 1e6], "y": [0.96, 0.93]},
                {"name": "nacl", "x": [5e5, 1e6], "y": [0.72, 0.68],
                 "model": {"preset": "febex-nacl-nc", "stiffness": {"void_ratio": 0.72}}}
            ],
            "seed": 1
        }))
        .unwrap()
    }

    #[test]
    fn a_scoped_name_replaces_the_bare_one_on_its_target_only() {
        let c = two_fluids();
        let water = c.job_parameters(0, &[0.3, 0.25]);
        let nacl = c.job_parameters(1, &[0.3, 0.25]);
        assert_eq!(
            water,
            BTreeMap::from([
                ("D_s".into(), 1.3),
                ("delta0".into(), 0.123),
                ("mu".into(), 0.3)
            ])
        );
        assert_eq!(
            nacl,
            BTreeMap::from([
                ("D_s".into(), 1.2),
                ("delta0".into(), 0.25),
                ("mu".into(), 0.3)
            ])
        );
    }

    #[test]
    fn a_targets_model_keys_merge_over_the_campaigns() {
        let c = two_fluids();
        assert_eq!(c.model_for(0).unwrap(), c.model);
        let ModelSpec::DemOedometer {
            preset,
            clusters,
            stiffness,
            ..
        } = c.model_for(1).unwrap()
        else {
            panic!("the kind is kept")
        };
        assert_eq!((preset.as_str(), clusters), ("febex-nacl-nc", 16));
        // The nested table is merged key by key: the reference k1 stays.
        assert_eq!(
            serde_json::to_value(stiffness).unwrap(),
            serde_json::json!({"mode": "anchored", "reference_k1": 327.0,
                               "void_ratio": 0.72, "stress_pa": 5e5})
        );
        let mut bad = c.clone();
        bad.targets[1].model = Some(serde_json::from_str(r#"{"kind": "synthetic"}"#).unwrap());
        assert!(bad.model_for(1).unwrap_err().starts_with("kind:"));
        bad.targets[1].model = Some(serde_json::from_str(r#"{"clusters": "many"}"#).unwrap());
        assert!(bad.model_for(1).is_err());
    }

    #[test]
    fn a_single_target_is_a_list_of_one_named_target() {
        let c: CreateCampaign = serde_json::from_value(serde_json::json!({
            "name": "one", "model": {"kind": "synthetic"},
            "parameters": [{"name": "mu", "lo": 0.0, "hi": 1.0}],
            "target": {"x": [1.0], "y": [2.0]}, "seed": 1
        }))
        .unwrap();
        let list = c.target_list();
        assert_eq!((list.len(), c.target_count()), (1, 1));
        assert_eq!(
            (list[0].name.as_str(), c.target_name(0)),
            ("target", "target")
        );
        assert_eq!(list[0].curve(), c.target.clone().unwrap());
        // Stored as submitted: an old campaign's JSON round-trips unchanged.
        let json = serde_json::to_value(&c).unwrap();
        assert!(json.get("targets").is_none() && json.get("target").is_some());
    }
}
