//! A minimal W3C WebDriver client over HTTP (chromedriver), enough for the
//! dashboard test: a headless Chromium session, navigation, clicks, typing,
//! scripts, alerts, screenshots and downloads into a chosen folder.

use crate::support::{Proc, free_port, wait_for};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

/// The key under which WebDriver names an element.
const ELEMENT: &str = "element-6066-11e4-a52e-4f735466cecf";

/// A chromedriver process and one browser session on it.
pub struct Browser {
    http: reqwest::blocking::Client,
    session: String,
    base: String,
    _driver: Proc,
}

/// A found element.
pub struct Element(Value);

impl Browser {
    /// Starts chromedriver and a headless Chromium whose downloads go to
    /// `downloads`, its profile a new empty folder in `dir`.
    pub fn start(dir: &Path, downloads: &Path) -> Self {
        let port = free_port();
        let mut cmd = Command::new(std::env::var("CHROMEDRIVER").unwrap_or("chromedriver".into()));
        cmd.arg(format!("--port={port}"));
        let driver = Proc::spawn(cmd, dir.join("chromedriver.log"), None);
        let http = reqwest::blocking::Client::builder()
            .timeout(Duration::from_secs(60))
            .build()
            .expect("client");
        let base = format!("http://127.0.0.1:{port}");
        wait_for("chromedriver", Duration::from_secs(30), || {
            let r = http.get(format!("{base}/status")).send().ok()?;
            let v: Value = r.json().ok()?;
            (v["value"]["ready"] == true).then_some(())
        });
        let profile = dir.join("chromium-profile");
        std::fs::create_dir_all(&profile).unwrap();
        let mut args = vec![
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--disable-dev-shm-usage",
            "--window-size=1280,900",
        ]
        .into_iter()
        .map(String::from)
        .collect::<Vec<_>>();
        args.push(format!("--user-data-dir={}", profile.display()));
        let mut options = json!({
            "args": args,
            "prefs": {
                "download.default_directory": downloads,
                "download.prompt_for_download": false
            }
        });
        if let Ok(bin) = std::env::var("CHROMIUM") {
            options["binary"] = json!(bin);
        } else if Path::new("/usr/bin/chromium").exists() {
            options["binary"] = json!("/usr/bin/chromium");
        }
        let caps = json!({"capabilities": {"alwaysMatch": {
            "browserName": "chrome",
            "unhandledPromptBehavior": "ignore",
            "goog:chromeOptions": options
        }}});
        let r: Value = http
            .post(format!("{base}/session"))
            .json(&caps)
            .send()
            .and_then(|r| r.json())
            .expect("new WebDriver session");
        let session = r["value"]["sessionId"]
            .as_str()
            .unwrap_or_else(|| panic!("no session: {r}"))
            .to_string();
        let b = Self {
            http,
            session,
            base,
            _driver: driver,
        };
        // Headless Chromium refuses downloads unless told where to put them.
        b.command(
            "POST",
            "/goog/cdp/execute",
            json!({"cmd": "Browser.setDownloadBehavior",
                   "params": {"behavior": "allow", "downloadPath": downloads}}),
        );
        b
    }

    /// One session command; panics with the driver's error.
    fn command(&self, method: &str, path: &str, body: Value) -> Value {
        self.try_command(method, path, body)
            .unwrap_or_else(|e| panic!("WebDriver {method} {path}: {e}"))
    }

    fn try_command(&self, method: &str, path: &str, body: Value) -> Result<Value, String> {
        let url = format!("{}/session/{}{path}", self.base, self.session);
        let req = match method {
            "GET" => self.http.get(url),
            "DELETE" => self.http.delete(url),
            _ => self.http.post(url).json(&body),
        };
        let v: Value = req
            .send()
            .and_then(|r| r.json())
            .map_err(|e| e.to_string())?;
        if v["value"]["error"].is_string() {
            return Err(format!(
                "{}: {}",
                v["value"]["error"], v["value"]["message"]
            ));
        }
        Ok(v["value"].clone())
    }

    pub fn goto(&self, url: &str) {
        self.command("POST", "/url", json!({ "url": url }));
    }

    pub fn url(&self) -> String {
        self.command("GET", "/url", json!({}))
            .as_str()
            .unwrap_or_default()
            .to_string()
    }

    /// Resizes the window (screenshots show the viewport).
    pub fn resize(&self, width: u32, height: u32) {
        self.command(
            "POST",
            "/window/rect",
            json!({"width": width, "height": height}),
        );
    }

    /// The first element matching `css`, waiting for it up to 30 s.
    pub fn find(&self, css: &str) -> Element {
        wait_for(
            &format!("an element {css}"),
            Duration::from_secs(30),
            || {
                self.try_command(
                    "POST",
                    "/element",
                    json!({"using": "css selector", "value": css}),
                )
                .ok()
                .map(Element)
            },
        )
    }

    fn element_path(&self, e: &Element, tail: &str) -> String {
        let id = e.0[ELEMENT]
            .as_str()
            .unwrap_or_else(|| panic!("not an element: {}", e.0));
        format!("/element/{id}{tail}")
    }

    pub fn click(&self, css: &str) {
        let e = self.find(css);
        self.command("POST", &self.element_path(&e, "/click"), json!({}));
    }

    pub fn type_into(&self, css: &str, text: &str) {
        let e = self.find(css);
        self.command("POST", &self.element_path(&e, "/clear"), json!({}));
        self.command(
            "POST",
            &self.element_path(&e, "/value"),
            json!({ "text": text }),
        );
    }

    /// Runs `script` (a function body; `arguments` are `args`) and returns its value.
    pub fn js(&self, script: &str, args: Value) -> Value {
        self.command(
            "POST",
            "/execute/sync",
            json!({"script": script, "args": args}),
        )
    }

    /// Polls `script` until it returns something other than null or false.
    pub fn wait_js(&self, what: &str, script: &str) -> Value {
        wait_for(what, Duration::from_secs(60), || {
            let v = self
                .try_command(
                    "POST",
                    "/execute/sync",
                    json!({"script": script, "args": []}),
                )
                .ok()?;
            (!v.is_null() && v != Value::Bool(false)).then_some(v)
        })
    }

    /// The text of an open alert or confirm, waiting for one.
    pub fn alert_text(&self) -> String {
        wait_for("a confirmation dialog", Duration::from_secs(10), || {
            self.try_command("GET", "/alert/text", json!({}))
                .ok()
                .and_then(|v| v.as_str().map(String::from))
        })
    }

    pub fn dismiss_alert(&self) {
        self.command("POST", "/alert/dismiss", json!({}));
    }

    pub fn accept_alert(&self) {
        self.command("POST", "/alert/accept", json!({}));
    }

    /// Saves a PNG of the viewport as `dir/name` and returns its path.
    pub fn screenshot(&self, dir: &Path, name: &str) -> PathBuf {
        use base64::Engine;
        let b64 = self.command("GET", "/screenshot", json!({}));
        let png = base64::engine::general_purpose::STANDARD
            .decode(b64.as_str().expect("a base64 PNG"))
            .expect("a base64 PNG");
        std::fs::create_dir_all(dir).unwrap();
        let path = dir.join(name);
        std::fs::write(&path, png).unwrap();
        path
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = self.try_command("DELETE", "", json!({}));
    }
}
