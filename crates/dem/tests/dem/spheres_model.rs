//! The plain-sphere model as data: LAMMPS data files, the model's law and
//! calibration names, the shipped example files, and protocols of
//! strain-controlled stages switched by stress thresholds.

use smectite_dem::io::lammps_data::{parse_data_file, read_data_file};
use smectite_dem::protocol::spec::{AxisDrive, SpecError, StopCondition, StressMeasure};
use smectite_dem::protocol::{Flow, ProtocolError, RunOptions};
use smectite_dem::spheres::{SphereJob, SphereModel, SphereParameterError, run};
use smectite_dem::{DemError, Vec3};
use std::path::Path;

fn example(name: &str) -> SphereJob {
    let path = format!("{}/../../config/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    toml::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
}

const SMALL_DATA: &str = "three spheres

3 atoms
1 atom types

0 1e-4 xlo xhi
-1e-4 1e-4 ylo yhi
0 3e-4 zlo zhi

Atoms # sphere

2 1 2.0e-5 2650.0 5e-5 0.0 1e-4
1 1 2.4e-5 2500.0 1e-5 2e-5 3e-5 1 0 -1
3 1 2.0e-5 2650.0 9e-5 -9e-5 2e-4

Velocities

1 0.1 0 0 0 0 5
";

#[test]
fn data_file_gives_box_radii_densities_images_and_velocities() {
    let data = parse_data_file(SMALL_DATA, "small").unwrap();
    assert_eq!(data.periodic_box.lengths, Vec3::new(1e-4, 2e-4, 3e-4));
    let ids: Vec<u64> = data.atoms.iter().map(|a| a.id).collect();
    assert_eq!(ids, [1, 2, 3], "atoms in id order");
    let first = &data.atoms[0];
    assert_eq!(first.radius, 1.2e-5);
    assert_eq!(first.density, 2500.0);
    // Image flags 1 0 −1 shift by +Lx and −Lz.
    assert!((first.position - Vec3::new(1.1e-4, 2e-5, -2.7e-4)).norm() < 1e-18);
    assert_eq!(first.velocity, Vec3::new(0.1, 0.0, 0.0));
    assert_eq!(first.angular_velocity, Vec3::new(0.0, 0.0, 5.0));
    let p = data.particles();
    let mass = 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * 1.2e-5f64.powi(3);
    assert!((p.mass[0] / mass - 1.0).abs() < 1e-14);
}

fn parse_error(text: &str) -> (usize, String) {
    match parse_data_file(text, "bad") {
        Err(DemError::Parse { line, message, .. }) => (line, message),
        other => panic!("expected a parse error, got {other:?}"),
    }
}

#[test]
fn wrong_atom_style_or_missing_radii_name_the_line() {
    let atomic = SMALL_DATA.replace("Atoms # sphere", "Atoms # atomic");
    let (line, message) = parse_error(&atomic);
    assert_eq!(line, 10);
    assert!(message.contains("atom style sphere"), "{message}");
    // Atom-style-atomic lines (id type x y z): no diameter, so no radius.
    let no_radii = SMALL_DATA.replace("2 1 2.0e-5 2650.0 5e-5 0.0 1e-4", "2 1 5e-5 0.0 1e-4");
    let (line, message) = parse_error(&no_radii);
    assert_eq!(line, 12);
    assert!(message.contains("no radii"), "{message}");
    let zero = SMALL_DATA.replace("3 1 2.0e-5 2650.0", "3 1 0.0 2650.0");
    let (line, message) = parse_error(&zero);
    assert_eq!(line, 14);
    assert!(message.contains("diameter"), "{message}");
    let missing = SMALL_DATA.replace("3 atoms", "4 atoms");
    assert!(parse_error(&missing).1.contains("4 atoms"));
}

#[test]
fn shipped_examples_parse_and_give_the_peers_law() {
    for name in ["spheres-iso-oedometric.toml", "spheres-load-unload.toml"] {
        let job = example(name);
        job.protocol.validate().unwrap();
        let law = job.model.contact_law().unwrap();
        assert!(law.sliding.is_some() && law.rolling_torque.is_none() && law.cohesion.is_none());
    }
}

#[test]
fn unknown_effect_names_the_field() {
    let path = format!(
        "{}/../../config/spheres-load-unload.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(path).unwrap().replace(
        "skin = 2.68e-6",
        "skin = 2.68e-6\n[model.effects.rolling_epsd]\nmu_r = 0.1",
    );
    let error = toml::from_str::<SphereJob>(&text).unwrap_err().to_string();
    assert!(
        error.contains("rolling_epsd") && error.contains("rolling_cdt"),
        "{error}"
    );
}

#[test]
fn calibration_names_set_their_parameter_and_null_effects_stay_off() {
    let mut model = example("spheres-load-unload.toml").model;
    assert_eq!(
        model.set("mu_r", 0.1),
        Err(SphereParameterError::EffectOff {
            name: "mu_r".into(),
            effect: "rolling_cdt"
        })
    );
    assert!(matches!(
        model.set("k1", 1.0),
        Err(SphereParameterError::Unknown(_))
    ));
    let text = "normal = \"hertz\"\nkn = 1e9\nkt = 5e8\ngamma_n = 0.0\nmu = 0.3\ndt = 1e-9\n\
                [effects.rolling_cdt]\nmu_r = 0.0\n[effects.cohesion_sjkr]\nenergy_density = 0.0\n";
    let mut model: SphereModel = toml::from_str(text).unwrap();
    let law = model.contact_law().unwrap();
    assert!(
        law.rolling_torque.is_none() && law.cohesion.is_none(),
        "null values switch off"
    );
    for (name, value) in [
        ("kn", 2e9),
        ("kt", 1e9),
        ("gamma_n", 1e5),
        ("mu", 0.5),
        ("dt", 2e-9),
    ] {
        model.set(name, value).unwrap();
    }
    model.set("mu_r", 0.2).unwrap();
    model.set("cohesion_energy_density", 3e5).unwrap();
    assert_eq!(
        (model.kn, model.kt, model.gamma_n, model.mu, model.dt),
        (2e9, 1e9, 1e5, 0.5, 2e-9)
    );
    let law = model.contact_law().unwrap();
    assert_eq!(law.rolling_torque.unwrap().params().friction, 0.2);
    assert_eq!(law.cohesion.unwrap().params().energy_density, 3e5);
    model.set("mu_r", -1.0).unwrap();
    assert!(
        model
            .contact_law()
            .unwrap_err()
            .to_string()
            .contains("effects.rolling_cdt.mu_r")
    );
}

/// A gas of 125 spheres (radii 12–14.6 µm, the peers' law) on a jittered
/// lattice at solid fraction ≈ 0.26, written as a data file in `dir`.
fn small_gas(dir: &Path) -> std::path::PathBuf {
    let (n, spacing) = (5, 3.4e-5);
    let length = n as f64 * spacing;
    let mut text = format!(
        "small gas\n\n{} atoms\n1 atom types\n\n0 {length:e} xlo xhi\n0 {length:e} ylo yhi\n0 {length:e} zlo zhi\n\nAtoms # sphere\n\n",
        n * n * n
    );
    let mut id = 0;
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                id += 1;
                let r = 12.2e-6 + 2.4e-6 * ((id * 37) % 11) as f64 / 10.0;
                let jitter = 2e-6 * (((id * 13) % 7) as f64 / 6.0 - 0.5);
                let x = [i, j, k].map(|c| (c as f64 + 0.5) * spacing + jitter);
                text += &format!(
                    "{id} 1 {:e} 2650.0 {:e} {:e} {:e}\n",
                    2.0 * r,
                    x[0],
                    x[1],
                    x[2]
                );
            }
        }
    }
    let path = dir.join("gas.data");
    std::fs::write(&path, text).unwrap();
    path
}

