//! The run journal, `DIR/runs.jsonl`: every run's curve appended and fsynced as the run
//! completes (fsynced at the end of each batch of runs and at least once a second),
//! keyed by (variant, parameter names and values, seed). A discovery is a
//! pure function of its seed, so a discovery run again on the same folder asks for the
//! same runs and gets the recorded ones back without simulating them: an interrupted
//! discovery resumes where it stopped and loses at most the runs under way.
//!
//! The first line names the model the runs belong to (its identity: model table, fixed
//! parameters); a folder whose journal was recorded for another model is refused. A line
//! cut short by a kill is dropped on opening (its run is simply made again). Values are
//! written in serde_json's shortest round-trip form, so replayed curves are bit-identical.

use anyhow::{Context, bail};
use serde::{Deserialize, Serialize};
use smectite_calib::SimCurve;
use std::collections::HashMap;
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// The journal's file name inside the output folder.
pub const JOURNAL: &str = "runs.jsonl";

/// The first line.
#[derive(Debug, Serialize, Deserialize, PartialEq)]
struct Header {
    journal: String,
    model: serde_json::Value,
}

/// What distinguishes one run from another.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Key {
    variant: String,
    names: Vec<String>,
    bits: Vec<u64>,
    seed: u64,
}

impl Key {
    /// The key of a run of `variant` (its label) at `values` of `names` with `seed`.
    pub fn new(variant: &str, names: &[String], values: &[f64], seed: u64) -> Self {
        Self {
            variant: variant.into(),
            names: names.to_vec(),
            bits: values.iter().map(|v| v.to_bits()).collect(),
            seed,
        }
    }
}

/// One recorded run.
#[derive(Debug, Serialize, Deserialize)]
struct Entry {
    variant: String,
    names: Vec<String>,
    values: Vec<f64>,
    seed: u64,
    /// `null` for a failed run.
    curve: Option<Curve>,
}

#[derive(Debug, Serialize, Deserialize)]
struct Curve {
    x: Vec<f64>,
    y: Vec<f64>,
}

/// An open journal: what it holds, and the file new runs are appended to.
pub struct Journal {
    path: PathBuf,
    /// The file, and when it was last fsynced.
    file: Mutex<(File, Instant)>,
    runs: Mutex<HashMap<Key, Option<SimCurve>>>,
}

const TAG: &str = "smectite discover runs";

/// The longest a recorded run waits for its fsync while a batch runs (one fsync per run
/// would cost more than a cheap run itself).
pub const SYNC_EVERY: Duration = Duration::from_secs(1);

impl Journal {
    /// Opens (or creates) the journal in `dir` for the model `identity`.
    pub fn open(dir: &Path, identity: &serde_json::Value) -> anyhow::Result<Self> {
        let path = dir.join(JOURNAL);
        let context = || format!("opening the run journal {}", path.display());
        let mut file = OpenOptions::new()
            .read(true)
            .append(true)
            .create(true)
            .open(&path)
            .with_context(context)?;
        let header = Header {
            journal: TAG.into(),
            model: identity.clone(),
        };
        let mut runs = HashMap::new();
        let mut good = 0u64;
        let mut reader = BufReader::new(&file);
        let mut line = String::new();
        let mut number = 0;
        loop {
            line.clear();
            let n = reader.read_line(&mut line).with_context(context)?;
            if n == 0 || !line.ends_with('\n') {
                break; // The end, or a line cut short by a kill: dropped.
            }
            number += 1;
            if number == 1 {
                let found: Header = serde_json::from_str(&line).with_context(|| {
                    format!("{}: line 1 is not a run journal's header", path.display())
                })?;
                if found != header {
                    bail!(
                        "{} holds the runs of another model ({}); expected {}: choose another --out folder",
                        path.display(),
                        found.model,
                        header.model
                    );
                }
            } else {
                let e: Entry = serde_json::from_str(&line).with_context(|| {
                    format!("{}: line {number} is not a recorded run", path.display())
                })?;
                let key = Key::new(&e.variant, &e.names, &e.values, e.seed);
                runs.insert(key, e.curve.map(|c| SimCurve { x: c.x, y: c.y }));
            }
            good += n as u64;
        }
        drop(reader);
        file.set_len(good).with_context(context)?;
        file.seek(SeekFrom::End(0)).with_context(context)?;
        if good == 0 {
            writeln!(file, "{}", serde_json::to_string(&header)?).with_context(context)?;
            file.sync_all().with_context(context)?;
        }
        Ok(Self {
            path,
            file: Mutex::new((file, Instant::now())),
            runs: Mutex::new(runs),
        })
    }

