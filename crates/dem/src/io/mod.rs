//! Files: the peers' packing format, LAMMPS data files, restart states, and VTK for ParaView.

pub mod dense;
pub mod lammps_data;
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

/// The first N fields as finite numbers, or an error naming the line.
pub(crate) fn numbers<const N: usize>(
    fields: &[&str],
    line: usize,
    error: &impl Fn(usize, String) -> DemError,
) -> Result<[f64; N], DemError> {
    let mut out = [0.0; N];
    for (k, f) in fields.iter().enumerate() {
        out[k] = f
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| error(line, format!("`{f}` is not a finite number")))?;
    }
    Ok(out)
}