/// The iso-then-oedometric example on the small gas, rates ×10.
fn small_job(dir: &Path) -> SphereJob {
    let mut job = example("spheres-iso-oedometric.toml");
    job.data_file = small_gas(dir);
    job.protocol = job.protocol.with_strain_rate_scaled(10.0);
    job
}

/// Which stress of a record a threshold looks at.
type StressOf = fn(&smectite_dem::protocol::curve::CurveRecord) -> f64;

fn run_job(job: &SphereJob) -> Result<smectite_dem::protocol::RunOutput, ProtocolError> {
    run(job, &RunOptions::default(), &mut |_| Flow::Continue)
}

#[test]
fn stages_switch_where_their_stress_thresholds_are_crossed_either_way() {
    let dir = tempfile::tempdir().unwrap();
    let mut job = small_job(dir.path());
    // Then load–unload–reload along z, the unloading by extension.
    let zz = |pa| StopCondition::StressAtLeast {
        measure: smectite_dem::protocol::spec::StressMeasure::Zz,
        pa,
    };
    // Checked every 10 steps at ×10 (sample_every scales with the rate), the
    // isotropic stage stops at its threshold instead of overshooting it, so the
    // oedometric stage starts looser: room to reach 1 MPa, which is all a step
    // limit is for here.
    job.protocol.stages[1].max_steps *= 2;
    let oedometric = job.protocol.stages[1].clone();
    let mut unload = oedometric.clone();
    unload.name = "unload".into();
    unload.axes[2] = AxisDrive::StrainPerStep(1e-5);
    unload.until = vec![StopCondition::StressAtMost {
        measure: smectite_dem::protocol::spec::StressMeasure::Zz,
        pa: 3e5,
    }];
    let mut reload = oedometric.clone();
    reload.name = "reload".into();
    reload.until = vec![zz(1.5e6)];
    job.protocol.stages.extend([unload, reload]);
    job.protocol.validate().unwrap();
    let out = run_job(&job).unwrap();
    let thresholds: [(&str, StressOf, f64, bool); 4] = [
        ("isotropic", |r| r.sigma_mean_pa, 1e5, true),
        ("oedometric", |r| r.sigma_zz_pa, 1e6, true),
        ("unload", |r| r.sigma_zz_pa, 3e5, false),
        ("reload", |r| r.sigma_zz_pa, 1.5e6, true),
    ];
    let records = &out.curve.records;
    for (name, stress, pa, rising) in thresholds {
        let stage: Vec<_> = out.curve.stage(name).collect();
        let last = stage.last().unwrap();
        let crossed = |s: f64| if rising { s >= pa } else { s <= pa };
        // The stage ends at the first check (every sample_every steps) past its threshold.
        assert!(crossed(stress(last)), "{name}: {} vs {pa}", stress(last));
        for r in &stage[..stage.len() - 1] {
            assert!(!crossed(stress(r)), "{name} went on past its threshold");
        }
        assert!(
            stage
                .windows(2)
                .all(|w| w[1].step - w[0].step == job.protocol.sample_every)
        );
    }
    // The oedometric stages keep x and y: the void ratio moves with L_z alone.
    let unload: Vec<_> = out.curve.stage("unload").collect();
    assert!(
        unload.last().unwrap().e > unload[0].e,
        "extension opens the packing"
    );
    // Summed sphere volumes against the solids volume: rounding only.
    assert!(
        records.iter().all(|r| r.e_micro.abs() < 1e-12),
        "one sphere per aggregate"
    );
}

