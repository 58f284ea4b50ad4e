//! Files: the peers' packing format, restart states, and VTK for ParaView.

pub mod dense;
pub mod restart;
pub mod vtk;

use crate::error::DemError;
use std::path::Path;

/// An I/O error that names the file.
pub(crate) fn io_error(path: &Path, source: std::io::Error) -> DemError {
    DemError::Io {
        path: path.display().to_string(),
        source,
    }
}
