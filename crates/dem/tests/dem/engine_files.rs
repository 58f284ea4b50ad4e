//! File formats: the peers' packing, and VTK output ParaView reads.

use smectite_dem::io::dense::{parse_packing, read_packing};
use smectite_dem::io::vtk::{write_box, write_particles};
use smectite_dem::{DemError, PeriodicBox, Vec3};
use std::path::Path;

#[test]
fn packing_file_gives_box_and_spheres() {
    let p = read_packing(Path::new("tests/data/dense_N1000.txt")).unwrap();
    assert_eq!(p.radius.len(), 1000);
    // The file's first lines, parsed the standard way, must come back exactly.
    let num = |s: &str| s.parse::<f64>().unwrap();
    assert_eq!(
        p.periodic_box.lengths,
        Vec3::repeat(num("2.535905936669940e-04"))
    );
    let first = [
        "2.440944739457650e-05",
        "2.336048440950227e-05",
        "7.054864393628565e-06",
    ];
    assert_eq!(
        p.position[0],
        Vec3::new(num(first[0]), num(first[1]), num(first[2]))
    );
    assert_eq!(p.radius[0], num("1.319957544891000e-05"));
}

#[test]
fn packing_errors_name_the_line() {
    let bad = "box 1 1 1\n0.1 0.2 0.3 0.05\n0.1 oops 0.3 0.05\n";
    match parse_packing(bad, "bad.txt") {
        Err(DemError::Parse { line, message, .. }) => {
            assert_eq!(line, 3);
            assert!(message.contains("oops"), "{message}");
        }
        other => panic!("expected a parse error, got {other:?}"),
    }
    assert!(matches!(
        parse_packing("0 0 0 1\n", "x"),
        Err(DemError::Parse { line: 1, .. })
    ));
}

/// The values of the DataArray named `name`, as text fields.
fn array<'a>(xml: &'a str, name: &str) -> Vec<&'a str> {
    let start = xml
        .find(&format!("Name=\"{name}\""))
        .unwrap_or_else(|| panic!("no array {name}"));
    let body = &xml[start..];
    let open = body.find('>').unwrap() + 1;
    let close = body.find("</DataArray>").unwrap();
    body[open..close].split_whitespace().collect()
}

#[test]
fn vtk_files_hold_every_particle_and_the_box_edges() {
    let dir = tempfile::tempdir().unwrap();
    let packing = read_packing(Path::new("tests/data/dense_N1000.txt")).unwrap();
    let mut particles = smectite_dem::Particles::new();
    for (x, r) in packing.position.iter().zip(&packing.radius).take(50) {
        particles.push_sphere(*x, *r, 2650.0, 0);
    }
    particles.cluster[3] = 7;
    let file = dir.path().join("p.vtp");
    write_particles(&particles, &file).unwrap();
    let xml = std::fs::read_to_string(&file).unwrap();
    assert!(xml.contains("NumberOfPoints=\"50\""));
    assert_eq!(array(&xml, "points").len(), 150);
    assert_eq!(array(&xml, "radius").len(), 50);
    assert_eq!(array(&xml, "velocity").len(), 150);
    assert_eq!(array(&xml, "force").len(), 150);
    let cluster = array(&xml, "cluster");
    assert_eq!((cluster[3], cluster[0]), ("7", "-1"));
    assert_eq!(
        array(&xml, "radius")[0].parse::<f64>().unwrap(),
        particles.radius[0]
    );

    let b = PeriodicBox::new(Vec3::new(-1.0, 0.0, 2.0), Vec3::new(1.0, 2.0, 3.0)).unwrap();
    let file = dir.path().join("box.vtp");
    write_box(&b, &file).unwrap();
    let xml = std::fs::read_to_string(&file).unwrap();
    assert!(xml.contains("NumberOfPoints=\"8\"") && xml.contains("NumberOfLines=\"12\""));
    let corners: Vec<f64> = array(&xml, "points")
        .iter()
        .map(|v| v.parse().unwrap())
        .collect();
    // Every edge joins corners that differ along exactly one axis, by that side's length.
    let conn: Vec<usize> = array(&xml, "connectivity")
        .iter()
        .map(|v| v.parse().unwrap())
        .collect();
    for edge in conn.chunks(2) {
        let d: Vec<f64> = (0..3)
            .map(|a| (corners[3 * edge[1] + a] - corners[3 * edge[0] + a]).abs())
            .collect();
        let along: Vec<usize> = (0..3).filter(|&a| d[a] > 0.0).collect();
        assert_eq!(along.len(), 1, "edge {edge:?}");
        assert_eq!(d[along[0]], b.lengths[along[0]]);
    }
}
