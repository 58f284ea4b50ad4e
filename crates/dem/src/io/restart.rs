//! Restart files: the whole [`State`] as JSON with exact float round trips,
//! so a run read back continues bit for bit, tagged with the layout's version.

use super::io_error;
use crate::error::DemError;
use crate::simulation::State;
use serde::{Deserialize, Serialize};
use std::io::{BufReader, BufWriter, Write};
use std::path::Path;

/// Version of the restart layout. 2: each bond's maximum overlap is stored
/// over its law's fluid-limit overlap δ* (1, unversioned, stored metres).
pub const RESTART_FORMAT: u32 = 2;

#[derive(Serialize)]
struct Written<'a> {
    format: u32,
    state: &'a State,
}

/// What a file holds; a version-1 file is a bare state, so it has neither key.
#[derive(Deserialize)]
struct Stored {
    #[serde(default)]
    format: u32,
    state: Option<State>,
}

/// Writes `state` to `path`.
pub fn write_state(state: &State, path: &Path) -> Result<(), DemError> {
    let file = std::fs::File::create(path).map_err(|e| io_error(path, e))?;
    let mut out = BufWriter::new(file);
    let written = Written {
        format: RESTART_FORMAT,
        state,
    };
    serde_json::to_writer(&mut out, &written).map_err(|e| DemError::State {
        path: path.display().to_string(),
        source: e,
    })?;
    out.flush().map_err(|e| io_error(path, e))
}

/// Reads a state written by [`write_state`]; a file of another layout version is refused.
pub fn read_state(path: &Path) -> Result<State, DemError> {
    let file = std::fs::File::open(path).map_err(|e| io_error(path, e))?;
    let stored: Stored =
        serde_json::from_reader(BufReader::new(file)).map_err(|e| DemError::State {
            path: path.display().to_string(),
            source: e,
        })?;
    match stored.state {
        Some(state) if stored.format == RESTART_FORMAT => Ok(state),
        _ => Err(DemError::Parse {
            path: path.display().to_string(),
            line: 1,
            message: format!(
                "restart format {} (1 if absent), expected {RESTART_FORMAT}: bond histories \
                 changed meaning, so the file must be written again by this version",
                stored.format.max(1)
            ),
        }),
    }
}
