//! Running an external program under a deadline: its environment is exactly
//! the one given (nothing inherited), its stderr is kept (the tail, scrubbed of
//! the worker's secrets, for error messages), and on timeout or cancellation
//! its whole process group is killed, so a shell wrapper cannot leave the real
//! simulator running.

use std::io::Read;
use std::os::unix::process::CommandExt;
use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::thread;
use std::time::{Duration, Instant};

use thiserror::Error;
use tokio_util::sync::CancellationToken;

use crate::secrets::Secrets;

/// How much of the end of stderr is kept for the error message: with the
/// message around it, within the worker's cap on posted errors
/// ([`crate::secrets::MAX_ERROR_BYTES`]).
const STDERR_TAIL_BYTES: usize = 3 * 1024;

/// How often the child is polled for exit, timeout and cancellation.
const POLL: Duration = Duration::from_millis(10);

/// Why a program did not complete successfully.
#[derive(Debug, Error)]
pub enum ProcessError {
    /// The program could not be started at all.
    #[error("could not start {program:?}: {source}")]
    Spawn {
        /// The program as configured.
        program: String,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The deadline passed; the process group was killed.
    #[error("timed out after {seconds} s and was killed; stderr: {stderr}")]
    Timeout {
        /// The configured timeout.
        seconds: f64,
        /// The tail of the program's stderr.
        stderr: String,
    },
    /// The program exited unsuccessfully.
    #[error("exited with {status}; stderr: {stderr}")]
    Failed {
        /// Exit code or signal.
        status: ExitStatus,
        /// The tail of the program's stderr.
        stderr: String,
    },
    /// The worker asked the program to stop (shutdown or a lost lease).
    #[error("cancelled")]
    Cancelled,
}

/// A successful run: the tail of what the program printed on stderr.
#[derive(Debug)]
pub struct Finished {
    /// The tail of stderr (often progress output or warnings).
    pub stderr: String,
}

/// Kill the process group led by `child` (it was started as a group leader).
fn kill_group(child: &Child) {
    let Ok(pgid) = libc::pid_t::try_from(child.id()) else {
        return;
    };
    // SAFETY: kill(2) with a negative pid signals that process group; it has
    // no memory-safety preconditions. ESRCH (group already gone) is harmless.
    unsafe {
        libc::kill(-pgid, libc::SIGKILL);
    }
}

/// Collect the tail of a pipe on a thread, so a chatty program never blocks
/// on a full pipe; the tail is scrubbed of `secrets`.
fn tail_reader(
    mut pipe: impl Read + Send + 'static,
    secrets: Secrets,
) -> thread::JoinHandle<String> {
    thread::spawn(move || {
        let mut tail = Vec::new();
        let mut cut = false;
        let mut buf = [0u8; 4096];
        while let Ok(n) = pipe.read(&mut buf) {
            if n == 0 {
                break;
            }
            tail.extend_from_slice(&buf[..n]);
            if tail.len() > 2 * STDERR_TAIL_BYTES {
                tail.drain(..tail.len() - STDERR_TAIL_BYTES);
                cut = true;
            }
        }
        let start = tail.len().saturating_sub(STDERR_TAIL_BYTES);
        let text = String::from_utf8_lossy(&tail[start..]);
        secrets
            .scrub_tail(&text, cut || start > 0)
            .trim()
            .to_string()
    })
}

/// Run `program args` in `dir` with exactly the environment `env`, and wait
/// for it, at most `timeout`. `secrets` are scrubbed from its stderr.
pub fn run(
    program: &str,
    args: &[String],
    dir: &Path,
    env: &[(&str, String)],
    secrets: &Secrets,
    timeout: Duration,
    cancel: &CancellationToken,
) -> Result<Finished, ProcessError> {
    let mut command = Command::new(program);
    #[cfg(target_os = "linux")]
    // SAFETY: the closure runs between fork and exec and only calls prctl(2),
    // which is async-signal-safe. It makes the kernel kill the program if the
    // worker dies (SIGKILL, node failure), so no simulation outlives its lease.
    unsafe {
        command.pre_exec(|| {
            libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL);
            Ok(())
        });
    }
    let mut child = command
        .args(args)
        .current_dir(dir)
        .env_clear()
        .envs(env.iter().map(|(k, v)| (k, v)))
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .process_group(0)
        .spawn()
        .map_err(|source| ProcessError::Spawn {
            program: program.to_string(),
            source,
        })?;
    let stderr = tail_reader(
        child.stderr.take().expect("stderr was piped"),
        secrets.clone(),
    );
    let started = Instant::now();
    let outcome = loop {
        match child.try_wait() {
            Ok(Some(status)) if killed_by_shutdown(&status, cancel) => {
                break Err(Some(ProcessError::Cancelled));
            }
            Ok(Some(status)) => break Ok(status),
            Ok(None) => {}
            Err(_) => break Err(None),
        }
        if cancel.is_cancelled() {
            break Err(Some(ProcessError::Cancelled));
        }
        if started.elapsed() >= timeout {
            break Err(None);
        }
        thread::sleep(POLL);
    };
    // Also reaps helpers left behind by a program that exited on its own,
    // which would otherwise hold the stderr pipe open.
    kill_group(&child);
    let _ = child.wait();
    let stderr = stderr.join().unwrap_or_default();
    match outcome {
        Ok(status) if status.success() => Ok(Finished { stderr }),
        Ok(status) => Err(ProcessError::Failed { status, stderr }),
        Err(Some(cancelled)) => Err(cancelled),
        Err(None) => Err(ProcessError::Timeout {
            seconds: timeout.as_secs_f64(),
            stderr,
        }),
    }
}