#[test]
fn a_threshold_never_reached_is_a_stage_limit_error() {
    let dir = tempfile::tempdir().unwrap();
    let mut job = small_job(dir.path());
    job.protocol.stages.truncate(1);
    // 2000 steps take the gas (φ ≈ 0.26) to φ ≈ 0.47: its spheres touch
    // (from φ ≈ 0.37), so the refusal's bound lets it run, and it does not
    // reach 1e5 Pa.
    job.protocol.stages[0].max_steps = 2000;
    match run_job(&job) {
        Err(ProtocolError::StageLimit {
            stage,
            max_steps,
            targets,
            ..
        }) => {
            assert_eq!((stage.as_str(), max_steps), ("isotropic", 2000));
            assert!(targets.contains("Mean"), "{targets}");
        }
        other => panic!(
            "expected the stage limit, got {:?}",
            other.map(|o| o.curve.records.len())
        ),
    }
}

#[test]
fn engineering_strain_moves_the_side_at_a_constant_rate() {
    // L^n = L^0 (1 + r n), as `fix deform erate`: after n steps the box
    // volume follows L_z alone (x, y fixed); e + 1 ∝ V.
    let dir = tempfile::tempdir().unwrap();
    let mut job = small_job(dir.path());
    job.protocol.stages.truncate(1);
    let stage = &mut job.protocol.stages[0];
    stage.axes = [
        AxisDrive::Fixed,
        AxisDrive::Fixed,
        AxisDrive::EngineeringStrainPerStep(-1e-3),
    ];
    stage.until = vec![StopCondition::Steps(300)];
    // Below 1/|r| = 1000 steps, where the side would reach zero length.
    stage.max_steps = 300;
    let out = run_job(&job).unwrap();
    let data = read_data_file(&job.data_file).unwrap();
    let l0 = data.periodic_box.lengths.z;
    let solids: f64 = data
        .atoms
        .iter()
        .map(|a| 4.0 / 3.0 * std::f64::consts::PI * a.radius.powi(3))
        .sum();
    let area = data.periodic_box.lengths.x * data.periodic_box.lengths.y;
    for r in &out.curve.records {
        let lz = l0 * (1.0 - 1e-3 * r.step as f64);
        // Summing 300 length increments rounds at ~1e-16 each: 1e-12 is loose.
        assert!(
            ((1.0 + r.e) * solids / (area * lz) - 1.0).abs() < 1e-12,
            "step {}",
            r.step
        );
    }
}

