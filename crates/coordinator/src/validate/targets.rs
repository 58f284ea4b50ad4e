//! A campaign's targets: `target` or `targets` (not both), each curve
//! usable by the filter, names distinct, uncertainties for all or none, and
//! every `name@target` scope naming one of them.

use super::length;
use crate::ApiError;
use crate::settings::observed;
use smectite_api::limits::{MAX_KEY_LEN, is_blank};
use smectite_api::{CreateCampaign, scoped};
use std::collections::BTreeSet;

/// The checks above, each failure a 422 naming the field.
pub(crate) fn check(spec: &CreateCampaign) -> Result<(), ApiError> {
    let bad = |m: String| Err(ApiError::invalid(m));
    match (&spec.target, spec.targets.is_empty()) {
        (Some(_), false) => {
            return bad(
                "targets: given beside `target`; expected one observed curve in `target` \
                 or several in `targets`, not both"
                    .into(),
            );
        }
        (None, true) => {
            return bad("target: expected an observed curve (`target`, or `targets`)".into());
        }
        _ => {}
    }
    let multi = !spec.targets.is_empty();
    let mut names = BTreeSet::new();
    for (i, t) in spec.targets.iter().enumerate() {
        let field = format!("targets[{i}].name");
        length(&field, &t.name, 1, MAX_KEY_LEN)?;
        if is_blank(&t.name) || t.name.contains('@') {
            return bad(format!(
                "{field} ({:?}): expected a non-blank name without `@`",
                t.name
            ));
        }
        if !names.insert(t.name.as_str()) {
            return bad(format!(
                "{field} ({:?}): the name appears twice; expected distinct names",
                t.name
            ));
        }
    }
    for (i, t) in observed(spec).iter().enumerate() {
        let field = if multi {
            format!("targets[{i}]")
        } else {
            "target".into()
        };
        if t.x.len() != t.y.len() {
            return bad(format!(
                "{field}: x has {} points and y {}; expected equal lengths",
                t.x.len(),
                t.y.len()
            ));
        }
        // The filter's messages name `target.x`, `target.y_err`, ...
        t.validate().map_err(|e| {
            let e = e.to_string();
            ApiError::invalid(match e.strip_prefix("target") {
                Some(rest) if multi => format!("{field}{rest}"),
                _ => format!("target: {e}"),
            })
        })?;
    }
    let with_err: Vec<bool> = spec.targets.iter().map(|t| t.y_err.is_some()).collect();
    if let Some(i) = with_err.iter().position(|e| *e != with_err[0]) {
        return bad(format!(
            "targets[{i}].y_err: {}; expected uncertainties for every target or for none \
             (their scale is the likelihood's)",
            if with_err[i] {
                "given while targets[0] has none"
            } else {
                "missing while targets[0] has them"
            }
        ));
    }
    let scopes = spec
        .parameters
        .iter()
        .enumerate()
        .map(|(i, p)| (format!("parameters[{i}].name"), p.name.as_str()))
        .chain(
            spec.fixed
                .keys()
                .map(|n| (format!("fixed.{n}"), n.as_str())),
        );
    for (field, name) in scopes {
        if let (bare, Some(target)) = scoped(name)
            && (bare.is_empty() || !(0..spec.target_count()).any(|k| spec.target_name(k) == target))
        {
            let known: Vec<&str> = (0..spec.target_count())
                .map(|k| spec.target_name(k))
                .collect();
            return bad(format!(
                "{field} ({name:?}): expected `parameter@target` with a target of {known:?}"
            ));
        }
    }
    Ok(())
}

/// A model error of target `k`, named after it when there are several.
pub(super) fn on_target(spec: &CreateCampaign, k: usize, e: ApiError) -> ApiError {
    if spec.targets.is_empty() {
        return e;
    }
    ApiError {
        message: format!("targets[{k}] ({:?}): {}", spec.target_name(k), e.message),
        ..e
    }
}
