//! HTTPS between the coordinator, its workers and the CLI, with a CA made
//! here, and the bind rules: plain HTTP off loopback only when asked for,
//! `--insecure-dev` on loopback only.

use crate::support;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use rcgen::{BasicConstraints, CertificateParams, CertifiedIssuer, IsCa, KeyPair, KeyUsagePurpose};
use support::*;

/// PEM files of a test CA and of a server certificate it signed for
/// `localhost` and 127.0.0.1.
struct Pki {
    ca: PathBuf,
    cert: PathBuf,
    key: PathBuf,
}

fn ca_issuer(name: &str) -> CertifiedIssuer<'static, KeyPair> {
    let mut params = CertificateParams::new(Vec::<String>::new()).unwrap();
    params
        .distinguished_name
        .push(rcgen::DnType::CommonName, name);
    params.is_ca = IsCa::Ca(BasicConstraints::Unconstrained);
    params.key_usages = vec![KeyUsagePurpose::KeyCertSign, KeyUsagePurpose::CrlSign];
    CertifiedIssuer::self_signed(params, KeyPair::generate().unwrap()).unwrap()
}

fn make_pki(dir: &Path) -> Pki {
    let ca = ca_issuer("smectite test CA");
    let key = KeyPair::generate().unwrap();
    let cert = CertificateParams::new(vec!["localhost".to_string(), "127.0.0.1".to_string()])
        .unwrap()
        .signed_by(&key, &ca)
        .unwrap();
    let pki = Pki {
        ca: dir.join("ca.pem"),
        cert: dir.join("server.pem"),
        key: dir.join("server.key"),
    };
    std::fs::write(&pki.ca, ca.pem()).unwrap();
    std::fs::write(&pki.cert, cert.pem()).unwrap();
    std::fs::write(&pki.key, key.serialize_pem()).unwrap();
    pki
}

/// A blocking client trusting `ca` (and the system's roots).
fn client_trusting(ca: &Path) -> reqwest::blocking::Client {
    let pem = std::fs::read(ca).unwrap();
    reqwest::blocking::Client::builder()
        .add_root_certificate(reqwest::Certificate::from_pem(&pem).unwrap())
        .timeout(Duration::from_secs(10))
        .build()
        .unwrap()
}

/// `smectite serve` with tokens on `listen` and `extra` options.
fn serve(dir: &Path, listen: &str, extra: &[&str], log: &str) -> Proc {
    let mut cmd = smectite();
    cmd.args(["serve", "--db"])
        .arg(dir.join("campaigns.sqlite"))
        .args(["--listen", listen])
        .args(extra)
        .env("SMECTITE_USER_TOKEN", USER_TOKEN)
        .env("SMECTITE_WORKER_TOKEN", WORKER_TOKEN)
        .env("RUST_LOG", "warn");
    Proc::spawn(cmd, dir.join(log), None)
}

