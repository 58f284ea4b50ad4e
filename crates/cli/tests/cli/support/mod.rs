//! Harness of the process-level service tests: the real `smectite` binary
//! started as coordinator and workers on 127.0.0.1, each in a temporary
//! directory; every child is killed when its handle drops, so a failed
//! assertion leaves no process behind.

use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use serde_json::{Value, json};

pub const USER_TOKEN: &str = "user-token-for-tests";
pub const WORKER_TOKEN: &str = "worker-token-for-tests";

/// The binary under test.
pub fn smectite() -> Command {
    Command::new(env!("CARGO_BIN_EXE_smectite"))
}

/// A port free at the time of the call (the coordinator is restarted on the
/// same one, so it is chosen here rather than by the server).
pub fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free loopback port")
}

/// Poll `check` every 50 ms until it returns `Some`, or panic naming `what`.
pub fn wait_for<T>(what: &str, timeout: Duration, mut check: impl FnMut() -> Option<T>) -> T {
    let start = Instant::now();
    loop {
        if let Some(v) = check() {
            return v;
        }
        assert!(
            start.elapsed() < timeout,
            "timed out after {timeout:?} waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// A child process killed (SIGKILL) and reaped on drop.
pub struct Proc {
    pub child: Child,
    pub log: PathBuf,
}

impl Proc {
    /// Start `cmd` with stderr to `log` and stdout to `stdout` (or nowhere).
    pub fn spawn(mut cmd: Command, log: PathBuf, stdout: Option<PathBuf>) -> Self {
        let err = std::fs::File::create(&log).expect("log file");
        cmd.stdin(Stdio::null()).stderr(err);
        match stdout {
            Some(p) => cmd.stdout(std::fs::File::create(p).expect("stdout file")),
            None => cmd.stdout(Stdio::null()),
        };
        let child = cmd.spawn().expect("start smectite");
        Self { child, log }
    }

    /// Send a signal (SIGTERM, SIGKILL) to the process.
    pub fn signal(&self, sig: libc::c_int) {
        let pid = libc::pid_t::try_from(self.child.id()).expect("pid");
        // SAFETY: kill(2) has no memory-safety preconditions.
        unsafe {
            libc::kill(pid, sig);
        }
    }

    /// Wait for the exit, at most `timeout`.
    pub fn wait(&mut self, timeout: Duration) -> Option<ExitStatus> {
        let start = Instant::now();
        loop {
            if let Some(status) = self.child.try_wait().expect("try_wait") {
                return Some(status);
            }
            if start.elapsed() > timeout {
                return None;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// The process's log (stderr), for failure messages.
    pub fn log_text(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A coordinator (`smectite serve`) on a fixed port and database.
pub struct Server {
    pub proc: Proc,
    pub port: u16,
    pub db: PathBuf,
}

impl Server {
    /// Start (or restart) a coordinator on `port` with the database in `dir`,
    /// and wait until /healthz answers.
    pub fn start(dir: &Path, port: u16) -> Self {
        Self::start_with(dir, port, &[])
    }

    /// As [`Server::start`], with extra `serve` options.
    pub fn start_with(dir: &Path, port: u16, extra: &[&str]) -> Self {
        let db = dir.join("campaigns.sqlite");
        let mut cmd = smectite();
        cmd.args(["serve", "--db"])
            .arg(&db)
            .args(["--listen", &format!("127.0.0.1:{port}")])
            .args(extra)
            .env("SMECTITE_USER_TOKEN", USER_TOKEN)
            .env("SMECTITE_WORKER_TOKEN", WORKER_TOKEN)
            .env("RUST_LOG", "warn");
        let n = std::fs::read_dir(dir).map(|d| d.count()).unwrap_or(0);
        let proc = Proc::spawn(cmd, dir.join(format!("serve-{n}.log")), None);
        let server = Self { proc, port, db };
        let api = server.api();
        wait_for(
            "the coordinator's /healthz",
            Duration::from_secs(30),
            || api.get_raw("/healthz").ok().filter(|(s, _)| *s == 200),
        );
        server
    }

    pub fn url(&self) -> String {
        format!("http://127.0.0.1:{}", self.port)
    }

    pub fn api(&self) -> Api {
        Api::new(&self.url(), USER_TOKEN)
    }
}

/// Settings of a worker process.
pub struct WorkerOpts {
    pub slots: usize,
    pub idle_timeout_s: f64,
    pub on_sigterm: &'static str,
    /// Programs passed as `--allow-command` (none by default).
    pub allow_command: Vec<String>,
}

impl Default for WorkerOpts {
    fn default() -> Self {
        Self {
            slots: 2,
            idle_timeout_s: 60.0,
            on_sigterm: "release",
            allow_command: Vec::new(),
        }
    }
}

impl WorkerOpts {
    /// The defaults, allowing the program of `spec`'s `command` model.
    pub fn allowing(spec: &Value) -> Self {
        let program = spec["model"]["program"]
            .as_str()
            .expect("a command model's program");
        Self {
            allow_command: vec![program.to_string()],
            ..Self::default()
        }
    }
}

/// A worker process (`smectite worker`).
pub struct Worker {
    pub proc: Proc,
    pub stdout: PathBuf,
}

impl Worker {
    /// Start a worker of `url`; short poll and backoff so tests move quickly.
    pub fn start(url: &str, dir: &Path, name: &str, opts: &WorkerOpts) -> Self {
        let mut cmd = smectite();
        cmd.args(["worker", "--coordinator", url, "--name", name])
            .args(["--slots", &opts.slots.to_string()])
            .args(["--idle-timeout", &opts.idle_timeout_s.to_string()])
            .args(["--on-sigterm", opts.on_sigterm])
            .args([
                "--poll-interval",
                "0.1",
                "--backoff-cap",
                "0.5",
                "--request-timeout",
                "5",
            ])
            .args(["--seed", "1"])
            .args(
                opts.allow_command
                    .iter()
                    .flat_map(|p| ["--allow-command", p]),
            )
            .env("SMECTITE_WORKER_TOKEN", WORKER_TOKEN)
            .env("RUST_LOG", "info");
        let stdout = dir.join(format!("{name}.out"));
        let proc = Proc::spawn(cmd, dir.join(format!("{name}.log")), Some(stdout.clone()));
        Self { proc, stdout }
    }

    /// The JSON summary the worker printed on exit.
    pub fn summary(&self) -> Value {
        let text = std::fs::read_to_string(&self.stdout).unwrap_or_default();
        serde_json::from_str(text.trim()).unwrap_or_else(|e| {
            panic!(
                "worker summary {text:?}: {e}\nlog:\n{}",
                self.proc.log_text()
            )
        })
    }

    /// SIGTERM, then expect a clean exit within `timeout`.
    pub fn terminate(&mut self, timeout: Duration) -> Value {
        self.proc.signal(libc::SIGTERM);
        let status = self
            .proc
            .wait(timeout)
            .expect("the worker exits after SIGTERM");
        assert!(
            status.success(),
            "worker exit {status}; log:\n{}",
            self.proc.log_text()
        );
        self.summary()
    }
}

/// A blocking client of the REST API with a bearer token.
pub struct Api {
    http: reqwest::blocking::Client,
    base: String,
    token: String,
}

impl Api {
    pub fn new(base: &str, token: &str) -> Self {
        let http = reqwest::blocking::Client::builder()
            .timeout(Duration::from_secs(30))
            .build()
            .expect("client");
        Self::with_client(http, base, token)
    }

    /// A client of `base` through a given HTTP client (e.g. one trusting a test CA).
    pub fn with_client(http: reqwest::blocking::Client, base: &str, token: &str) -> Self {
        Self {
            http,
            base: base.to_string(),
            token: token.to_string(),
        }
    }

    /// GET `path`: (status, body text).
    pub fn get_raw(&self, path: &str) -> reqwest::Result<(u16, String)> {
        let r = self
            .http
            .get(format!("{}{path}", self.base))
            .bearer_auth(&self.token)
            .send()?;
        Ok((r.status().as_u16(), r.text()?))
    }

    /// POST a raw body: (status, body text).
    pub fn post_raw(&self, path: &str, body: impl Into<reqwest::blocking::Body>) -> (u16, String) {
        let r = self
            .http
            .post(format!("{}{path}", self.base))
            .bearer_auth(&self.token)
            .header("content-type", "application/json")
            .body(body)
            .send()
            .expect("POST");
        (r.status().as_u16(), r.text().expect("body"))
    }

    /// POST headers announcing a `content_length`-byte body with
    /// `Expect: 100-continue`, and send the body only if the server asks for
    /// it: (status, body text). A server that refuses by the header answers
    /// before any body byte is sent, so the answer cannot be lost to a reset
    /// of a connection still being written to.
    pub fn post_announcing(&self, path: &str, content_length: usize) -> (u16, String) {
        use std::io::{BufRead, BufReader, Read, Write};
        let addr = self.base.trim_start_matches("http://");
        let mut stream = std::net::TcpStream::connect(addr).expect("connect");
        stream
            .set_read_timeout(Some(Duration::from_secs(30)))
            .expect("read timeout");
        write!(
            stream,
            "POST {path} HTTP/1.1\r\nHost: {addr}\r\nAuthorization: Bearer {}\r\n\
             Content-Type: application/json\r\nContent-Length: {content_length}\r\n\
             Expect: 100-continue\r\nConnection: close\r\n\r\n",
            self.token
        )
        .expect("write headers");
        let mut reader = BufReader::new(stream);
        let mut status_line = String::new();
        reader.read_line(&mut status_line).expect("status line");
        let status: u16 = status_line
            .split_whitespace()
            .nth(1)
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| panic!("status line {status_line:?}"));
        assert_ne!(
            status, 100,
            "the server asked for a body it should refuse by its length"
        );
        let mut length = 0;
        loop {
            let mut line = String::new();
            reader.read_line(&mut line).expect("header line");
            if line.trim().is_empty() {
                break;
            }
            if let Some((name, value)) = line.split_once(':')
                && name.eq_ignore_ascii_case("content-length")
            {
                length = value.trim().parse().expect("content-length");
            }
        }
        let mut body = vec![0; length];
        reader.read_exact(&mut body).expect("body");
        (status, String::from_utf8(body).expect("UTF-8 body"))
    }

    /// GET JSON, expecting 200.
    pub fn get(&self, path: &str) -> Value {
        let (status, text) = self.get_raw(path).expect("GET");
        assert_eq!(status, 200, "GET {path}: {text}");
        serde_json::from_str(&text).expect("JSON")
    }

    /// POST JSON, expecting a 2xx.
    pub fn post(&self, path: &str, body: &Value) -> Value {
        let (status, text) = self.post_raw(path, body.to_string());
        assert!((200..300).contains(&status), "POST {path}: {status} {text}");
        serde_json::from_str(&text).expect("JSON")
    }

    /// Submits a campaign, expecting it accepted; returns its id.
    pub fn submit(&self, spec: &Value) -> i64 {
        self.post("/api/v1/campaigns", spec)["id"]
            .as_i64()
            .expect("a campaign id")
    }

    /// A campaign's status.
    pub fn campaign(&self, id: i64) -> Value {
        self.get(&format!("/api/v1/campaigns/{id}"))
    }

    /// The samples of one iteration of a campaign, in index order.
    pub fn samples(&self, id: i64, iteration: usize) -> Vec<Value> {
        let samples = self.get(&format!(
            "/api/v1/campaigns/{id}/iterations/{iteration}/samples"
        ));
        samples.as_array().expect("a samples array").clone()
    }
}

/// The synthetic benchmark's target (the calib crate's copy of shared/data/synthetic),
/// stress in Pa.
pub fn synthetic_target() -> (Vec<f64>, Vec<f64>) {
    let text = include_str!("../../../../calib/data/synthetic/synthetic_target.csv");
    text.lines()
        .skip(1)
        .map(|l| {
            let (s, e) = l.split_once(',').expect("two columns");
            (s.parse::<f64>().unwrap() * 1e3, e.parse::<f64>().unwrap())
        })
        .unzip()
}

/// A campaign on the synthetic model over the benchmark's search box.
pub fn synthetic_campaign(
    samples: usize,
    iterations: usize,
    seed: u64,
    lease_seconds: f64,
) -> Value {
    let (x, y) = synthetic_target();
    json!({
        "name": "synthetic",
        "model": {"kind": "synthetic"},
        "parameters": [
            {"name": "k1", "lo": 100.0, "hi": 5000.0, "scale": "linear"},
            {"name": "rk_c", "lo": 1e-3, "hi": 1.0, "scale": "log"},
            {"name": "rk_t", "lo": 0.0, "hi": 1.0, "scale": "linear"},
            {"name": "mu", "lo": 0.0, "hi": 1.0, "scale": "linear"}
        ],
        "fixed": {"D_s": 4.0},
        "target": {"x": x, "y": y},
        "filter": {"samples_per_iteration": samples, "max_iterations": iterations},
        "seed": seed,
        "lease_seconds": lease_seconds
    })
}

/// A `command` model: a script (written into `dir`) that sleeps `sleep_s`,
/// then writes the line e = 1 - k ln(sigma / 1e5) at three stresses: a
/// one-parameter model whose best k is known from the target. With
/// `fail_above`, a k above it makes the script print why on stderr and exit 3.
pub fn sleepy_line_model(dir: &Path, sleep_s: f64, fail_above: Option<f64>) -> Value {
    use std::os::unix::fs::PermissionsExt;
    let limit = fail_above.unwrap_or(f64::MAX);
    let body = format!(
        "#!/bin/sh\n# usage: line-model.sh K OUT\nsleep {sleep_s}\n\
         awk -v k=\"$1\" 'BEGIN {{ \
         if (k > {limit:e}) {{ print \"k = \" k \" is above {limit:e}\" > \"/dev/stderr\"; exit 3 }} \
         print \"sigma_zz_pa,e\"; \
         for (i = 1; i <= 3; i++) {{ s = 1e5 * 2 ^ i; print s \",\" 1 - k * log(s / 1e5) }} }}' > \"$2\"\n"
    );
    let script = dir.join(format!("line-model-{}.sh", limit.to_bits()));
    std::fs::write(&script, body).expect("write the model script");
    std::fs::set_permissions(&script, std::fs::Permissions::from_mode(0o755)).unwrap();
    json!({
        "kind": "command",
        "program": script,
        "args": ["{k}", "{out}"],
        "timeout_s": 60,
        "x_column": "sigma_zz_pa",
        "y_column": "e"
    })
}

/// A campaign on [`sleepy_line_model`] with true k = 0.05.
pub fn line_campaign(
    dir: &Path,
    samples: usize,
    iterations: usize,
    sleep_s: f64,
    lease_seconds: f64,
) -> Value {
    let x: Vec<f64> = (1..=3).map(|i| 1e5 * 2f64.powi(i)).collect();
    let y: Vec<f64> = x.iter().map(|s| 1.0 - 0.05 * (s / 1e5).ln()).collect();
    json!({
        "name": "line",
        "model": sleepy_line_model(dir, sleep_s, None),
        "parameters": [{"name": "k", "lo": 0.0, "hi": 0.2}],
        "target": {"x": x, "y": y},
        "filter": {"samples_per_iteration": samples, "max_iterations": iterations},
        "seed": 5,
        "lease_seconds": lease_seconds
    })
}

/// The campaign's status, once it is no longer running.
pub fn wait_finished(api: &Api, id: i64, timeout: Duration) -> Value {
    wait_for(&format!("campaign {id} to finish"), timeout, || {
        let c = api.campaign(id);
        (c["status"] != "running").then_some(c)
    })
}

/// Waits until exactly `n` of the campaign's jobs are leased.
pub fn wait_leased(api: &Api, id: i64, n: u64, timeout: Duration) {
    wait_for(
        &format!("{n} jobs of campaign {id} leased"),
        timeout,
        || (api.campaign(id)["jobs"]["leased"].as_u64() == Some(n)).then_some(()),
    )
}

/// A worker-token client that registered itself as `name`, and its worker
/// id: its requests carry the worker secret, so they reach the checks behind it.
pub fn registered_worker(server: &Server, name: &str) -> (Api, i64) {
    let reg = Api::new(&server.url(), WORKER_TOKEN).post(
        "/api/v1/workers",
        &json!({"name": name, "host": "h", "slots": 1}),
    );
    let id = reg["worker_id"].as_i64().expect("a worker id");
    let secret = reg["worker_secret"].as_str().expect("a worker secret");
    let mut headers = reqwest::header::HeaderMap::new();
    headers.insert(
        smectite_api::WORKER_SECRET_HEADER,
        secret.parse().expect("a header value"),
    );
    let http = reqwest::blocking::Client::builder()
        .default_headers(headers)
        .timeout(Duration::from_secs(30))
        .build()
        .unwrap();
    (Api::with_client(http, &server.url(), WORKER_TOKEN), id)
}

/// `n` workers of `server` with the settings `opts`, named w0, w1, ...
pub fn start_workers(server: &Server, dir: &Path, n: usize, opts: &WorkerOpts) -> Vec<Worker> {
    (0..n)
        .map(|i| Worker::start(&server.url(), dir, &format!("w{i}"), opts))
        .collect()
}

/// Asserts that the counter `field` of every one of `values` (samples, worker
/// summaries) is `expected`, saying `why`.
pub fn assert_each_counter(values: &[Value], field: &str, expected: u64, why: &str) {
    for s in values {
        assert_eq!(s[field].as_u64(), Some(expected), "{why}: {s}");
    }
}

/// Replays a finished campaign through the filter library on the curves the
/// coordinator stored, and checks every iteration: the proposals equal the
/// stored parameter sets and the posterior equals the stored one. Returns the
/// number of iterations checked.
pub fn check_replay(api: &Api, id: i64, spec: &Value) -> usize {
    use smectite_calib::{FilterSettings, Next, Parameter, Scale, SimCurve, Target};

    let params: Vec<Parameter> = spec["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| Parameter {
            name: p["name"].as_str().unwrap().to_string(),
            lo: p["lo"].as_f64().unwrap(),
            hi: p["hi"].as_f64().unwrap(),
            scale: if p["scale"] == "log" {
                Scale::Log
            } else {
                Scale::Linear
            },
        })
        .collect();
    let settings = FilterSettings {
        samples_per_iteration: spec["filter"]["samples_per_iteration"].as_u64().unwrap() as usize,
        max_iterations: spec["filter"]["max_iterations"].as_u64().unwrap() as usize,
        seed: spec["seed"].as_u64().unwrap(),
        ..FilterSettings::default()
    };
    let floats = |v: &Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let target = Target {
        x: floats(&spec["target"]["x"]),
        y: floats(&spec["target"]["y"]),
        y_err: None,
    };
    // Values crossed JSON and SQLite several times; serde_json's default float
    // parsing can be 1 ulp off, and the filter is continuous in its inputs,
    // so equality is asserted to 1e-9 relative (far below any posterior width).
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-300);
    let assert_all_close = |what: &str, a: &[f64], b: &[f64]| {
        assert_eq!(a.len(), b.len(), "{what}: lengths");
        for (i, (x, y)) in a.iter().zip(b).enumerate() {
            assert!(close(*x, *y), "{what}[{i}]: replay {x} vs stored {y}");
        }
    };

    let iterations = api.get(&format!("/api/v1/campaigns/{id}/iterations"));
    let iterations = iterations.as_array().expect("iterations array");
    let (mut state, mut proposals) =
        smectite_calib::start(&params, &settings, &target).expect("start");
    for (n, it) in iterations.iter().enumerate() {
        let samples = api.samples(id, n);
        assert_eq!(
            samples.len(),
            proposals.len(),
            "iteration {n}: one job per proposal"
        );
        let mut results = Vec::new();
        for (i, s) in samples.iter().enumerate() {
            assert_eq!(
                s["index"].as_u64(),
                Some(i as u64),
                "samples in index order"
            );
            let stored: Vec<f64> = params
                .iter()
                .map(|p| s["parameters"][&p.name].as_f64().unwrap())
                .collect();
            assert_all_close(
                &format!("iteration {n} sample {i} parameters"),
                &proposals[i],
                &stored,
            );
            results.push(match s["state"].as_str() {
                Some("done") => {
                    let c = api.get(&format!("/api/v1/jobs/{}/curve", s["job_id"]));
                    Some(SimCurve {
                        x: floats(&c["x"]),
                        y: floats(&c["y"]),
                    })
                }
                Some("failed") => None,
                other => panic!("iteration {n} sample {i} still {other:?}"),
            });
        }
        let outcome = smectite_calib::next_iteration(&state, &results).expect("next_iteration");
        let stored = &it["posterior"];
        let p = &outcome.posterior;
        assert_all_close(
            &format!("iteration {n} posterior mean"),
            &p.mean,
            &floats(&stored["mean"]),
        );
        assert_all_close(
            &format!("iteration {n} posterior std"),
            &p.std,
            &floats(&stored["std"]),
        );
        assert_all_close(
            &format!("iteration {n} most probable"),
            &p.most_probable,
            &floats(&stored["most_probable"]),
        );
        assert!(
            close(p.ess, stored["ess"].as_f64().unwrap()),
            "iteration {n} ess"
        );
        assert!(
            close(p.sigma, stored["sigma"].as_f64().unwrap()),
            "iteration {n} sigma"
        );
        for (r, row) in p.covariance.iter().enumerate() {
            assert_all_close(
                &format!("iteration {n} covariance row {r}"),
                row,
                &floats(&stored["covariance"][r]),
            );
        }
        state = outcome.state;
        match outcome.next {
            Next::Proposals(next) => proposals = next,
            Next::Stop(_) => {
                assert_eq!(
                    n + 1,
                    iterations.len(),
                    "the filter stopped where the campaign did"
                );
                let posterior = api.get(&format!("/api/v1/campaigns/{id}/posterior"));
                assert_all_close("final posterior mean", &p.mean, &floats(&posterior["mean"]));
                return n + 1;
            }
        }
    }
    panic!("the campaign stopped before the filter did");
}
