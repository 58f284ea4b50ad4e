//! `smectite slurm`: start workers through Slurm job arrays.
//!
//! `submit` asks the coordinator how many jobs the campaign has queued, sizes
//! a job array to match (one worker per task, `--slots` jobs per worker) and
//! hands `deploy/slurm/worker-array.sbatch` to `sbatch`. The workers end by
//! themselves once the campaign runs dry (idle timeout), so the allocation is
//! not wasted.

use anyhow::{Context, bail};
use clap::{Args, Subcommand};
use smectite_api::{API_PREFIX, CampaignStatus, CampaignView, ErrorBody};
use std::ffi::OsString;
use std::io::Write;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// The job-array script, built in so `submit` works from any directory.
const WORKER_ARRAY_SCRIPT: &str = include_str!("../../../deploy/slurm/worker-array.sbatch");

/// `smectite slurm`.
#[derive(Debug, Args)]
pub struct SlurmArgs {
    #[command(subcommand)]
    command: SlurmCommand,
}

#[derive(Debug, Subcommand)]
enum SlurmCommand {
    /// Submit a worker job array sized from a campaign's queue.
    Submit(Box<SubmitArgs>),
    /// Print the job-array script that `submit` uses, to adapt and pass back
    /// with `--script`.
    Script,
}

#[derive(Debug, Args)]
struct SubmitArgs {
    /// The campaign whose queue sizes the array.
    #[arg(long)]
    campaign: i64,
    /// The coordinator URL, as the compute nodes reach it.
    #[arg(long, env = "SMECTITE_COORDINATOR", hide_env_values = true)]
    coordinator: String,
    /// PEM file of the CA that signed an HTTPS coordinator's certificate,
    /// trusted here and handed to the workers (a path the compute nodes can
    /// read) [default: $SMECTITE_CONFIG_DIR/ca.pem, else
    /// ~/.config/smectite/ca.pem, if it exists].
    #[arg(long, env = "SMECTITE_CA_CERT", hide_env_values = true)]
    ca_cert: Option<PathBuf>,
    /// File holding the user-scope token, used when SMECTITE_USER_TOKEN is
    /// not set [default: $SMECTITE_CONFIG_DIR/user-token, else
    /// ~/.config/smectite/user-token].
    #[arg(long)]
    token_file: Option<PathBuf>,
    /// Jobs each worker runs at once.
    #[arg(long, default_value_t = 1)]
    slots: u32,
    /// CPUs per array task [default: --slots]; each job gets
    /// cpus-per-task / slots threads.
    #[arg(long)]
    cpus_per_task: Option<u32>,
    /// The largest array to submit.
    #[arg(long, default_value_t = 100)]
    max_tasks: u32,
    /// Seconds without work after which a worker ends its task.
    #[arg(long, default_value_t = 300)]
    idle_timeout: u64,
    /// Slurm time limit per task (sbatch --time).
    #[arg(long)]
    time: Option<String>,
    /// Slurm partition (sbatch --partition).
    #[arg(long)]
    partition: Option<String>,
    /// Directory for the per-task logs (created if missing).
    #[arg(long, default_value = ".")]
    log_dir: PathBuf,
    /// A job-array script to use instead of the built-in one.
    #[arg(long)]
    script: Option<PathBuf>,
    /// Print the sbatch command instead of running it.
    #[arg(long)]
    dry_run: bool,
    /// Further sbatch options, after `--`.
    #[arg(last = true)]
    sbatch_args: Vec<String>,
}

/// Runs `smectite slurm ...`.
pub fn run(args: SlurmArgs) -> anyhow::Result<()> {
    match args.command {
        SlurmCommand::Script => {
            print!("{WORKER_ARRAY_SCRIPT}");
            Ok(())
        }
        SlurmCommand::Submit(submit) => run_submit(*submit),
    }
}

