//! The simulator the workflow drives: recorded runs are replayed from the journal, the
//! others run on `jobs` local threads at once and are recorded as each completes; and
//! the progress lines, per stage, with runs done of the stage's most.
//!
//! Results go back in the order asked, whatever order the runs finish in, so the numbers
//! depend on the seed alone, not on the thread count or on what was replayed.

use super::journal::{Journal, Key};
use smectite_calib::SimCurve;
use smectite_discover::{Point, Progress, Run, Simulator, Variant, via_batch};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Counts of the runs asked for.
#[derive(Debug, Default)]
struct Counts {
    new: AtomicUsize,
    replayed: AtomicUsize,
}

/// Where the discovery stands: the current stage, its most runs, runs done at its start.
#[derive(Debug, Default)]
struct Stage {
    name: String,
    most: usize,
    start: usize,
    quarter: usize,
}

/// The journaled, parallel simulator, and the progress reporter.
pub struct Runner<'a> {
    inner: &'a dyn Simulator,
    journal: &'a Journal,
    jobs: usize,
    counts: Counts,
    stage: Mutex<Stage>,
    /// The first failure to record a run: the discovery's result would not be resumable.
    failure: Mutex<Option<anyhow::Error>>,
}

impl<'a> Runner<'a> {
    /// Runs `inner`'s new runs `jobs` at a time, recording them in `journal`.
    pub fn new(inner: &'a dyn Simulator, journal: &'a Journal, jobs: usize) -> Self {
        Self {
            inner,
            journal,
            jobs: jobs.max(1),
            counts: Counts::default(),
            stage: Mutex::new(Stage::default()),
            failure: Mutex::new(None),
        }
    }

    /// Runs simulated and runs replayed so far.
    pub fn counts(&self) -> (usize, usize) {
        (
            self.counts.new.load(Ordering::SeqCst),
            self.counts.replayed.load(Ordering::SeqCst),
        )
    }

    /// The first error recording a run, if any (the run's curve was still used).
    pub fn take_failure(&self) -> Option<anyhow::Error> {
        self.failure.lock().expect("failure lock").take()
    }

    fn done(&self) -> usize {
        let (n, r) = self.counts();
        n + r
    }

    /// Prints the stage's progress when a quarter of its most runs has passed.
    fn report(&self) {
        let done = self.done();
        let mut s = self.stage.lock().expect("stage lock");
        let in_stage = done - s.start;
        let quarter = (4 * in_stage).checked_div(s.most).unwrap_or(0).min(4);
        if quarter > s.quarter {
            s.quarter = quarter;
            let (new, replayed) = self.counts();
            eprintln!(
                "  {}: {in_stage}/{} runs (all stages: {new} new, {replayed} replayed)",
                s.name, s.most
            );
        }
    }

    fn run_new(&self, variant: Variant<'_>, names: &[String], run: &Run) -> Option<SimCurve> {
        let curve = self.inner.simulate(
            variant,
            Point {
                names,
                values: &run.values,
            },
            run.seed,
        );
        let key = Key::new(variant.label(), names, &run.values, run.seed);
        if let Err(e) = self.journal.record(key, &run.values, &curve) {
            self.failure.lock().expect("failure lock").get_or_insert(e);
        }
        self.counts.new.fetch_add(1, Ordering::SeqCst);
        curve
    }
}

impl Simulator for Runner<'_> {
    fn simulate(&self, variant: Variant<'_>, point: Point<'_>, seed: u64) -> Option<SimCurve> {
        via_batch(point, seed, |names, run| {
            self.simulate_batch(variant, names, &[run])
        })
    }

    fn simulate_batch(
        &self,
        variant: Variant<'_>,
        names: &[String],
        runs: &[Run],
    ) -> Vec<Option<SimCurve>> {
        let mut results: Vec<Option<Option<SimCurve>>> = runs
            .iter()
            .map(|r| {
                self.journal
                    .get(&Key::new(variant.label(), names, &r.values, r.seed))
            })
            .collect();
        let replayed = results.iter().filter(|r| r.is_some()).count();
        self.counts.replayed.fetch_add(replayed, Ordering::SeqCst);
        let missing: Vec<usize> = (0..runs.len()).filter(|&i| results[i].is_none()).collect();
        if !missing.is_empty() {
            let next = AtomicUsize::new(0);
            let made: Mutex<Vec<(usize, Option<SimCurve>)>> = Mutex::new(vec![]);
            std::thread::scope(|scope| {
                for _ in 0..self.jobs.min(missing.len()) {
                    scope.spawn(|| {
                        loop {
                            let j = next.fetch_add(1, Ordering::SeqCst);
                            let Some(&i) = missing.get(j) else { break };
                            let curve = self.run_new(variant, names, &runs[i]);
                            made.lock().expect("results lock").push((i, curve));
                            self.report();
                        }
                    });
                }
            });
            for (i, curve) in made.into_inner().expect("results lock") {
                results[i] = Some(curve);
            }
            if let Err(e) = self.journal.sync() {
                self.failure.lock().expect("failure lock").get_or_insert(e);
            }
        }
        self.report();
        results.into_iter().map(|r| r.flatten()).collect()
    }
}

impl Runner<'_> {
    /// Ends the last stage's progress.
    pub fn finish(&self) {
        let done = self.done();
        let s = self.stage.lock().expect("stage lock");
        if !s.name.is_empty() {
            eprintln!("  {}: done, {} runs", s.name, done - s.start);
        }
    }
}

impl Progress for Runner<'_> {
    fn stage(&self, name: &str, runs: usize) {
        self.finish();
        let start = self.done();
        let mut s = self.stage.lock().expect("stage lock");
        eprintln!("{name}: up to {runs} runs");
        *s = Stage {
            name: name.into(),
            most: runs,
            start,
            quarter: 0,
        };
    }
}
