//! Keeping the worker's secrets (its token and its worker secret) out of what
//! it runs and what it reports: error texts are scrubbed of them and capped
//! before they are posted, and the process can be made unreadable to the
//! programs it starts.

use std::fmt;

/// Longest error text posted to the coordinator, in bytes: enough for the
/// message and the end of a program's stderr, small enough to store per job.
pub const MAX_ERROR_BYTES: usize = 4096;

/// What replaces a secret in a scrubbed text.
const REDACTED: &str = "[redacted]";

/// The strings a worker must never echo back. Its `Debug` form shows only
/// how many there are.
#[derive(Clone, Default)]
pub struct Secrets(Vec<String>);

impl fmt::Debug for Secrets {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Secrets({} redacted)", self.0.len())
    }
}

impl Secrets {
    /// The non-empty ones of `secrets`.
    pub fn new<I, S>(secrets: I) -> Self
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
    {
        Self(
            secrets
                .into_iter()
                .map(Into::into)
                .filter(|s| !s.is_empty())
                .collect(),
        )
    }

    /// `text` with every occurrence of a secret replaced by `[redacted]`.
    pub fn scrub(&self, text: &str) -> String {
        self.0
            .iter()
            .fold(text.to_string(), |t, s| t.replace(s.as_str(), REDACTED))
    }

    /// As [`Secrets::scrub`], for a window cut out of a longer text at its
    /// start (the tail of a program's output): a secret's last bytes left at
    /// the cut are removed too.
    pub fn scrub_tail(&self, tail: &str, cut_at_start: bool) -> String {
        let scrubbed = self.scrub(tail);
        if !cut_at_start {
            return scrubbed;
        }
        let fragment = self
            .0
            .iter()
            .flat_map(|s| (1..s.len()).filter_map(move |i| s.get(i..)))
            .filter(|suffix| scrubbed.starts_with(suffix))
            .map(str::len)
            .max()
            .unwrap_or(0);
        scrubbed[fragment..].to_string()
    }

    /// The text to post as a job's error: scrubbed, then capped at
    /// [`MAX_ERROR_BYTES`] (on a character boundary, marked when cut).
    pub fn report(&self, error: &str) -> String {
        cap(&self.scrub(error))
    }
}

/// `text` cut to at most [`MAX_ERROR_BYTES`] bytes, ending in ` … (truncated)`
/// when cut.
fn cap(text: &str) -> String {
    const MARK: &str = " … (truncated)";
    if text.len() <= MAX_ERROR_BYTES {
        return text.to_string();
    }
    let mut end = MAX_ERROR_BYTES - MARK.len();
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    format!("{}{MARK}", &text[..end])
}

/// Makes this process non-dumpable (Linux), so the programs it starts,
/// running as the same user, can neither read its `/proc/<pid>/environ`
/// (where the worker token may sit) nor attach a debugger to it. Elsewhere
/// it does nothing.
pub fn protect_from_children() -> std::io::Result<()> {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: prctl(2) with PR_SET_DUMPABLE takes plain integers and has
        // no memory-safety preconditions.
        let rc = unsafe { libc::prctl(libc::PR_SET_DUMPABLE, 0, 0, 0, 0) };
        if rc != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOKEN: &str = "worker-token-0123456789";
    const SECRET: &str = "abcdef0123456789abcdef";

    fn secrets() -> Secrets {
        Secrets::new([TOKEN, SECRET, ""])
    }

    #[test]
    fn every_occurrence_of_each_secret_is_redacted() {
        let text = format!("env: T={TOKEN} S={SECRET}; again {TOKEN}");
        let out = secrets().scrub(&text);
        assert_eq!(out, "env: T=[redacted] S=[redacted]; again [redacted]");
    }

    #[test]
    fn a_secret_cut_by_the_tail_window_leaves_no_fragment() {
        // The window began 5 bytes into the token.
        let tail = format!("{} then more output", &TOKEN[5..]);
        let out = secrets().scrub_tail(&tail, true);
        assert_eq!(out, " then more output");
        // An uncut text keeps its start.
        assert_eq!(secrets().scrub_tail("n-0123 ok", false), "n-0123 ok");
    }

    #[test]
    fn reports_are_capped_on_a_character_boundary() {
        let long = "é".repeat(MAX_ERROR_BYTES);
        let out = secrets().report(&long);
        assert!(out.len() <= MAX_ERROR_BYTES, "{}", out.len());
        assert!(out.ends_with("(truncated)"), "{out}");
        let short = secrets().report("diverged at step 7");
        assert_eq!(short, "diverged at step 7");
    }

    #[test]
    fn the_debug_form_shows_no_secret() {
        let shown = format!("{:?}", secrets());
        assert!(!shown.contains(TOKEN) && !shown.contains(SECRET), "{shown}");
    }
}
