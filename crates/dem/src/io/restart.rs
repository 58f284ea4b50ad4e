//! Restart files: the whole [`State`] as JSON with exact float round trips,
//! so a run read back continues bit for bit.

use super::io_error;
use crate::error::DemError;
use crate::simulation::State;
use std::io::{BufReader, BufWriter, Write};
use std::path::Path;

/// Writes `state` to `path`.
pub fn write_state(state: &State, path: &Path) -> Result<(), DemError> {
    let file = std::fs::File::create(path).map_err(|e| io_error(path, e))?;
    let mut out = BufWriter::new(file);
    serde_json::to_writer(&mut out, state).map_err(|e| DemError::State {
        path: path.display().to_string(),
        source: e,
    })?;
    out.flush().map_err(|e| io_error(path, e))
}

/// Reads a state written by [`write_state`].
pub fn read_state(path: &Path) -> Result<State, DemError> {
    let file = std::fs::File::open(path).map_err(|e| io_error(path, e))?;
    serde_json::from_reader(BufReader::new(file)).map_err(|e| DemError::State {
        path: path.display().to_string(),
        source: e,
    })
}
