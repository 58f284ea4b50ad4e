//! The argument grammar of the `command` model kind, shared by the
//! coordinator's submit-time check and the worker's expansion so the two can
//! never disagree: `{name}` is a placeholder, `{{` and `}}` are literal
//! braces, any other lone brace is an error.

/// Placeholders filled by the worker rather than by the campaign's parameters.
pub const RESERVED_PLACEHOLDERS: [&str; 3] = ["seed", "out", "threads"];

/// One piece of a template argument.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum TemplatePart {
    /// Text copied as it is (doubled braces already made single).
    Literal(String),
    /// The name inside `{…}`.
    Placeholder(String),
}

/// A `{` without its `}`, or a lone `}`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UnbalancedBrace;

/// Split one argument into literal text and placeholders.
pub fn parse_template(arg: &str) -> Result<Vec<TemplatePart>, UnbalancedBrace> {
    let mut parts = Vec::new();
    let mut literal = String::new();
    let mut chars = arg.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '{' | '}' if chars.peek() == Some(&c) => {
                chars.next();
                literal.push(c);
            }
            '}' => return Err(UnbalancedBrace),
            '{' => {
                let mut name = String::new();
                loop {
                    match chars.next() {
                        Some('}') => break,
                        Some('{') | None => return Err(UnbalancedBrace),
                        Some(ch) => name.push(ch),
                    }
                }
                if !literal.is_empty() {
                    parts.push(TemplatePart::Literal(std::mem::take(&mut literal)));
                }
                parts.push(TemplatePart::Placeholder(name));
            }
            other => literal.push(other),
        }
    }
    if !literal.is_empty() {
        parts.push(TemplatePart::Literal(literal));
    }
    Ok(parts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn placeholders_and_text_are_split_in_order() {
        use TemplatePart::*;
        assert_eq!(
            parse_template("--k1={k1},{seed}").unwrap(),
            [
                Literal("--k1=".into()),
                Placeholder("k1".into()),
                Literal(",".into()),
                Placeholder("seed".into())
            ]
        );
        assert_eq!(parse_template("").unwrap(), []);
    }

    #[test]
    fn doubled_braces_are_literal() {
        assert_eq!(
            parse_template("{{ print $1 }}").unwrap(),
            [TemplatePart::Literal("{ print $1 }".into())]
        );
    }

    #[test]
    fn lone_braces_are_unbalanced() {
        for bad in ["{k1", "k1}", "{a{b}}", "}"] {
            assert_eq!(parse_template(bad), Err(UnbalancedBrace), "{bad}");
        }
    }
}
