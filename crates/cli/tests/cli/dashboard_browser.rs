//! The dashboard in a real headless Chromium (Debian's `chromium` and
//! `chromium-driver`): a coordinator and a worker on small synthetic
//! campaigns, the page driven through chromedriver. Ignored by the plain
//! test run; `.ci/browser-test.sh` installs the browser and runs it with
//! `--ignored`. Screenshots of each page go to `target/dashboard-screenshots/`
//! (or `$SMECTITE_SCREENSHOTS`).

use crate::support;
use crate::webdriver;

use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::time::Duration;
use support::*;
use webdriver::Browser;

fn screenshots() -> PathBuf {
    std::env::var_os("SMECTITE_SCREENSHOTS").map_or_else(
        || Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/dashboard-screenshots"),
        PathBuf::from,
    )
}

/// The text of the page's campaigns-table cell `class` of campaign `id`.
fn cell(b: &Browser, id: i64, class: &str) -> Value {
    b.js(
        "const c = document.querySelector(`tr[data-campaign=\"${arguments[0]}\"] td.${arguments[1]}`); return c ? c.textContent : null;",
        json!([id, class]),
    )
}

/// Waits for a file to appear complete in `dir` and returns its text.
fn downloaded(dir: &Path, name: &str) -> String {
    let path = dir.join(name);
    wait_for(
        &format!("the download {name}"),
        Duration::from_secs(30),
        || {
            std::fs::read_to_string(&path)
                .ok()
                .filter(|t| !t.is_empty())
        },
    )
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
#[ignore = "needs chromium and chromedriver: run by .ci/browser-test.sh"]
fn the_dashboard_follows_a_campaign_live_and_its_downloads_match_the_api() {
    let dir = tempfile::tempdir().unwrap();
    let downloads = dir.path().join("downloads");
    std::fs::create_dir_all(&downloads).unwrap();
    let shots = screenshots();
    let server = Server::start(dir.path(), free_port());
    let api = server.api();
    let spec = synthetic_campaign(30, 3, 7, 30.0);
    let id = api.submit(&spec);

    let b = Browser::start(dir.path(), &downloads);
    b.resize(1280, 900);
    b.goto(&format!("{}/", server.url()));
    b.wait_js(
        "the sign-in form",
        "return !document.getElementById('login').hidden;",
    );
    let health = b.wait_js(
        "the health line",
        "const t = document.getElementById('health').textContent; return t.includes('ok') ? t : null;",
    );
    assert_eq!(
        health, "coordinator: ok",
        "without a token the page shows /healthz"
    );
    b.screenshot(&shots, "01-sign-in.png");

    // A wrong token: an error, no data, asked again.
    b.type_into("#token", "not-the-user-token");
    b.click("#login-submit");
    let error = b.wait_js(
        "the refusal",
        "const e = document.getElementById('error'); return e.hidden ? null : e.textContent;",
    );
    assert!(error.as_str().unwrap().contains("refused"), "{error}");
    let shown = b.js(
        "return [document.getElementById('view').children.length, document.querySelectorAll('table').length, sessionStorage.length, document.getElementById('login').hidden];",
        json!([]),
    );
    assert_eq!(
        shown,
        json!([0, 0, 0, false]),
        "no data and no stored token after a refusal"
    );
    b.screenshot(&shots, "02-wrong-token.png");

    // The user token: the campaign, queued, before any worker runs.
    b.type_into("#token", USER_TOKEN);
    b.click("#login-submit");
    b.find(&format!("tr[data-campaign=\"{id}\"]"));
    assert_eq!(cell(&b, id, "done"), "0");
    assert_eq!(cell(&b, id, "queued"), "30");
    assert!(
        !b.url().contains(USER_TOKEN),
        "the token never goes into the address"
    );
    b.screenshot(&shots, "03-campaigns-queued.png");

    // A worker runs the campaign; the page's numbers follow without a reload.
    let worker = Worker::start(&server.url(), dir.path(), "w0", &WorkerOpts::default());
    let mut seen = vec![0u64];
    wait_for(
        "the page to show the campaign finished",
        Duration::from_secs(120),
        || {
            // Status first: a row is redrawn whole, so the count read after a
            // finished status is the final one.
            let stopped = cell(&b, id, "status") != "running";
            let done: u64 = cell(&b, id, "done").as_str()?.parse().ok()?;
            if done != *seen.last().unwrap() {
                seen.push(done);
            }
            stopped.then_some(())
        },
    );
    let finished = api.campaign(id);
    let total = finished["jobs_total"]["done"].as_u64().unwrap();
    assert!(
        seen.len() >= 2,
        "the done count never changed on the page: {seen:?}"
    );
    assert!(
        seen.windows(2).all(|w| w[0] < w[1]),
        "done counts went back: {seen:?}"
    );
    let final_done = wait_for(
        "the final count on the page",
        Duration::from_secs(10),
        || {
            let d: u64 = cell(&b, id, "done").as_str()?.parse().ok()?;
            (d == total).then_some(d)
        },
    );
    assert_eq!(final_done, total);
    eprintln!("done counts seen on the page: {seen:?}");
    b.screenshot(&shots, "04-campaigns-finished.png");

    // The campaign: corner plot and curves.
    b.click(&format!("a[href=\"#/campaign/{id}\"]"));
    b.find("#curves-figure svg");
    b.resize(1280, 3400);
    let shown_it: i64 = b
        .wait_js("the corner plot", "const s = document.getElementById('iteration-select'); return s && document.getElementById('corner') ? Number(s.value) : null;")
        .as_i64()
        .unwrap();
    let samples = api.samples(id, shown_it as usize);
    let corner = b.js(
        "const c = document.getElementById('corner'); return [Number(c.dataset.samples), JSON.parse(c.dataset.panelPoints)];",
        json!([]),
    );
    let n = samples.len() as u64;
    assert_eq!(
        corner[0].as_u64(),
        Some(n),
        "corner plot of iteration {shown_it}"
    );
    let panels = corner[1].as_array().unwrap();
    assert_eq!(panels.len(), 6, "4 free parameters: 6 pair panels");
    assert!(
        panels.iter().all(|p| p.as_u64() == Some(n)),
        "one point per sample in every panel: {panels:?}"
    );
    let target_len = spec["target"]["x"].as_array().unwrap().len() as u64;
    let target_points = b.js(
        "return document.querySelectorAll('#curves-figure circle.target').length;",
        json!([]),
    );
    assert_eq!(
        target_points.as_u64(),
        Some(target_len),
        "one marker per target point"
    );
    let best_lines = b.js(
        "return document.querySelectorAll('#curves-figure polyline.best').length;",
        json!([]),
    );
    assert_eq!(best_lines.as_u64(), Some(1), "the best run is drawn");
    b.screenshot(&shots, "05-campaign.png");

    // The posterior CSV equals the API's posterior, number for number.
    b.click("#download-posterior");
    let csv = downloaded(&downloads, &format!("campaign-{id}-posterior.csv"));
    let p = api.get(&format!("/api/v1/campaigns/{id}/posterior"));
    let names: Vec<&str> = p["names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    let mut lines = csv.lines();
    assert!(
        lines
            .next()
            .unwrap()
            .starts_with("parameter,mean,std,ci95_lo,ci95_hi,most_probable")
    );
    let (mean, std, mp) = (
        floats(&p["mean"]),
        floats(&p["std"]),
        floats(&p["most_probable"]),
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), names.len(), "{csv}");
    for (i, row) in rows.iter().enumerate() {
        let f: Vec<&str> = row.split(',').collect();
        assert_eq!(f[0], names[i]);
        let v: Vec<f64> = f[1..6].iter().map(|x| x.parse().unwrap()).collect();
        let ci = floats(&p["credible_intervals"][i]);
        // Both sides are the shortest decimal that round-trips the same f64.
        assert_eq!(
            v,
            vec![mean[i], std[i], ci[0], ci[1], mp[i]],
            "row {i}: {row}"
        );
    }

    // A job: its parameters, worker and curve.
    b.click("#heaviest a.job-link");
    b.find("#job-facts");
    b.find("#job-curve-figure svg");
    let job = b.js(
        "return [document.getElementById('job-state').textContent, document.querySelectorAll('#job-parameters tbody tr').length, document.querySelectorAll('#job-curve-figure circle.target').length, document.querySelector('#job-facts tbody').textContent];",
        json!([]),
    );
    assert_eq!(job[0], "done");
    assert_eq!(job[1].as_u64(), Some(5), "4 free and 1 fixed parameter");
    assert_eq!(job[2].as_u64(), Some(target_len));
    assert!(
        job[3].as_str().unwrap().contains("w0"),
        "the worker is named: {}",
        job[3]
    );
    b.resize(1280, 1400);
    b.screenshot(&shots, "06-job.png");

    // The workers.
    b.click("#nav-workers");
    b.find("#workers tbody tr");
    let w = b.js(
        "return document.querySelector('#workers tbody tr').textContent;",
        json!([]),
    );
    assert!(w.as_str().unwrap().contains("w0"), "{w}");
    b.screenshot(&shots, "07-workers.png");

    // Cancel asks first: dismissed, the campaign runs on; accepted, it stops.
    drop(worker);
    let second = api.submit(&synthetic_campaign(10_000, 1, 8, 30.0));
    b.click("#nav-campaigns");
    b.click(&format!("a[href=\"#/campaign/{second}\"]"));
    b.click("#cancel");
    let question = b.alert_text();
    assert!(
        question.contains(&format!("Cancel campaign {second}")),
        "{question}"
    );
    b.dismiss_alert();
    std::thread::sleep(Duration::from_millis(500));
    assert_eq!(
        api.campaign(second)["status"],
        "running",
        "a dismissed cancel changes nothing"
    );
    // 10 000 samples in the corner plot: drawn once, timed by the page.
    let draw = b.wait_js("the 10 000-sample corner plot", "const c = document.getElementById('corner'); return c && c.dataset.samples === '10000' ? [JSON.parse(c.dataset.panelPoints), Number(c.dataset.drawMs)] : null;");
    assert!(
        draw[0]
            .as_array()
            .unwrap()
            .iter()
            .all(|p| p.as_u64() == Some(10_000)),
        "{draw}"
    );
    eprintln!("corner plot of 10 000 samples drawn in {} ms", draw[1]);
    b.screenshot(&shots, "08-corner-10000-samples.png");
    b.click("#cancel");
    b.alert_text();
    b.accept_alert();
    wait_for("the cancel", Duration::from_secs(10), || {
        (api.campaign(second)["status"] == "cancelled").then_some(())
    });
    b.wait_js("the page to show it cancelled", "const s = document.querySelector('#summary dd.status'); return s && s.textContent === 'cancelled';");
    b.screenshot(&shots, "09-cancelled.png");
}
