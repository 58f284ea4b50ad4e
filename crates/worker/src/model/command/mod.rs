//! The `command` model kind: run an external simulator (LIGGGHTS, LAMMPS,
//! YADE, MercuryDPM, a Python script, ...) once per job.
//!
//! Only a program the worker was started with (`--allow-command`) is run; see
//! [`super::build`]. It is started in a fresh scratch directory (its working
//! directory, under `$TMPDIR`, removed afterwards) with the arguments of
//! [`template`] expanded. It must write a CSV file with a header at `{out}`;
//! the `x_column` and `y_column` become the curve and other numeric columns
//! extra series. Its environment is cleared: it gets only the worker's
//! [`INHERITED_ENV`] variables that are set, plus `SMECTITE_SEED`,
//! `SMECTITE_OUT` and `SMECTITE_THREADS` (never the worker's token). A
//! non-zero exit, a timeout (the process group is killed), or a missing or
//! garbled file is a failure whose message keeps the tail of the program's
//! stderr, scrubbed of the worker's secrets.

mod output;
mod process;
mod template;

use std::time::Duration;

use super::{Model, ModelError, RunContext, RunInput, RunOutput};
use crate::secrets::Secrets;
use process::ProcessError;

/// Name of the output file inside the scratch directory.
const OUTPUT_FILE: &str = "curve.csv";

/// The worker's environment variables a program gets (when they are set):
/// where to find executables and libraries' data, the user, the locale and
/// the time zone, and the temporary directory. Nothing else is inherited.
pub const INHERITED_ENV: [&str; 8] = [
    "PATH", "HOME", "USER", "LOGNAME", "LANG", "LC_ALL", "TZ", "TMPDIR",
];

/// A configured external simulator.
#[derive(Debug, Clone)]
pub struct CommandModel {
    /// The executable (a path, or a name looked up in `PATH`).
    pub program: String,
    /// Argument templates.
    pub args: Vec<String>,
    /// Wall-clock limit of one run.
    pub timeout: Duration,
    /// The CSV column read as x.
    pub x_column: String,
    /// The CSV column read as y.
    pub y_column: String,
    /// Scrubbed from the program's stderr before it goes into a message.
    pub secrets: Secrets,
}

fn failed(what: impl std::fmt::Display) -> ModelError {
    ModelError::Failed(what.to_string())
}

impl Model for CommandModel {
    fn run(&self, input: &RunInput, ctx: &RunContext) -> Result<RunOutput, ModelError> {
        let scratch = tempfile::Builder::new()
            .prefix("smectite-job-")
            .tempdir()
            .map_err(|e| failed(format!("could not create a scratch directory: {e}")))?;
        let out = scratch.path().join(OUTPUT_FILE);
        let out_text = out.display().to_string();
        let values = template::Values::new(&input.parameters, input.seed, &out_text, ctx.threads)
            .map_err(failed)?;
        let args = values.expand_all(&self.args).map_err(failed)?;
        let mut env: Vec<(&str, String)> = INHERITED_ENV
            .iter()
            .filter_map(|name| std::env::var(name).ok().map(|v| (*name, v)))
            .collect();
        env.extend([
            ("SMECTITE_SEED", input.seed.to_string()),
            ("SMECTITE_OUT", out_text.clone()),
            ("SMECTITE_THREADS", ctx.threads.to_string()),
        ]);
        let finished = process::run(
            &self.program,
            &args,
            scratch.path(),
            &env,
            &self.secrets,
            self.timeout,
            &ctx.cancel,
        )
        .map_err(|e| match e {
            ProcessError::Cancelled => ModelError::Cancelled,
            other => failed(format!("command {:?}: {other}", self.program)),
        })?;
        let read = output::read_curve(&out, &self.x_column, &self.y_column).map_err(|e| {
            let stderr = if finished.stderr.is_empty() {
                "(empty)"
            } else {
                &finished.stderr
            };
            failed(format!("command {:?}: {e}; stderr: {stderr}", self.program))
        })?;
        Ok(RunOutput {
            curve: read.curve,
            particle_steps: None,
            warnings: read.warnings,
        })
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use tokio_util::sync::CancellationToken;

    use super::*;

    fn model(script: &str, timeout: Duration) -> CommandModel {
        CommandModel {
            program: "sh".into(),
            args: vec![
                "-c".into(),
                script.into(),
                "sim".into(),
                "{k1}".into(),
                "{seed}".into(),
                "{out}".into(),
            ],
            timeout,
            x_column: "sigma_zz_pa".into(),
            y_column: "e".into(),
            secrets: Secrets::default(),
        }
    }

    fn input() -> RunInput {
        RunInput {
            parameters: BTreeMap::from([("k1".to_string(), 1500.0)]),
            seed: 99,
        }
    }

    fn ctx() -> RunContext {
        RunContext {
            cancel: CancellationToken::new(),
            threads: 1,
        }
    }

    #[test]
    fn a_program_that_writes_its_curve_succeeds() {
        // Writes e = k1 / 1e4 + seed / 1e3 at two stresses: checks both substitutions
        // (every argument is a template, so awk's braces are doubled).
        let script = r#"awk -v k="$1" -v s="$2" 'BEGIN {{ print "sigma_zz_pa,e"; print "1e5," k / 1e4 + s / 1e3; print "2e5,0.5" }}' > "$3""#;
        let out = model(script, Duration::from_secs(10))
            .run(&input(), &ctx())
            .unwrap();
        assert_eq!(out.curve.x, vec![1e5, 2e5]);
        assert!((out.curve.y[0] - 0.249).abs() < 1e-12, "{:?}", out.curve.y);
    }

    #[test]
    fn exit_code_and_stderr_are_reported() {
        let err = model(
            "echo 'diverged at step 7' >&2; exit 2",
            Duration::from_secs(10),
        )
        .run(&input(), &ctx())
        .unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.contains("exit status: 2") && msg.contains("diverged at step 7"),
            "{msg}"
        );
    }

    #[test]
    fn missing_output_is_a_failure_with_stderr() {
        let err = model("echo 'forgot to write' >&2", Duration::from_secs(10))
            .run(&input(), &ctx())
            .unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.contains("no output file") && msg.contains("forgot to write"),
            "{msg}"
        );
    }

    #[test]
    fn garbled_output_is_a_failure() {
        let err = model(
            r#"printf 'sigma_zz_pa,e\n1e5,oops\n' > "$3""#,
            Duration::from_secs(10),
        )
        .run(&input(), &ctx())
        .unwrap_err();
        assert!(err.to_string().contains("\"oops\""), "{err}");
    }

    #[test]
    fn timeout_is_a_failure() {
        let err = model("sleep 30", Duration::from_millis(200))
            .run(&input(), &ctx())
            .unwrap_err();
        assert!(err.to_string().contains("timed out"), "{err}");
    }

    #[test]
    fn cancellation_is_not_a_failure() {
        let c = ctx();
        c.cancel.cancel();
        let err = model("sleep 30", Duration::from_secs(60))
            .run(&input(), &c)
            .unwrap_err();
        assert!(matches!(err, ModelError::Cancelled));
    }

    #[test]
    fn unknown_placeholder_fails_before_starting_anything() {
        let mut m = model("exit 0", Duration::from_secs(10));
        m.args.push("{k2}".into());
        let err = m.run(&input(), &ctx()).unwrap_err();
        assert!(err.to_string().contains("{k2}"), "{err}");
    }
}
