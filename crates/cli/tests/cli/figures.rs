//! The figures users get, checked from their SVG (plotters writes each text
//! as one element with its position, anchor and size): a `smectite
//! calibrate` report on the analytic model, whose target is a CSV file with
//! uncertainties beside the campaign file, and a short FEBEX `simulate` run.
//! Every figure keeps its texts inside its canvas, its legend entries are
//! distinct, and a log stress axis over 500–2000 kPa has at least 3 ticks.

use crate::support;

use smectite_store::Store;
use std::path::Path;
use support::smectite;

/// One `<text>` element: its anchor point, anchor, font size, rotation and content.
#[derive(Debug)]
struct Text {
    x: f64,
    y: f64,
    anchor: String,
    size: f64,
    rotated: bool,
    content: String,
}

/// The value of attribute `name` in an element's opening tag.
fn attribute<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let start = tag.find(&format!(" {name}=\""))? + name.len() + 3;
    tag[start..].split('"').next()
}

/// The canvas size and the texts of an SVG written by plotters.
fn parse(svg: &str) -> ((f64, f64), Vec<Text>) {
    let root = svg.split("<svg").nth(1).expect("an svg element");
    let number = |tag: &str, name: &str| -> f64 {
        attribute(tag, name)
            .unwrap_or_else(|| panic!("no {name} in {tag}"))
            .trim_end_matches("px")
            .parse()
            .unwrap()
    };
    let size = (number(root, "width"), number(root, "height"));
    let texts = svg
        .split("<text")
        .skip(1)
        .map(|rest| {
            let (tag, body) = rest.split_once('>').unwrap();
            let content = body.split("</text>").next().unwrap().trim().to_string();
            Text {
                x: number(tag, "x"),
                y: number(tag, "y"),
                anchor: attribute(tag, "text-anchor").unwrap_or("start").into(),
                size: number(tag, "font-size"),
                rotated: attribute(tag, "transform").is_some(),
                content: content
                    .replace("&amp;", "&")
                    .replace("&lt;", "<")
                    .replace("&gt;", ">"),
            }
        })
        .collect();
    (size, texts)
}

/// Checks that every text of `svg` lies inside its canvas, estimating a
/// text's width as 0.6 em per character (sans-serif averages about 0.5 em;
/// the margin errs towards flagging) and its height as one em.
fn texts_inside(name: &str, svg: &str) -> Vec<Text> {
    let ((w, h), texts) = parse(svg);
    for t in &texts {
        let len = t.size * 0.6 * t.content.chars().count() as f64;
        // A rotated (vertical) axis name runs along y around its anchor.
        let (along, across, limit_along, limit_across) = if t.rotated {
            (t.y, t.x, h, w)
        } else {
            (t.x, t.y, w, h)
        };
        let (lo, hi) = match t.anchor.as_str() {
            "middle" => (along - len / 2.0, along + len / 2.0),
            "end" => (along - len, along),
            _ => (along, along + len),
        };
        assert!(
            lo >= 0.0 && hi <= limit_along && across >= 0.0 && across <= limit_across,
            "{name}: {t:?} leaves the {w}×{h} canvas"
        );
    }
    texts
}

/// Checks that no text is repeated among those right of the plotting area
/// (the legend's column) and returns them.
fn legend(name: &str, svg: &str, plot_right: f64) -> Vec<String> {
    let (_, texts) = parse(svg);
    let entries: Vec<String> = texts
        .into_iter()
        .filter(|t| t.x > plot_right && !t.rotated)
        .map(|t| t.content)
        .collect();
    let mut distinct = entries.clone();
    distinct.sort();
    distinct.dedup();
    assert_eq!(distinct.len(), entries.len(), "{name}: legend {entries:?}");
    entries
}

/// Texts that read as numbers within `range`.
fn numbers_in(texts: &[Text], range: std::ops::RangeInclusive<f64>) -> Vec<f64> {
    texts
        .iter()
        .filter_map(|t| t.content.parse::<f64>().ok())
        .filter(|v| range.contains(v))
        .collect()
}

/// The analytic model's void ratios at 500 to 2000 kPa
/// (`crates/calib/data/synthetic/synthetic_target.csv`), 1 % uncertain.
const TARGET: &str = "sigma_v_kpa,e,e_sd\n500,0.6341,0.0063\n707,0.6121,0.0061\n1000,0.5885,0.0059\n1414,0.5625,0.0056\n2000,0.5349,0.0053\n";