/// The field a refused job's protocol error names.
fn refused_field(job: &SphereJob) -> String {
    match run_job(job) {
        Err(ProtocolError::Spec(SpecError::Invalid { field, .. })) => field,
        other => panic!(
            "expected a refusal before the run, got {:?}",
            other.map(|o| o.curve.records.len())
        ),
    }
}

#[test]
fn a_compression_too_short_for_any_sphere_to_touch_is_refused_before_running() {
    // The gas is at rest; under the box's affine strain its first two
    // spheres touch at a length factor of 0.886 (φ ≈ 0.37). 500 steps of
    // 1e-4 isotropic strain (the example ×10) reach e^{−0.05} = 0.951: no
    // contact, so the stress stays exactly zero and 1e5 Pa cannot be met.
    let dir = tempfile::tempdir().unwrap();
    let mut job = small_job(dir.path());
    job.protocol.stages[0].max_steps = 500;
    assert_eq!(refused_field(&job), "stages[0].max_steps");
    let err = run_job(&job).unwrap_err().to_string();
    assert!(err.contains("touch") && err.contains("0.951"), "{err}");
    let data = read_data_file(&job.data_file).unwrap();
    let touch = smectite_dem::spheres::reach::touching_factor(&data).unwrap();
    assert!((touch - 0.886).abs() < 1e-3, "{touch}");
    // With steps enough to reach it (1300 steps: 0.878) it runs.
    job.protocol.stages[0].max_steps = 1300;
    assert!(smectite_dem::spheres::reach::check_reachable(&data, &job.protocol).is_ok());
}

#[test]
fn an_extension_asked_to_raise_the_stress_is_refused_naming_the_condition() {
    let dir = tempfile::tempdir().unwrap();
    let mut job = small_job(dir.path());
    let mut unload = job.protocol.stages[1].clone();
    unload.name = "unload".into();
    unload.axes[2] = AxisDrive::StrainPerStep(1e-5);
    // Asks σ_zz to rise while the box only extends along z.
    job.protocol.stages.push(unload.clone());
    assert_eq!(refused_field(&job), "stages[2].until[0]");
    // Unloading to a lower σ_zz is what an extension does: accepted.
    job.protocol.stages[2].until = vec![StopCondition::StressAtMost {
        measure: StressMeasure::Zz,
        pa: 3e5,
    }];
    job.protocol.validate().unwrap();
    // And a compression asked to lower the stress is refused the same way.
    job.protocol.stages[1].until = job.protocol.stages[2].until.clone();
    assert_eq!(refused_field(&job), "stages[1].until[0]");
}

#[test]
fn a_compression_past_zero_box_length_is_refused_naming_max_steps() {
    // L^n = L^0 (1 − 1e-3 n) reaches zero at n = 1000.
    let dir = tempfile::tempdir().unwrap();
    let mut job = small_job(dir.path());
    job.protocol.stages.truncate(1);
    let stage = &mut job.protocol.stages[0];
    stage.axes[2] = AxisDrive::EngineeringStrainPerStep(-1e-3);
    stage.max_steps = 1000;
    assert_eq!(refused_field(&job), "stages[0].max_steps");
    job.protocol.stages[0].max_steps = 999;
    job.protocol.validate().unwrap();
}