fn run_submit(args: SubmitArgs) -> anyhow::Result<()> {
    let cpus_per_task = args.cpus_per_task.unwrap_or(args.slots);
    validate(&args, cpus_per_task)?;
    let token = user_token(args.token_file.as_deref())?;
    let ca_cert = match &args.ca_cert {
        Some(path) => Some(path.clone()),
        None => config_dir()
            .ok()
            .map(|dir| dir.join("ca.pem"))
            .filter(|p| p.exists()),
    };
    let campaign = fetch_campaign(&args.coordinator, &token, ca_cert.as_deref(), args.campaign)?;
    if campaign.status != CampaignStatus::Running {
        bail!(
            "campaign {} is {}: it has no work for workers",
            campaign.id,
            campaign.status.as_str()
        );
    }
    let Some(tasks) = array_size(campaign.jobs.queued, args.slots, args.max_tasks) else {
        println!(
            "campaign {} has no queued jobs ({} leased): nothing to submit",
            campaign.id, campaign.jobs.leased
        );
        return Ok(());
    };
    let plan = SbatchPlan {
        campaign: campaign.id,
        tasks,
        cpus_per_task,
        time: args.time.clone(),
        partition: args.partition.clone(),
        log_dir: args.log_dir.clone(),
        extra: args.sbatch_args.clone(),
        script: args.script.clone(),
    };
    let env = worker_environment(&args, ca_cert.as_deref())?;
    if args.dry_run {
        println!("{}", plan.describe(&env));
        return Ok(());
    }
    std::fs::create_dir_all(&args.log_dir)
        .with_context(|| format!("--log-dir {}: cannot create it", args.log_dir.display()))?;
    let job_id = sbatch(&plan, &env)?;
    println!(
        "submitted array job {job_id}: {tasks} task(s) x {} slot(s) for campaign {} \
         ({} queued job(s)); logs in {}",
        args.slots,
        campaign.id,
        campaign.jobs.queued,
        args.log_dir.display()
    );
    Ok(())
}

fn validate(args: &SubmitArgs, cpus_per_task: u32) -> anyhow::Result<()> {
    if args.slots == 0 {
        bail!("--slots: expected at least 1");
    }
    if cpus_per_task < args.slots {
        bail!(
            "--cpus-per-task {cpus_per_task}: expected at least --slots ({})",
            args.slots
        );
    }
    if args.max_tasks == 0 {
        bail!("--max-tasks: expected at least 1");
    }
    if args.idle_timeout == 0 {
        bail!("--idle-timeout: expected a positive number of seconds");
    }
    if !(args.coordinator.starts_with("http://") || args.coordinator.starts_with("https://")) {
        bail!(
            "--coordinator {:?}: expected an http:// or https:// URL",
            args.coordinator
        );
    }
    Ok(())
}

/// Array tasks for `queued` jobs at `slots` jobs per task, at most
/// `max_tasks`; `None` when nothing is queued.
fn array_size(queued: i64, slots: u32, max_tasks: u32) -> Option<u32> {
    if queued <= 0 {
        return None;
    }
    let needed = (queued as u64).div_ceil(u64::from(slots.max(1)));
    Some(needed.min(u64::from(max_tasks)) as u32)
}

/// The user-scope token: `SMECTITE_USER_TOKEN`, else the token file.
fn user_token(token_file: Option<&Path>) -> anyhow::Result<String> {
    if let Some(token) = std::env::var("SMECTITE_USER_TOKEN")
        .ok()
        .filter(|t| !t.trim().is_empty())
    {
        return Ok(token.trim().to_string());
    }
    let path = match token_file {
        Some(p) => p.to_path_buf(),
        None => default_token_file()?,
    };
    read_private_token(&path)
}

/// `user-token` in the configuration directory, where
/// `deploy/slurm/coordinator.sh` writes it.
fn default_token_file() -> anyhow::Result<PathBuf> {
    Ok(config_dir()?.join("user-token"))
}

