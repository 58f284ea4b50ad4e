//! Agreement with LAMMPS and LIGGGHTS on their benchmark
//! (bench/dem-peers/reference_thermo.md): 40000 steps of z compression of
//! the 1000-sphere dense packing.

use smectite_dem::io::dense::read_packing;
use smectite_dem::peers;
use std::path::Path;

#[test]
fn forty_thousand_steps_agree_with_lammps() {
    let packing = read_packing(Path::new("tests/data/dense_N1000.txt")).unwrap();
    let mut sim = peers::simulation(&packing, 2).unwrap();
    sim.run(40_000).unwrap();
    let m = sim.measures();
    let stress = m.periodic.unwrap().contact_stress;
    // LAMMPS's 40000-step thermo line; LIGGGHTS differs from it by < 0.2 %.
    let lammps = [1075275.2, 1091867.4, 1521659.8];
    for a in 0..3 {
        let rel = (stress[(a, a)] - lammps[a]).abs() / lammps[a];
        // The tolerance: within 1 % on each normal stress.
        assert!(
            rel < 0.01,
            "σ[{a}{a}] = {} vs LAMMPS {} ({:.3} %)",
            stress[(a, a)],
            lammps[a],
            100.0 * rel
        );
    }
    // And within 0.05 on the coordination number.
    assert!(
        (m.coordination_number - 6.414).abs() < 0.05,
        "Z = {}",
        m.coordination_number
    );
}