const CAMPAIGN: &str = r#"
name = "figures"
seed = 5

[model]
kind = "synthetic"

[[parameters]]
name = "k1"
lo = 500.0
hi = 5000.0
scale = "log"

[[parameters]]
name = "mu"
lo = 0.1
hi = 0.6

[[parameters]]
name = "rk_t"
lo = 0.1
hi = 0.9

[fixed]
rk_c = 0.05
D_s = 4.0

[target]
file = "data/target.csv"
x_column = "sigma_v_kpa"
y_column = "e"
y_err_column = "e_sd"
x_factor = 1000.0

[filter]
samples_per_iteration = 24
max_iterations = 2

[local]
workers = 1
"#;

/// Left edge of the legend's column: the figures are 1140 px wide, of which
/// the legend takes the last 340 (`report::plots::SIZE`).
const LEGEND_LEFT: f64 = 800.0;

fn run(args: &[&str]) {
    let out = smectite().args(args).output().expect("the binary runs");
    assert!(
        out.status.success(),
        "smectite {args:?}:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn a_report_on_a_csv_target_with_uncertainties_draws_readable_figures() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::create_dir(tmp.path().join("data")).unwrap();
    std::fs::write(tmp.path().join("data/target.csv"), TARGET).unwrap();
    let file = tmp.path().join("campaign.toml");
    std::fs::write(&file, CAMPAIGN).unwrap();
    let out = tmp.path().join("out");
    // Run from elsewhere: the target's path is the campaign file's folder's.
    run(&[
        "calibrate",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);

    // The submission carried the file's numbers, stresses in Pa, with their uncertainties.
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    let spec = runtime.block_on(async {
        let store = Store::open(&out.join("campaign.db")).await.unwrap();
        let c = store.campaigns().await.unwrap().remove(0);
        store.close().await;
        c.spec
    });
    assert_eq!(
        spec.target.as_ref().unwrap().x,
        vec![5e5, 7.07e5, 1e6, 1.414e6, 2e6]
    );
    assert_eq!(
        spec.target.as_ref().unwrap().y_err,
        Some(vec![0.0063, 0.0061, 0.0059, 0.0056, 0.0053])
    );

    let plots = out.join("plots");
    let curves = read(&plots.join("best_curves.svg"));
    let texts = texts_inside("best_curves", &curves);
    // The padded axis spans 333–3000 kPa: 500, 1000 and 2000 at least.
    let ticks = numbers_in(&texts, 300.0..=3000.0);
    assert!(ticks.len() >= 3, "stress ticks {ticks:?}");
    let entries = legend("best_curves", &curves, LEGEND_LEFT);
    assert!(entries.iter().any(|e| e.starts_with("most probable")));
    assert!(
        entries.iter().any(|e| e == "measured (± 1 s.d.)"),
        "{entries:?}"
    );

    // The analytic model reports no e_M: only e is drawn.
    let along = read(&plots.join("void_ratios_best_run.svg"));
    texts_inside("void_ratios_best_run", &along);
    let entries = legend("void_ratios_best_run", &along, LEGEND_LEFT);
    assert!(entries.iter().all(|e| !e.starts_with("e_M")), "{entries:?}");

    for entry in std::fs::read_dir(&plots).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if name.starts_with("samples_iteration_") {
            let texts = texts_inside(&name, &read(&path));
            let names: Vec<&str> = texts.iter().map(|t| t.content.as_str()).collect();
            assert!(
                names.contains(&"log10 k1 (N/m)") && names.contains(&"mu (–)"),
                "{name}: axis names with units {names:?}"
            );
        }
    }
}

#[test]
fn a_febex_simulate_run_writes_its_figures() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    run(&[
        "simulate",
        "--preset",
        "febex-water-nc",
        "--clusters",
        "4",
        "--particles-per-cluster",
        "4",
        "--rate-scale",
        "50",
        "--threads",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    let sigma = read(&out.join("plots/e_log_sigma.svg"));
    texts_inside("e_log_sigma", &sigma);
    let entries = legend("e_log_sigma", &sigma, LEGEND_LEFT);
    assert!(entries.contains(&"loading".to_string()), "{entries:?}");
    let along = read(&out.join("plots/void_ratios.svg"));
    texts_inside("void_ratios", &along);
    let entries = legend("void_ratios", &along, LEGEND_LEFT);
    assert_eq!(entries, ["e", "e_M (macro)", "e_m (micro)"]);
}