/// `SMECTITE_CONFIG_DIR`, else `~/.config/smectite`: where
/// `deploy/slurm/coordinator.sh` keeps the tokens and the CA certificate.
fn config_dir() -> anyhow::Result<PathBuf> {
    if let Some(dir) = std::env::var_os("SMECTITE_CONFIG_DIR").filter(|d| !d.is_empty()) {
        return Ok(PathBuf::from(dir));
    }
    let home = std::env::var_os("HOME")
        .context("neither SMECTITE_CONFIG_DIR nor HOME is set: pass --token-file")?;
    Ok(PathBuf::from(home).join(".config/smectite"))
}

/// Reads a token from a file that only its owner may read.
fn read_private_token(path: &Path) -> anyhow::Result<String> {
    let meta = std::fs::metadata(path).with_context(|| {
        format!(
            "token file {}: cannot read it (set SMECTITE_USER_TOKEN or pass --token-file)",
            path.display()
        )
    })?;
    let mode = meta.permissions().mode() & 0o777;
    if mode & 0o077 != 0 {
        bail!(
            "token file {}: mode {mode:o} lets others read it, expected 600 (chmod 600 {})",
            path.display(),
            path.display()
        );
    }
    let token = std::fs::read_to_string(path)
        .with_context(|| format!("token file {}: cannot read it", path.display()))?;
    let token = token.trim();
    if token.is_empty() {
        bail!("token file {}: empty, expected a token", path.display());
    }
    Ok(token.to_string())
}

/// `GET /api/v1/campaigns/{id}`.
fn fetch_campaign(
    coordinator: &str,
    token: &str,
    ca_cert: Option<&Path>,
    id: i64,
) -> anyhow::Result<CampaignView> {
    let url = format!(
        "{}{API_PREFIX}/campaigns/{id}",
        coordinator.trim_end_matches('/')
    );
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("cannot start the HTTP client runtime")?;
    runtime.block_on(async {
        let mut builder = reqwest::Client::builder().timeout(std::time::Duration::from_secs(30));
        if let Some(path) = ca_cert {
            builder = smectite_worker::trust_ca_file(builder, path).context("--ca-cert")?;
        }
        let client = builder.build()?;
        let response = client
            .get(&url)
            .bearer_auth(token)
            .send()
            .await
            .with_context(|| format!("GET {url}: no answer from the coordinator"))?;
        let status = response.status();
        if !status.is_success() {
            let body = response.text().await.unwrap_or_default();
            let message = serde_json::from_str::<ErrorBody>(&body)
                .map(|e| e.error)
                .unwrap_or(body);
            bail!("GET {url}: {status}: {message}");
        }
        response
            .json::<CampaignView>()
            .await
            .with_context(|| format!("GET {url}: the reply is not a campaign"))
    })
}

/// Environment handed to sbatch, which exports it to the tasks.
fn worker_environment(
    args: &SubmitArgs,
    ca_cert: Option<&Path>,
) -> anyhow::Result<Vec<(String, OsString)>> {
    let bin = match std::env::var_os("SMECTITE_BIN") {
        Some(bin) => bin,
        None => std::env::current_exe()
            .context("cannot find this executable's path: set SMECTITE_BIN")?
            .into_os_string(),
    };
    let mut env = vec![
        (
            "SMECTITE_COORDINATOR".into(),
            args.coordinator.clone().into(),
        ),
        ("SMECTITE_SLOTS".into(), args.slots.to_string().into()),
        (
            "SMECTITE_IDLE_TIMEOUT".into(),
            args.idle_timeout.to_string().into(),
        ),
        ("SMECTITE_BIN".into(), bin),
    ];
    if let Some(path) = ca_cert {
        // The tasks start in another directory: hand them an absolute path.
        let path =
            std::path::absolute(path).with_context(|| format!("--ca-cert {}", path.display()))?;
        env.push(("SMECTITE_CA_CERT".into(), path.into_os_string()));
    }
    Ok(env)
}

/// What to submit.
#[derive(Debug)]
struct SbatchPlan {
    campaign: i64,
    tasks: u32,
    cpus_per_task: u32,
    time: Option<String>,
    partition: Option<String>,
    log_dir: PathBuf,
    extra: Vec<String>,
    script: Option<PathBuf>,
}

