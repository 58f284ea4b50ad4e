//! What differs between a stored campaign and a campaign file: field by
//! field, so that a refusal can say what changed.

use serde_json::Value;
use smectite_api::CreateCampaign;

/// The iteration limit's path, the one change `extend` can carry out.
const MAX_ITERATIONS: &str = "filter.max_iterations";

/// One field whose value differs.
#[derive(Debug, Clone, PartialEq)]
pub struct Change {
    /// Where, as in the campaign file (`filter.max_iterations`, `target.y[2]`).
    pub path: String,
    /// The stored value (JSON), `None` when left out.
    pub stored: Option<Value>,
    /// The file's value, `None` when left out.
    pub file: Option<Value>,
}

impl std::fmt::Display for Change {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let show = |v: &Option<Value>| match v {
            None => "left out".to_string(),
            Some(v) => {
                let text = v.to_string();
                match text.char_indices().nth(60) {
                    Some((cut, _)) => format!("{}…", &text[..cut]),
                    None => text,
                }
            }
        };
        write!(
            f,
            "{} is {} in the database and {} in the file",
            self.path,
            show(&self.stored),
            show(&self.file)
        )
    }
}

/// Every field of `file` that differs from `stored`, in path order.
pub fn changes(stored: &CreateCampaign, file: &CreateCampaign) -> Vec<Change> {
    let as_json = |c: &CreateCampaign| serde_json::to_value(c).expect("a campaign serialises");
    let mut out = Vec::new();
    walk(
        String::new(),
        Some(&as_json(stored)),
        Some(&as_json(file)),
        &mut out,
    );
    out
}

fn walk(path: String, stored: Option<&Value>, file: Option<&Value>, out: &mut Vec<Change>) {
    if stored == file {
        return;
    }
    let join = |key: &str| {
        if path.is_empty() {
            key.to_string()
        } else {
            format!("{path}.{key}")
        }
    };
    match (stored, file) {
        (Some(Value::Object(a)), Some(Value::Object(b))) => {
            let keys: std::collections::BTreeSet<&String> = a.keys().chain(b.keys()).collect();
            for k in keys {
                walk(join(k), a.get(k), b.get(k), out);
            }
        }
        (Some(Value::Array(a)), Some(Value::Array(b))) if a.len() == b.len() => {
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                walk(format!("{path}[{i}]"), Some(x), Some(y), out);
            }
        }
        _ => out.push(Change {
            path,
            stored: stored.cloned(),
            file: file.cloned(),
        }),
    }
}

/// When the only change is a higher iteration limit: (stored, file) limits.
pub fn only_more_iterations(changes: &[Change]) -> Option<(u64, u64)> {
    let [c] = changes else { return None };
    let stored = c.stored.as_ref()?.as_u64()?;
    let file = c.file.as_ref()?.as_u64()?;
    (c.path == MAX_ITERATIONS && file > stored).then_some((stored, file))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::CampaignFile;

    fn default_spec() -> CreateCampaign {
        CampaignFile::load(None).unwrap().spec
    }

    #[test]
    fn a_changed_target_point_and_seed_are_named_by_path() {
        let stored = default_spec();
        let mut file = stored.clone();
        file.seed += 1;
        file.target.as_mut().unwrap().y[2] = 0.5;
        let found = changes(&stored, &file);
        let paths: Vec<&str> = found.iter().map(|c| c.path.as_str()).collect();
        assert_eq!(paths, ["seed", "target.y[2]"]);
        assert!(
            found[1].to_string().contains("0.5 in the file"),
            "{}",
            found[1]
        );
        assert_eq!(only_more_iterations(&found), None);
        assert!(changes(&stored, &stored).is_empty());
    }

    #[test]
    fn only_a_higher_iteration_limit_is_extendable() {
        let stored = default_spec();
        let limit = stored
            .filter
            .max_iterations
            .expect("the default sets a limit");
        let mut file = stored.clone();
        file.filter.max_iterations = Some(limit + 2);
        let grown = changes(&stored, &file);
        assert_eq!(
            only_more_iterations(&grown),
            Some((limit as u64, limit as u64 + 2))
        );
        file.filter.max_iterations = Some(limit - 1);
        assert_eq!(only_more_iterations(&changes(&stored, &file)), None);
        file.filter.max_iterations = None;
        let left_out = changes(&stored, &file);
        assert!(left_out[0].to_string().contains("left out in the file"));
    }
}
