//! Bit-identical trajectories: any thread count, and a run continued from a
//! restart file.

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use smectite_dem::io::dense::read_packing;
use smectite_dem::io::restart::{read_state, write_state};
use smectite_dem::{AxisControl, Simulation, Vec3, peers};
use std::path::Path;

/// 500 spheres of the peers' dense packing with random velocities and spins,
/// compressed fast along z (20 % in 1000 steps) and servo-controlled along x, on `threads` threads.
fn agitated(threads: usize) -> Simulation {
    let mut sim = compressed(threads);
    sim.set_control(
        0,
        AxisControl::StressServo {
            target_pa: 2e5,
            gain: 1e-4,
        },
    )
    .unwrap();
    sim
}

/// The same spheres and motion, compressed along z only (no servo).
fn compressed(threads: usize) -> Simulation {
    let mut packing = read_packing(Path::new("tests/data/dense_N1000.txt")).unwrap();
    packing.position.truncate(500);
    packing.radius.truncate(500);
    let mut sim = peers::simulation(&packing, threads).unwrap();
    let mut rng = Pcg64::seed_from_u64(7);
    let mut random =
        move || Vec3::new(rng.random(), rng.random(), rng.random()) - Vec3::repeat(0.5);
    let p = sim.particles_mut();
    for k in 0..p.len() {
        p.velocity[k] = random() * 2.0;
        p.angular_velocity[k] = random() * 1e5;
    }
    sim
}

#[test]
fn one_and_two_threads_give_the_same_trajectory() {
    let mut one = agitated(1);
    let mut two = agitated(2);
    for _ in 0..4 {
        one.run(250).unwrap();
        two.run(250).unwrap();
        assert_eq!(
            one.particles(),
            two.particles(),
            "after {} steps",
            one.step_count()
        );
    }
    assert!(
        one.neighbours().builds() > 2,
        "the run must cross list rebuilds"
    );
    let contacts = one.measures().contacts;
    assert!(contacts > 20, "the run must have contacts, has {contacts}");
    // The states differ only in the recorded thread count.
    assert_eq!(one.neighbours(), two.neighbours());
    assert_eq!(one.domain(), two.domain());
    assert_eq!(one.measures(), two.measures());
}

/// Without a servo `run` ends each step together with the next step's first
/// half-kick and drift; that must be the trajectory of single steps, on one
/// and on two threads, across list rebuilds.
#[test]
fn a_run_gives_the_bits_of_single_steps() {
    let mut runs = Vec::new();
    for threads in [1, 2] {
        let (mut whole, mut single) = (compressed(threads), compressed(threads));
        whole.run(300).unwrap();
        whole.run(300).unwrap();
        for _ in 0..600 {
            single.step().unwrap();
        }
        assert_eq!(whole.particles(), single.particles(), "{threads} thread(s)");
        assert_eq!(whole.neighbours(), single.neighbours());
        assert_eq!(whole.domain(), single.domain());
        assert!(
            whole.neighbours().builds() > 2,
            "the run must cross list rebuilds"
        );
        runs.push(whole);
    }
    assert_eq!(runs[0].particles(), runs[1].particles());
}

#[test]
fn a_restart_continues_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("state.json");
    let mut straight = agitated(1);
    straight.run(400).unwrap();
    write_state(straight.state(), &file).unwrap();
    straight.run(400).unwrap();

    let state = read_state(&file).unwrap();
    let mut resumed = Simulation::from_state(state, straight.laws().clone()).unwrap();
    assert_eq!(resumed.step_count(), 400);
    resumed.run(400).unwrap();
    assert_eq!(resumed.state(), straight.state());
    assert!(
        resumed
            .neighbours()
            .history()
            .iter()
            .any(|h| h.sliding_spring.norm() > 0.0)
    );
}

#[test]
fn a_restart_of_an_older_layout_is_refused_naming_the_format() {
    // Version 1 wrote the bare state: its bond histories stored metres, so
    // reading it as the present layout would corrupt every bond.
    let dir = tempfile::tempdir().unwrap();
    let (current, old) = (dir.path().join("new.json"), dir.path().join("old.json"));
    let sim = agitated(1);
    write_state(sim.state(), &current).unwrap();
    std::fs::write(&old, serde_json::to_string(sim.state()).unwrap()).unwrap();
    assert_eq!(&read_state(&current).unwrap(), sim.state());
    let err = read_state(&old).unwrap_err().to_string();
    assert!(
        err.contains("restart format 1") && err.contains("expected 2"),
        "{err}"
    );
}
