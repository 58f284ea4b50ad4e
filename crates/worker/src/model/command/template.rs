//! The argument template of the `command` model kind.
//!
//! Each argument may hold placeholders in braces, replaced before the program
//! starts: `{<parameter name>}` (any free or fixed parameter of the job, printed
//! as the shortest decimal that parses back to the same `f64`), `{seed}` (the
//! job's seed), `{out}` (the CSV path the program must write), `{threads}` (the
//! threads the job may use). `{{` and `}}` stand for literal braces. Anything
//! else in braces is an error, so a typo never reaches the simulator silently.

use std::collections::BTreeMap;

use smectite_api::{RESERVED_PLACEHOLDERS, TemplatePart, UnbalancedBrace, parse_template};
use thiserror::Error;

/// A problem in a template argument; names the argument and what was expected.
#[derive(Debug, Error, PartialEq)]
pub enum TemplateError {
    /// `{name}` is neither a parameter of the job nor a reserved placeholder.
    #[error("argument {arg} ({text:?}): unknown placeholder {{{name}}}; expected one of {known}")]
    Unknown {
        /// Zero-based index of the argument.
        arg: usize,
        /// The argument as written.
        text: String,
        /// The unknown name.
        name: String,
        /// The names that would have been accepted, comma-separated.
        known: String,
    },
    /// A `{` without its `}`, or a lone `}`.
    #[error("argument {arg} ({text:?}): unbalanced brace; write {{{{ or }}}} for a literal brace")]
    Unbalanced {
        /// Zero-based index of the argument.
        arg: usize,
        /// The argument as written.
        text: String,
    },
    /// A job parameter uses a reserved placeholder name.
    #[error("parameter {0:?} clashes with a reserved placeholder (seed, out, threads); rename it")]
    Reserved(String),
}

/// The values placeholders expand to.
#[derive(Debug, Clone)]
pub struct Values {
    map: BTreeMap<String, String>,
}

impl Values {
    /// Values for one job: its parameters plus the reserved placeholders.
    pub fn new(
        parameters: &BTreeMap<String, f64>,
        seed: u64,
        out: &str,
        threads: usize,
    ) -> Result<Self, TemplateError> {
        let mut map = BTreeMap::new();
        for (name, value) in parameters {
            if RESERVED_PLACEHOLDERS.contains(&name.as_str()) {
                return Err(TemplateError::Reserved(name.clone()));
            }
            // `{}` on f64 is Rust's shortest round-trip form: no digits lost.
            map.insert(name.clone(), format!("{value}"));
        }
        map.insert("seed".into(), seed.to_string());
        map.insert("out".into(), out.to_string());
        map.insert("threads".into(), threads.to_string());
        Ok(Self { map })
    }

    /// Expand every argument of `args`.
    pub fn expand_all(&self, args: &[String]) -> Result<Vec<String>, TemplateError> {
        args.iter()
            .enumerate()
            .map(|(i, a)| self.expand(i, a))
            .collect()
    }

    /// Expand one argument; `arg` is its index, for error messages.
    fn expand(&self, arg: usize, text: &str) -> Result<String, TemplateError> {
        let parts = parse_template(text).map_err(|UnbalancedBrace| TemplateError::Unbalanced {
            arg,
            text: text.to_string(),
        })?;
        let mut out = String::with_capacity(text.len());
        for part in parts {
            match part {
                TemplatePart::Literal(literal) => out.push_str(&literal),
                TemplatePart::Placeholder(name) => {
                    let value = self.map.get(&name).ok_or_else(|| TemplateError::Unknown {
                        arg,
                        text: text.to_string(),
                        known: self.map.keys().cloned().collect::<Vec<_>>().join(", "),
                        name,
                    })?;
                    out.push_str(value);
                }
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn values() -> Values {
        let params = BTreeMap::from([("k1".to_string(), 1500.0), ("rk_c".to_string(), 0.1)]);
        Values::new(&params, 42, "/tmp/job/curve.csv", 2).unwrap()
    }

    fn args(list: &[&str]) -> Vec<String> {
        list.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn placeholders_are_replaced_and_other_text_kept() {
        let got = values()
            .expand_all(&args(&[
                "--k1={k1}",
                "{rk_c}",
                "--seed",
                "{seed}",
                "-o",
                "{out}",
                "-t{threads}",
            ]))
            .unwrap();
        assert_eq!(
            got,
            args(&[
                "--k1=1500",
                "0.1",
                "--seed",
                "42",
                "-o",
                "/tmp/job/curve.csv",
                "-t2"
            ])
        );
    }

    #[test]
    fn parameter_values_round_trip_exactly() {
        let x = 0.1 + 0.2; // 0.30000000000000004: a value that needs all 17 digits
        let v = Values::new(&BTreeMap::from([("a".to_string(), x)]), 0, "o", 1).unwrap();
        let text = v.expand_all(&args(&["{a}"])).unwrap().remove(0);
        assert_eq!(text.parse::<f64>().unwrap(), x);
    }

    #[test]
    fn doubled_braces_are_literal() {
        let got = values()
            .expand_all(&args(&["{{json}}: {{\"k\": {k1}}}"]))
            .unwrap();
        assert_eq!(got, args(&["{json}: {\"k\": 1500}"]));
    }

    #[test]
    fn unknown_placeholder_names_argument_and_alternatives() {
        let err = values().expand_all(&args(&["ok", "{k2}"])).unwrap_err();
        let msg = err.to_string();
        assert!(
            matches!(err, TemplateError::Unknown { arg: 1, .. }),
            "{msg}"
        );
        assert!(
            msg.contains("{k2}") && msg.contains("k1") && msg.contains("seed"),
            "{msg}"
        );
    }

    #[test]
    fn unbalanced_braces_are_rejected() {
        for bad in ["{k1", "k1}", "{k{1}}"] {
            let err = values().expand_all(&args(&[bad])).unwrap_err();
            assert!(
                matches!(err, TemplateError::Unbalanced { arg: 0, .. }),
                "{bad}: {err}"
            );
        }
    }

    #[test]
    fn parameter_named_like_a_reserved_placeholder_is_rejected() {
        let params = BTreeMap::from([("seed".to_string(), 1.0)]);
        assert_eq!(
            Values::new(&params, 0, "o", 1).unwrap_err(),
            TemplateError::Reserved("seed".into())
        );
    }
}