impl SbatchPlan {
    /// sbatch's arguments; without `script` the built-in one comes on stdin.
    fn args(&self) -> Vec<OsString> {
        let mut args: Vec<OsString> = vec![
            "--parsable".into(),
            format!("--job-name=smectite-c{}", self.campaign).into(),
            format!("--array=0-{}", self.tasks - 1).into(),
            format!("--cpus-per-task={}", self.cpus_per_task).into(),
        ];
        let mut output = OsString::from("--output=");
        output.push(self.log_dir.join("smectite-worker-%A_%a.log"));
        args.push(output);
        if let Some(time) = &self.time {
            args.push(format!("--time={time}").into());
        }
        if let Some(partition) = &self.partition {
            args.push(format!("--partition={partition}").into());
        }
        args.extend(self.extra.iter().map(OsString::from));
        if let Some(script) = &self.script {
            args.push(script.clone().into_os_string());
        }
        args
    }

    /// The command as a shell line, for `--dry-run`.
    fn describe(&self, env: &[(String, OsString)]) -> String {
        let mut words: Vec<String> = env
            .iter()
            .map(|(k, v)| format!("{k}={}", v.to_string_lossy()))
            .collect();
        words.push("sbatch".into());
        words.extend(self.args().iter().map(|a| a.to_string_lossy().into_owned()));
        if self.script.is_none() {
            words.push("< worker-array.sbatch".into());
        }
        words.join(" ")
    }
}

