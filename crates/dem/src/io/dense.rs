//! The peers' packing format (`bench/dem-peers/dense_N*.txt`): a first line
//! `box Lx Ly Lz`, then one `x y z radius` line per particle, SI units.

use super::{io_error, numbers};
use crate::Vec3;
use crate::domain::PeriodicBox;
use crate::error::DemError;
use std::path::Path;

/// A packing: a periodic box with lower corner at the origin, and spheres.
#[derive(Clone, Debug, PartialEq)]
pub struct Packing {
    /// The box `[0, L)³`.
    pub periodic_box: PeriodicBox,
    /// Centres [m].
    pub position: Vec<Vec3>,
    /// Radii [m].
    pub radius: Vec<f64>,
}

/// Reads a packing file.
pub fn read_packing(path: &Path) -> Result<Packing, DemError> {
    let text = std::fs::read_to_string(path).map_err(|e| io_error(path, e))?;
    parse_packing(&text, &path.display().to_string())
}

/// Parses the text of a packing file; `name` labels errors.
pub fn parse_packing(text: &str, name: &str) -> Result<Packing, DemError> {
    let error = |line: usize, message: String| DemError::Parse {
        path: name.to_string(),
        line,
        message,
    };
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (n0, header) = lines
        .next()
        .ok_or_else(|| error(1, "empty file, expected `box Lx Ly Lz`".into()))?;
    let fields: Vec<&str> = header.split_whitespace().collect();
    if fields.len() != 4 || fields[0] != "box" {
        return Err(error(
            n0 + 1,
            format!("expected `box Lx Ly Lz`, got `{header}`"),
        ));
    }
    let lengths = numbers::<3>(&fields[1..], n0 + 1, &error)?;
    let periodic_box = PeriodicBox::new(Vec3::zeros(), Vec3::from(lengths))
        .map_err(|e| error(n0 + 1, e.to_string()))?;
    let mut position = Vec::new();
    let mut radius = Vec::new();
    for (n, line) in lines {
        let fields: Vec<&str> = line.split_whitespace().collect();
        if fields.len() != 4 {
            return Err(error(
                n + 1,
                format!("expected `x y z radius`, got `{line}`"),
            ));
        }
        let [x, y, z, r] = numbers::<4>(&fields, n + 1, &error)?;
        if !(r.is_finite() && r > 0.0) {
            return Err(error(
                n + 1,
                format!("radius must be a finite number > 0, got {r}"),
            ));
        }
        position.push(Vec3::new(x, y, z));
        radius.push(r);
    }
    Ok(Packing {
        periodic_box,
        position,
        radius,
    })
}
