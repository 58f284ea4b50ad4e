//! VTK XML PolyData (`.vtp`, ASCII) that ParaView opens: the particles as
//! points with their data, and the periodic box as its twelve edges.

use super::io_error;
use crate::Vec3;
use crate::domain::PeriodicBox;
use crate::error::DemError;
use crate::particles::Particles;
use std::fmt::Write as _;
use std::path::Path;

/// Writes the particles as points with radius, velocity, angular velocity,
/// force, species and cluster id (use ParaView's Glyph filter, scaled by radius).
pub fn write_particles(particles: &Particles, path: &Path) -> Result<(), DemError> {
    let n = particles.len();
    let mut s = header(n, 0);
    s.push_str("<PointData Scalars=\"radius\" Vectors=\"velocity\">\n");
    scalars(&mut s, "radius", "Float64", particles.radius.iter());
    vectors(&mut s, "velocity", &particles.velocity);
    vectors(&mut s, "angular_velocity", &particles.angular_velocity);
    vectors(&mut s, "force", &particles.force);
    scalars(&mut s, "species", "UInt16", particles.species.iter());
    // NO_CLUSTER (u32::MAX) is written as −1 so that it reads as "none".
    let cluster = particles
        .cluster
        .iter()
        .map(|&c| if c == u32::MAX { -1 } else { c as i64 });
    scalars(&mut s, "cluster", "Int64", cluster);
    s.push_str("</PointData>\n");
    points(&mut s, &particles.position);
    s.push_str("<Verts>\n");
    connectivity(&mut s, (0..n).map(|k| vec![k]));
    s.push_str("</Verts>\n");
    finish(s, path)
}

/// Writes the box as its twelve edges.
pub fn write_box(periodic_box: &PeriodicBox, path: &Path) -> Result<(), DemError> {
    let (lo, l) = (periodic_box.lower, periodic_box.lengths);
    let corners: Vec<Vec3> = (0..8)
        .map(|c| {
            lo + Vec3::new(
                l.x * (c & 1) as f64,
                l.y * (c >> 1 & 1) as f64,
                l.z * (c >> 2 & 1) as f64,
            )
        })
        .collect();
    // Corners differing in one bit share an edge.
    let edges: Vec<Vec<usize>> = (0..8)
        .flat_map(|c| {
            [1, 2, 4]
                .into_iter()
                .filter(move |b| c & b == 0)
                .map(move |b| vec![c, c | b])
        })
        .collect();
    let mut s = header(8, edges.len());
    points(&mut s, &corners);
    s.push_str("<Lines>\n");
    connectivity(&mut s, edges.into_iter());
    s.push_str("</Lines>\n");
    finish(s, path)
}

fn header(points: usize, lines: usize) -> String {
    let verts = if lines == 0 { points } else { 0 };
    format!(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n\
         <PolyData>\n<Piece NumberOfPoints=\"{points}\" NumberOfVerts=\"{verts}\" NumberOfLines=\"{lines}\" \
         NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n"
    )
}

fn finish(mut s: String, path: &Path) -> Result<(), DemError> {
    s.push_str("</Piece>\n</PolyData>\n</VTKFile>\n");
    std::fs::write(path, s).map_err(|e| io_error(path, e))
}

fn scalars<T: std::fmt::Display>(
    s: &mut String,
    name: &str,
    ty: &str,
    values: impl Iterator<Item = T>,
) {
    let _ = writeln!(
        s,
        "<DataArray type=\"{ty}\" Name=\"{name}\" format=\"ascii\">"
    );
    for v in values {
        let _ = write!(s, "{v} ");
    }
    s.push_str("\n</DataArray>\n");
}

fn vectors(s: &mut String, name: &str, values: &[Vec3]) {
    let _ = writeln!(
        s,
        "<DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"3\" format=\"ascii\">"
    );
    for v in values {
        let _ = write!(s, "{:e} {:e} {:e} ", v.x, v.y, v.z);
    }
    s.push_str("\n</DataArray>\n");
}

fn points(s: &mut String, values: &[Vec3]) {
    s.push_str("<Points>\n");
    vectors(s, "points", values);
    s.push_str("</Points>\n");
}

fn connectivity(s: &mut String, cells: impl Iterator<Item = Vec<usize>>) {
    let mut conn = String::new();
    let mut offsets = String::new();
    let mut end = 0;
    for cell in cells {
        for k in &cell {
            let _ = write!(conn, "{k} ");
        }
        end += cell.len();
        let _ = write!(offsets, "{end} ");
    }
    let _ = write!(
        s,
        "<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n{conn}\n</DataArray>\n\
         <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n{offsets}\n</DataArray>\n"
    );
}