/// Runs sbatch and returns the array job id it prints.
fn sbatch(plan: &SbatchPlan, env: &[(String, OsString)]) -> anyhow::Result<String> {
    let mut child = Command::new("sbatch")
        .args(plan.args())
        .envs(env.iter().map(|(k, v)| (k, v)))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .context("cannot run sbatch: is this a Slurm submit host (sbatch in PATH)?")?;
    let mut stdin = child.stdin.take().context("sbatch: no stdin")?;
    if plan.script.is_none() {
        stdin
            .write_all(WORKER_ARRAY_SCRIPT.as_bytes())
            .context("sbatch: cannot send it the job script")?;
    }
    drop(stdin);
    let out = child.wait_with_output().context("sbatch: did not finish")?;
    if !out.status.success() {
        bail!(
            "sbatch failed ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    // --parsable prints "jobid[;cluster]".
    let stdout = String::from_utf8_lossy(&out.stdout);
    let job_id = stdout.trim().split(';').next().unwrap_or_default();
    if job_id.is_empty() {
        bail!("sbatch printed no job id");
    }
    Ok(job_id.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_covers_the_queue_with_whole_tasks() {
        assert_eq!(array_size(0, 1, 100), None);
        assert_eq!(array_size(-1, 1, 100), None);
        assert_eq!(array_size(20, 1, 100), Some(20));
        assert_eq!(array_size(20, 3, 100), Some(7), "7 x 3 slots >= 20 > 6 x 3");
        assert_eq!(array_size(20, 4, 100), Some(5));
        assert_eq!(array_size(1000, 1, 64), Some(64), "capped by --max-tasks");
    }

    fn plan() -> SbatchPlan {
        SbatchPlan {
            campaign: 7,
            tasks: 5,
            cpus_per_task: 4,
            time: Some("01:00:00".into()),
            partition: None,
            log_dir: PathBuf::from("/scratch/logs"),
            extra: vec!["--qos=low".into()],
            script: None,
        }
    }

    #[test]
    fn sbatch_gets_array_cpus_logs_and_extra_options() {
        let args: Vec<String> = plan()
            .args()
            .iter()
            .map(|a| a.to_string_lossy().into_owned())
            .collect();
        assert_eq!(
            args,
            [
                "--parsable",
                "--job-name=smectite-c7",
                "--array=0-4",
                "--cpus-per-task=4",
                "--output=/scratch/logs/smectite-worker-%A_%a.log",
                "--time=01:00:00",
                "--qos=low",
            ]
        );
    }

    #[test]
    fn a_given_script_comes_last() {
        let mut p = plan();
        p.script = Some(PathBuf::from("my.sbatch"));
        let args = p.args();
        assert_eq!(
            args.last().map(|a| a.to_string_lossy()),
            Some("my.sbatch".into())
        );
        assert!(!p.describe(&[]).contains("< worker-array.sbatch"));
    }

    /// A loopback HTTP server answering one request: `GET /api/v1/campaigns/3`
    /// with `Bearer good` gets `campaign`, anything else a 401 error body.
    fn one_request_server(campaign: serde_json::Value) -> String {
        use std::io::BufRead;
        let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        let url = format!("http://{}/", listener.local_addr().unwrap());
        std::thread::spawn(move || {
            let (mut stream, _) = listener.accept().unwrap();
            let mut reader = std::io::BufReader::new(stream.try_clone().unwrap());
            let mut head = String::new();
            loop {
                let mut line = String::new();
                reader.read_line(&mut line).unwrap();
                if line.trim().is_empty() {
                    break;
                }
                head.push_str(&line.to_ascii_lowercase());
            }
            let allowed = head.starts_with("get /api/v1/campaigns/3 ")
                && head.contains("authorization: bearer good");
            let (status, body) = if allowed {
                ("200 OK", campaign.to_string())
            } else {
                (
                    "401 Unauthorized",
                    r#"{"error":"authorization: expected a user-scope bearer token"}"#.into(),
                )
            };
            write!(
                stream,
                "HTTP/1.1 {status}\r\ncontent-type: application/json\r\n\
                 content-length: {}\r\nconnection: close\r\n\r\n{body}",
                body.len()
            )
            .unwrap();
        });
        url
    }

    fn campaign_json() -> serde_json::Value {
        let counts =
            |queued| serde_json::json!({"queued": queued, "leased": 2, "done": 0, "failed": 0});
        serde_json::json!({
            "id": 3, "name": "c", "status": "running", "iteration": 0,
            "jobs": counts(12), "jobs_total": counts(12),
            "stop_reason": null, "eta_s": null, "created_at": 0.0,
            "spec": {
                "name": "c", "model": {"kind": "synthetic"},
                "parameters": [{"name": "k1", "lo": 100.0, "hi": 5000.0}],
                "target": {"x": [1.0], "y": [0.5]}, "seed": 1
            }
        })
    }

    #[test]
    fn the_campaign_is_read_with_the_user_token() {
        let url = one_request_server(campaign_json());
        let campaign = fetch_campaign(&url, "good", None, 3).unwrap();
        assert_eq!((campaign.id, campaign.jobs.queued), (3, 12));
        assert_eq!(array_size(campaign.jobs.queued, 4, 100), Some(3));
    }

    #[test]
    fn a_refused_request_reports_the_coordinators_message() {
        let url = one_request_server(campaign_json());
        let err = fetch_campaign(&url, "bad", None, 3)
            .unwrap_err()
            .to_string();
        assert!(err.contains("401"), "{err}");
        assert!(err.contains("expected a user-scope bearer token"), "{err}");
    }

    #[test]
    fn tokens_readable_by_others_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("user-token");
        std::fs::write(&path, "secret\n").unwrap();
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o644)).unwrap();
        let err = read_private_token(&path).unwrap_err().to_string();
        assert!(err.contains("mode 644"), "{err}");
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o600)).unwrap();
        assert_eq!(read_private_token(&path).unwrap(), "secret");
    }

    #[test]
    fn the_built_in_script_starts_a_worker() {
        assert!(WORKER_ARRAY_SCRIPT.starts_with("#!/usr/bin/env bash"));
        assert!(WORKER_ARRAY_SCRIPT.contains("worker \\"));
        assert!(WORKER_ARRAY_SCRIPT.contains("SLURM_CPUS_PER_TASK"));
    }
}
