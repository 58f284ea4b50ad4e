//! Prometheus text exposition of the store's counts.

use smectite_store::MetricsSnapshot;
use std::fmt::Write;

/// Upper bounds of the iteration-duration histogram, seconds.
const DURATION_BUCKETS: [f64; 8] = [1.0, 10.0, 60.0, 300.0, 1800.0, 3600.0, 21600.0, 86400.0];

/// Renders the snapshot, with the count of results refused since start, in
/// the Prometheus text format (version 0.0.4).
pub(crate) fn render(m: &MetricsSnapshot, refused_results: u64) -> String {
    let mut out = String::new();
    let mut metric = |name: &str, kind: &str, help: &str, lines: &[(String, f64)]| {
        let _ = writeln!(out, "# HELP {name} {help}\n# TYPE {name} {kind}");
        for (labels, v) in lines {
            let _ = writeln!(out, "{name}{labels} {v}");
        }
    };
    let j = &m.jobs;
    let by_state = [
        ("queued", j.queued),
        ("leased", j.leased),
        ("done", j.done),
        ("failed", j.failed),
    ]
    .map(|(s, n)| (format!("{{state=\"{s}\"}}"), n as f64));
    metric("smectite_jobs", "gauge", "Jobs by state.", &by_state);
    // The unlabelled samples: one line each.
    let single = [
        (
            "smectite_leases_expired_total",
            "counter",
            "Leases that ran out without a heartbeat.",
            m.leases_expired_total,
        ),
        (
            "smectite_results_total",
            "counter",
            "Results accepted.",
            m.results_total,
        ),
        (
            "smectite_stale_results_total",
            "counter",
            "Results refused (409, not stored) since start: their attempt did not hold the job.",
            i64::try_from(refused_results).unwrap_or(i64::MAX),
        ),
        (
            "smectite_results_last_minute",
            "gauge",
            "Results accepted in the last 60 seconds.",
            m.results_last_minute,
        ),
    ];
    for (name, kind, help, value) in single {
        metric(name, kind, help, &[(String::new(), value as f64)]);
    }
    let d = &m.iteration_durations_s;
    let mut hist: Vec<(String, f64)> = DURATION_BUCKETS
        .iter()
        .map(|b| {
            (
                format!("_bucket{{le=\"{b}\"}}"),
                d.iter().filter(|v| **v <= *b).count() as f64,
            )
        })
        .collect();
    hist.push(("_bucket{le=\"+Inf\"}".into(), d.len() as f64));
    hist.push(("_sum".into(), d.iter().sum()));
    hist.push(("_count".into(), d.len() as f64));
    metric(
        "smectite_iteration_duration_seconds",
        "histogram",
        "Wall time from enqueueing an iteration to the filter consuming it.",
        &hist,
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn histogram_buckets_are_cumulative() {
        let m = MetricsSnapshot {
            iteration_durations_s: vec![0.5, 20.0, 100_000.0],
            ..Default::default()
        };
        let text = render(&m, 0);
        assert!(
            text.contains("smectite_iteration_duration_seconds_bucket{le=\"1\"} 1\n"),
            "{text}"
        );
        assert!(text.contains("smectite_iteration_duration_seconds_bucket{le=\"60\"} 2\n"));
        assert!(text.contains("smectite_iteration_duration_seconds_bucket{le=\"+Inf\"} 3\n"));
        assert!(text.contains("smectite_iteration_duration_seconds_count 3\n"));
        assert!(text.contains("smectite_jobs{state=\"queued\"} 0\n"));
        assert!(
            text.contains(
                "# TYPE smectite_results_last_minute gauge\nsmectite_results_last_minute 0\n"
            ),
            "{text}"
        );
    }
}
