//! LAMMPS data files of atom style `sphere` (LIGGGHTS `granular`), as
//! `read_data` takes them: a title line, header lines (`N atoms`,
//! `xlo xhi`, ...), then an `Atoms` section of `id type diameter density x y
//! z [ix iy iz]` lines and an optional `Velocities` section of `id vx vy vz
//! wx wy wz` lines. SI units; only orthogonal, fully periodic boxes.

use super::{io_error, numbers};
use crate::Vec3;
use crate::domain::PeriodicBox;
use crate::error::DemError;
use crate::particles::Particles;
use std::collections::HashMap;
use std::path::Path;

/// One atom of the file.
#[derive(Clone, Debug, PartialEq)]
pub struct Atom {
    /// Its id.
    pub id: u64,
    /// Its atom type (1-based, as in the file).
    pub atom_type: u32,
    /// Radius [m] (half the file's diameter).
    pub radius: f64,
    /// Density [kg/m³].
    pub density: f64,
    /// Centre [m], image flags applied.
    pub position: Vec3,
    /// Velocity [m/s] (zero without a `Velocities` section).
    pub velocity: Vec3,
    /// Angular velocity [1/s].
    pub angular_velocity: Vec3,
}

/// The contents of a data file: the box and the atoms in increasing id order.
#[derive(Clone, Debug, PartialEq)]
pub struct DataFile {
    /// The box `[lo, hi)` on each axis.
    pub periodic_box: PeriodicBox,
    /// The atoms, sorted by id.
    pub atoms: Vec<Atom>,
}

impl DataFile {
    /// The atoms as engine particles of species 0, in id order, with their
    /// velocities.
    pub fn particles(&self) -> Particles {
        let mut particles = Particles::new();
        for atom in &self.atoms {
            let k = particles.push_sphere(atom.position, atom.radius, atom.density, 0);
            particles.velocity[k] = atom.velocity;
            particles.angular_velocity[k] = atom.angular_velocity;
        }
        particles
    }
}

/// Reads a data file.
pub fn read_data_file(path: &Path) -> Result<DataFile, DemError> {
    let text = std::fs::read_to_string(path).map_err(|e| io_error(path, e))?;
    parse_data_file(&text, &path.display().to_string())
}

/// Atom styles whose `Atoms` lines read `id type diameter density x y z`.
const SPHERE_STYLES: [&str; 2] = ["sphere", "granular"];

/// Parses the text of a data file; `name` labels errors.
pub fn parse_data_file(text: &str, name: &str) -> Result<DataFile, DemError> {
    let error = |line: usize, message: String| DemError::Parse {
        path: name.to_string(),
        line,
        message,
    };
    // Line numbers are 1-based; comments after `#` are dropped, except that
    // a section header's comment names the atom style.
    let lines = text.lines().enumerate().skip(1).map(|(n, l)| (n + 1, l));
    let mut count = None;
    let mut bounds: [Option<(f64, f64)>; 3] = [None; 3];
    let mut atoms: Vec<Atom> = Vec::new();
    let mut velocities: Vec<(usize, u64, Vec3, Vec3)> = Vec::new();
    let mut section: Option<&str> = None;
    for (n, raw) in lines {
        let (body, comment) = raw.split_once('#').unwrap_or((raw, ""));
        let fields: Vec<&str> = body.split_whitespace().collect();
        if fields.is_empty() {
            continue;
        }
        match fields.as_slice() {
            ["Atoms"] => {
                let style = comment.trim();
                if !style.is_empty() && !SPHERE_STYLES.contains(&style) {
                    return Err(error(
                        n,
                        format!("`Atoms # {style}`: expected atom style sphere (or granular)"),
                    ));
                }
                section = Some("Atoms");
            }
            ["Velocities"] => section = Some("Velocities"),
            [word] if word.chars().next().is_some_and(char::is_alphabetic) => {
                return Err(error(
                    n,
                    format!("section `{word}` is not read: expected `Atoms` or `Velocities`"),
                ));
            }
            _ => match section {
                None => header_line(&fields, n, &mut count, &mut bounds, &error)?,
                Some("Atoms") => atoms.push(atom_line(&fields, n, &bounds, &error)?),
                Some(_) => velocities.push(velocity_line(&fields, n, &error)?),
            },
        }
    }
    let count = count.ok_or_else(|| error(1, "no `N atoms` header line".into()))?;
    if atoms.len() != count {
        return Err(error(
            text.lines().count(),
            format!(
                "the header says {count} atoms, the Atoms section has {}",
                atoms.len()
            ),
        ));
    }
    let mut lo = [0.0; 3];
    let mut lengths = [0.0; 3];
    for (axis, b) in bounds.iter().enumerate() {
        let (l, h) = b.ok_or_else(|| {
            error(
                1,
                format!("no `{0}lo {0}hi` header line", ["x", "y", "z"][axis]),
            )
        })?;
        lo[axis] = l;
        lengths[axis] = h - l;
    }
    let periodic_box = PeriodicBox::new(Vec3::from(lo), Vec3::from(lengths))
        .map_err(|e| error(1, e.to_string()))?;
    atoms.sort_by_key(|a| a.id);
    if let Some(w) = atoms.windows(2).find(|w| w[0].id == w[1].id) {
        return Err(error(1, format!("atom id {} appears twice", w[0].id)));
    }
    let index: HashMap<u64, usize> = atoms.iter().enumerate().map(|(k, a)| (a.id, k)).collect();
    for (n, id, v, w) in velocities {
        let k = *index.get(&id).ok_or_else(|| {
            error(
                n,
                format!("velocity of atom {id}, which the Atoms section lacks"),
            )
        })?;
        atoms[k].velocity = v;
        atoms[k].angular_velocity = w;
    }
    Ok(DataFile {
        periodic_box,
        atoms,
    })
}