#[test]
fn workers_and_the_cli_verify_an_https_coordinator_against_the_given_ca() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let pki = make_pki(dir);
    let port = free_port();
    // Off loopback: allowed without --allow-plain-http because it is HTTPS.
    let _server = serve(
        dir,
        &format!("0.0.0.0:{port}"),
        &[
            "--tls-cert",
            pki.cert.to_str().unwrap(),
            "--tls-key",
            pki.key.to_str().unwrap(),
        ],
        "serve.log",
    );
    let url = format!("https://localhost:{port}");
    let api = Api::with_client(client_trusting(&pki.ca), &url, USER_TOKEN);
    wait_for("/healthz over HTTPS", Duration::from_secs(30), || {
        api.get_raw("/healthz").ok().filter(|(s, _)| *s == 200)
    });

    // A client that does not trust the CA is refused by its own TLS check,
    // and plain HTTP to the HTTPS port gets no answer.
    let untrusting = reqwest::blocking::Client::builder()
        .timeout(Duration::from_secs(10))
        .build()
        .unwrap();
    let err = untrusting
        .get(format!("{url}/healthz"))
        .send()
        .expect_err("the test CA is not among the system's roots");
    assert!(err.is_connect(), "a TLS verification failure: {err:?}");
    let plain = untrusting
        .get(format!("http://127.0.0.1:{port}/healthz"))
        .send();
    assert!(
        !plain.as_ref().is_ok_and(|r| r.status() == 200),
        "plain HTTP on the HTTPS port must not be served: {plain:?}"
    );

    let spec = synthetic_campaign(6, 1, 11, 30.0);
    let id = api.submit(&spec);
    let mut worker = smectite();
    worker
        .args(["worker", "--coordinator", &url, "--name", "tls-worker"])
        .arg("--ca-cert")
        .arg(&pki.ca)
        .args([
            "--slots",
            "2",
            "--idle-timeout",
            "60",
            "--poll-interval",
            "0.1",
        ])
        .args(["--backoff-cap", "0.5", "--seed", "1"])
        .env("SMECTITE_WORKER_TOKEN", WORKER_TOKEN);
    let worker = Proc::spawn(worker, dir.join("worker.log"), Some(dir.join("worker.out")));
    let done = wait_finished(&api, id, Duration::from_secs(120));
    assert_eq!(
        done["jobs"]["done"].as_u64(),
        Some(6),
        "every job ran over HTTPS: {done}\nworker log:\n{}",
        worker.log_text()
    );

    // The CLI: with the CA it reads the campaign; without it, it refuses.
    let status = |ca: Option<&Path>| {
        let mut cmd = smectite();
        cmd.args(["campaign", "status", &id.to_string(), "--coordinator", &url])
            .env("SMECTITE_USER_TOKEN", USER_TOKEN)
            .env_remove("SMECTITE_CA_CERT");
        if let Some(ca) = ca {
            cmd.arg("--ca-cert").arg(ca);
        }
        cmd.output().expect("run smectite campaign status")
    };
    let with_ca = status(Some(&pki.ca));
    assert!(
        with_ca.status.success(),
        "{}",
        String::from_utf8_lossy(&with_ca.stderr)
    );
    assert!(
        String::from_utf8_lossy(&with_ca.stdout).contains("finished"),
        "{}",
        String::from_utf8_lossy(&with_ca.stdout)
    );
    let without = status(None);
    assert!(
        !without.status.success(),
        "an untrusted certificate must fail the CLI"
    );

    // A worker given another CA never registers, and ends at its idle timeout.
    let other = dir.join("other-ca.pem");
    std::fs::write(&other, ca_issuer("another CA").pem()).unwrap();
    let mut stranger = Command::new(env!("CARGO_BIN_EXE_smectite"));
    stranger
        .args(["worker", "--coordinator", &url, "--ca-cert"])
        .arg(&other)
        .args(["--idle-timeout", "2", "--backoff-cap", "0.5"])
        .env("SMECTITE_WORKER_TOKEN", WORKER_TOKEN);
    let mut stranger = Proc::spawn(stranger, dir.join("stranger.log"), None);
    let exit = stranger
        .wait(Duration::from_secs(30))
        .expect("the worker gives up on an untrusted coordinator");
    let log = stranger.log_text();
    assert!(
        !exit.success() && log.contains("could not register"),
        "log:\n{log}"
    );
}

/// Runs `smectite serve` expecting it to refuse to start; returns its stderr.
fn refused(dir: &Path, listen: &str, extra: &[&str], log: &str) -> String {
    let mut server = serve(dir, listen, extra, log);
    let exit = server
        .wait(Duration::from_secs(30))
        .expect("the coordinator exits");
    assert!(!exit.success(), "{listen} {extra:?} must be refused");
    server.log_text()
}

#[test]
fn plain_http_off_loopback_needs_allow_plain_http_and_insecure_dev_binds_loopback_only() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let port = free_port();
    let off_loopback = format!("0.0.0.0:{port}");

    let log = refused(dir, &off_loopback, &[], "plain.log");
    assert!(log.contains("--allow-plain-http"), "{log}");
    let log = refused(
        dir,
        &off_loopback,
        &["--insecure-dev", "--allow-plain-http"],
        "dev.log",
    );
    assert!(log.contains("loopback"), "{log}");

    let _allowed = serve(dir, &off_loopback, &["--allow-plain-http"], "allowed.log");
    let api = Api::new(&format!("http://127.0.0.1:{port}"), USER_TOKEN);
    wait_for(
        "/healthz of the explicitly plain coordinator",
        Duration::from_secs(30),
        || api.get_raw("/healthz").ok().filter(|(s, _)| *s == 200),
    );
}