    /// Runs recorded so far.
    pub fn len(&self) -> usize {
        self.runs.lock().expect("journal lock").len()
    }

    /// The recorded result of `key`: `Some(None)` for a recorded failure.
    pub fn get(&self, key: &Key) -> Option<Option<SimCurve>> {
        self.runs.lock().expect("journal lock").get(key).cloned()
    }

    /// Writes everything recorded to the disk (fsync).
    pub fn sync(&self) -> anyhow::Result<()> {
        Self::sync_file(&mut self.file.lock().expect("journal lock"), &self.path)
    }

    fn sync_file(f: &mut (File, Instant), path: &Path) -> anyhow::Result<()> {
        f.0.sync_data()
            .with_context(|| format!("writing the run journal {} to disk", path.display()))?;
        f.1 = Instant::now();
        Ok(())
    }

    /// Records one run: its line is written before this returns (a killed process
    /// loses nothing recorded), and fsynced within [`SYNC_EVERY`] or at the next
    /// [`Journal::sync`].
    pub fn record(&self, key: Key, values: &[f64], curve: &Option<SimCurve>) -> anyhow::Result<()> {
        let entry = Entry {
            variant: key.variant.clone(),
            names: key.names.clone(),
            values: values.to_vec(),
            seed: key.seed,
            curve: curve.as_ref().map(|c| Curve {
                x: c.x.clone(),
                y: c.y.clone(),
            }),
        };
        let line = serde_json::to_string(&entry)? + "\n";
        {
            let mut f = self.file.lock().expect("journal lock");
            f.0.write_all(line.as_bytes())
                .with_context(|| format!("recording a run in {}", self.path.display()))?;
            if f.1.elapsed() >= SYNC_EVERY {
                Self::sync_file(&mut f, &self.path)?;
            }
        }
        self.runs
            .lock()
            .expect("journal lock")
            .insert(key, curve.clone());
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curve(v: f64) -> Option<SimCurve> {
        Some(SimCurve {
            x: vec![1.0, 2.0],
            y: vec![v, 0.1 + 0.2],
        })
    }

    #[test]
    fn recorded_runs_replay_bit_for_bit_and_a_torn_line_is_dropped() {
        let dir = tempfile::tempdir().unwrap();
        let id = serde_json::json!({"kind": "analytic"});
        let names = vec!["a".to_string()];
        let k = |v: f64, seed| Key::new("base", &names, &[v], seed);
        {
            let j = Journal::open(dir.path(), &id).unwrap();
            j.record(k(1.0 / 3.0, 7), &[1.0 / 3.0], &curve(std::f64::consts::PI))
                .unwrap();
            j.record(k(0.5, 8), &[0.5], &None).unwrap();
        }
        // A kill in the middle of a line.
        let path = dir.path().join(JOURNAL);
        let mut f = OpenOptions::new().append(true).open(&path).unwrap();
        f.write_all(b"{\"variant\":\"base\",\"na").unwrap();
        drop(f);
        let j = Journal::open(dir.path(), &id).unwrap();
        assert_eq!(j.len(), 2);
        assert_eq!(
            j.get(&k(1.0 / 3.0, 7)).unwrap(),
            curve(std::f64::consts::PI)
        );
        assert_eq!(j.get(&k(0.5, 8)), Some(None));
        assert_eq!(j.get(&k(0.5, 9)), None);
        j.record(k(0.25, 1), &[0.25], &curve(2.0)).unwrap();
        drop(j);
        // The torn line is gone and the new run follows the good ones.
        assert_eq!(Journal::open(dir.path(), &id).unwrap().len(), 3);
        let other = serde_json::json!({"kind": "other"});
        let err = format!("{:#}", Journal::open(dir.path(), &other).err().unwrap());
        assert!(err.contains("another model"), "{err}");
    }
}