/// A scheduler's SIGTERM (scancel, preemption) reaches the program and the
/// worker at once: a run killed by a signal while the worker is shutting down
/// was cancelled, not a failed simulation. Waits briefly for the worker's own
/// signal handler to raise the cancellation.
fn killed_by_shutdown(status: &ExitStatus, cancel: &CancellationToken) -> bool {
    use std::os::unix::process::ExitStatusExt;
    if status.signal().is_none() {
        return false;
    }
    let grace = Instant::now();
    while !cancel.is_cancelled() && grace.elapsed() < Duration::from_secs(2) {
        thread::sleep(POLL);
    }
    cancel.is_cancelled()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sh(
        script: &str,
        timeout: Duration,
        cancel: &CancellationToken,
    ) -> Result<Finished, ProcessError> {
        let dir = tempfile::tempdir().unwrap();
        let path = std::env::var("PATH").unwrap_or_default();
        run(
            "sh",
            &["-c".to_string(), script.to_string()],
            dir.path(),
            &[("PATH", path), ("JOB_VAR", "given".to_string())],
            &Secrets::new([SECRET]),
            timeout,
            cancel,
        )
    }

    const SECRET: &str = "s3cret-of-the-worker";

    #[test]
    fn success_keeps_stderr() {
        let out = sh(
            "echo progress >&2; exit 0",
            Duration::from_secs(10),
            &CancellationToken::new(),
        )
        .unwrap();
        assert_eq!(out.stderr, "progress");
    }

    #[test]
    fn non_zero_exit_is_a_failure_with_stderr() {
        let err = sh(
            "echo 'bad k1' >&2; exit 3",
            Duration::from_secs(10),
            &CancellationToken::new(),
        )
        .unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err, ProcessError::Failed { .. }), "{msg}");
        assert!(
            msg.contains("exit status: 3") && msg.contains("bad k1"),
            "{msg}"
        );
    }

    #[test]
    fn timeout_kills_the_whole_group() {
        let dir = tempfile::tempdir().unwrap();
        let marker = dir.path().join("survived");
        // The grandchild would write the marker after 1 s if it survived the kill.
        let script = format!(
            "echo started >&2; (sleep 1; touch {}) & sleep 30",
            marker.display()
        );
        let t0 = Instant::now();
        let err = sh(
            &script,
            Duration::from_millis(300),
            &CancellationToken::new(),
        )
        .unwrap_err();
        assert!(
            t0.elapsed() < Duration::from_secs(10),
            "the wait ended with the kill"
        );
        match err {
            ProcessError::Timeout { stderr, .. } => assert_eq!(stderr, "started"),
            other => panic!("expected a timeout, got {other}"),
        }
        thread::sleep(Duration::from_millis(1500));
        assert!(
            !marker.exists(),
            "the backgrounded grandchild was killed too"
        );
    }

    #[test]
    fn cancellation_stops_the_program() {
        let cancel = CancellationToken::new();
        let trigger = cancel.clone();
        let canceller = thread::spawn(move || {
            thread::sleep(Duration::from_millis(100));
            trigger.cancel();
        });
        let err = sh("sleep 30", Duration::from_secs(60), &cancel).unwrap_err();
        canceller.join().unwrap();
        assert!(matches!(err, ProcessError::Cancelled), "{err}");
    }

    #[test]
    fn missing_program_is_a_spawn_error_naming_it() {
        let dir = tempfile::tempdir().unwrap();
        let err = run(
            "/no/such/simulator",
            &[],
            dir.path(),
            &[],
            &Secrets::default(),
            Duration::from_secs(1),
            &CancellationToken::new(),
        )
        .unwrap_err();
        assert!(err.to_string().contains("/no/such/simulator"), "{err}");
    }

    #[test]
    fn the_program_sees_only_the_given_environment() {
        let out = sh(
            "env >&2",
            Duration::from_secs(10),
            &CancellationToken::new(),
        )
        .unwrap();
        let names: Vec<&str> = out
            .stderr
            .lines()
            .filter_map(|l| l.split_once('=').map(|(k, _)| k))
            .collect();
        assert!(names.contains(&"JOB_VAR"), "{names:?}");
        // Besides what was given, only what the shell itself sets.
        let shell_own = ["PWD", "OLDPWD", "SHLVL", "_"];
        for name in &names {
            assert!(
                ["PATH", "JOB_VAR"].contains(name) || shell_own.contains(name),
                "{name} reached the program from the worker's environment"
            );
        }
    }

    #[test]
    fn secrets_printed_on_stderr_are_redacted() {
        let err = sh(
            &format!("echo 'token={SECRET}' >&2; exit 1"),
            Duration::from_secs(10),
            &CancellationToken::new(),
        )
        .unwrap_err();
        let msg = err.to_string();
        assert!(
            !msg.contains(SECRET) && msg.contains("token=[redacted]"),
            "{msg}"
        );
    }

    #[test]
    fn stderr_tail_is_bounded() {
        // 100 kB of output: far more than the pipe buffer and the tail size.
        let out = sh(
            "head -c 100000 /dev/zero | tr '\\0' x >&2",
            Duration::from_secs(10),
            &CancellationToken::new(),
        )
        .unwrap();
        assert_eq!(out.stderr.len(), STDERR_TAIL_BYTES);
    }
}