fn header_line(
    fields: &[&str],
    n: usize,
    count: &mut Option<usize>,
    bounds: &mut [Option<(f64, f64)>; 3],
    error: &impl Fn(usize, String) -> DemError,
) -> Result<(), DemError> {
    match fields {
        [c, "atoms"] => {
            *count = Some(
                c.parse()
                    .map_err(|_| error(n, format!("`{c}` is not an atom count")))?,
            );
        }
        [_, "atom", "types"] => {}
        [lo, hi, axis_lo, axis_hi] if axis_lo.ends_with("lo") && axis_hi.ends_with("hi") => {
            let axis = ["x", "y", "z"]
                .iter()
                .position(|a| axis_lo.starts_with(a) && axis_lo.len() == 3)
                .ok_or_else(|| error(n, format!("unknown box line `{}`", fields.join(" "))))?;
            let [l, h] = numbers::<2>(&[lo, hi], n, error)?;
            if h <= l {
                return Err(error(
                    n,
                    format!("{axis_hi} must exceed {axis_lo}, got {l} {h}"),
                ));
            }
            bounds[axis] = Some((l, h));
        }
        [_, _, _, "xy", "xz", "yz"] => {
            return Err(error(
                n,
                "a triclinic box: expected an orthogonal one".into(),
            ));
        }
        _ => {
            return Err(error(
                n,
                format!(
                    "header line `{}` is not read: expected `N atoms`, `K atom types` or `lo hi xlo xhi`",
                    fields.join(" ")
                ),
            ));
        }
    }
    Ok(())
}

fn atom_line(
    fields: &[&str],
    n: usize,
    bounds: &[Option<(f64, f64)>; 3],
    error: &impl Fn(usize, String) -> DemError,
) -> Result<Atom, DemError> {
    if fields.len() != 7 && fields.len() != 10 {
        let hint = if fields.len() == 5 || fields.len() == 8 {
            " (this looks like atom style atomic: no diameter and density, so no radii)"
        } else {
            ""
        };
        return Err(error(
            n,
            format!(
                "expected `id type diameter density x y z [ix iy iz]` (atom style sphere), got {} columns{hint}",
                fields.len()
            ),
        ));
    }
    let id: u64 = fields[0]
        .parse()
        .map_err(|_| error(n, format!("`{}` is not an atom id", fields[0])))?;
    let atom_type: u32 = fields[1]
        .parse()
        .ok()
        .filter(|t| *t >= 1)
        .ok_or_else(|| error(n, format!("`{}` is not an atom type (≥ 1)", fields[1])))?;
    let [diameter, density, x, y, z] = numbers::<5>(&fields[2..7], n, error)?;
    if diameter <= 0.0 {
        return Err(error(
            n,
            format!("diameter must be > 0 (a sphere needs a radius), got {diameter}"),
        ));
    }
    if density <= 0.0 {
        return Err(error(n, format!("density must be > 0, got {density}")));
    }
    let mut position = Vec3::new(x, y, z);
    if fields.len() == 10 {
        for axis in 0..3 {
            let image: i64 = fields[7 + axis]
                .parse()
                .map_err(|_| error(n, format!("`{}` is not an image flag", fields[7 + axis])))?;
            let (lo, hi) =
                bounds[axis].ok_or_else(|| error(n, "image flags before the box lines".into()))?;
            position[axis] += image as f64 * (hi - lo);
        }
    }
    Ok(Atom {
        id,
        atom_type,
        radius: 0.5 * diameter,
        density,
        position,
        velocity: Vec3::zeros(),
        angular_velocity: Vec3::zeros(),
    })
}

fn velocity_line(
    fields: &[&str],
    n: usize,
    error: &impl Fn(usize, String) -> DemError,
) -> Result<(usize, u64, Vec3, Vec3), DemError> {
    if fields.len() != 7 {
        return Err(error(
            n,
            format!(
                "expected `id vx vy vz wx wy wz` (atom style sphere), got {} columns",
                fields.len()
            ),
        ));
    }
    let id: u64 = fields[0]
        .parse()
        .map_err(|_| error(n, format!("`{}` is not an atom id", fields[0])))?;
    let [vx, vy, vz, wx, wy, wz] = numbers::<6>(&fields[1..], n, error)?;
    Ok((n, id, Vec3::new(vx, vy, vz), Vec3::new(wx, wy, wz)))
}
