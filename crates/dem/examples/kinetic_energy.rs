//! Where the kinetic energy of a cluster sample sits and how fast it decays:
//! a protocol restart file held at fixed box (or one of its clusters alone,
//! in open space), with K split per cluster into the centre-of-mass
//! translation, the rigid rotation and the internal (vibration) part, and U
//! into the bonds' and the inter-cluster contacts' energies.
//!
//! `cargo run --release -p smectite-dem --example kinetic_energy -- PRESET RESTART STEPS EVERY MODE [TANGENTIAL]`
//! MODE is `sample` (the whole state, box held) or `cluster` (cluster 0 alone);
//! TANGENTIAL is `none` (the preset's law) or `restitution` (the intra-cluster
//! sliding spring damped for the preset's restitution, as its normal spring is).

use smectite_dem::cluster::geometry::unwrap;
use smectite_dem::contact::{ContactLaws, Damping, SlidingFriction, damping_for_restitution};
use smectite_dem::io::restart::read_state;
use smectite_dem::protocol::presets::preset;
use smectite_dem::sample::assemble::seed_bonds;
use smectite_dem::sample::laws::contact_laws;
use smectite_dem::sample::parameters::ModelParameters;
use smectite_dem::{AxisControl, Domain, NO_CLUSTER, Particles, Simulation, Vec3};
use std::collections::BTreeMap;

/// Energies of one instant [J].
#[derive(Default)]
struct Split {
    centre_of_mass: f64,
    rigid_rotation: f64,
    internal: f64,
    spin: f64,
}

/// K split per cluster: ½ M V², ½ Ω·L of the rigid rotation (L and the
/// inertia tensor include the particles' own spins), and the rest.
fn split(p: &Particles, box_lengths: Vec3) -> Split {
    let mut members: BTreeMap<u32, Vec<usize>> = BTreeMap::new();
    for (k, &c) in p.cluster.iter().enumerate() {
        members.entry(c).or_default().push(k);
    }
    let mut s = Split::default();
    for (&c, idx) in &members {
        let spin: f64 = idx
            .iter()
            .map(|&k| 0.5 * p.inertia[k] * p.angular_velocity[k].norm_squared())
            .sum();
        let total = spin
            + idx
                .iter()
                .map(|&k| 0.5 * p.mass[k] * p.velocity[k].norm_squared())
                .sum::<f64>();
        s.spin += spin;
        if c == NO_CLUSTER {
            s.internal += total;
            continue;
        }
        let x = unwrap(
            &idx.iter().map(|&k| p.position[k]).collect::<Vec<_>>(),
            box_lengths,
        );
        let mass: f64 = idx.iter().map(|&k| p.mass[k]).sum();
        let centre = idx
            .iter()
            .zip(&x)
            .map(|(&k, x)| x * p.mass[k])
            .sum::<Vec3>()
            / mass;
        let velocity = idx.iter().map(|&k| p.velocity[k] * p.mass[k]).sum::<Vec3>() / mass;
        let mut momentum = Vec3::zeros();
        let mut inertia = nalgebra::Matrix3::<f64>::zeros();
        for (&k, x) in idx.iter().zip(&x) {
            let d = x - centre;
            momentum += d.cross(&(p.velocity[k] - velocity)) * p.mass[k]
                + p.angular_velocity[k] * p.inertia[k];
            inertia += (nalgebra::Matrix3::identity() * d.norm_squared() - d * d.transpose())
                * p.mass[k]
                + nalgebra::Matrix3::identity() * p.inertia[k];
        }
        let omega = inertia
            .try_inverse()
            .map(|i| i * momentum)
            .unwrap_or_default();
        let translation = 0.5 * mass * velocity.norm_squared();
        let rotation = 0.5 * omega.dot(&momentum);
        s.centre_of_mass += translation;
        s.rigid_rotation += rotation;
        s.internal += total - translation - rotation;
    }
    s
}

/// Cluster 0 of `sim` alone in open space, its bonds' histories kept.
fn cluster_alone(
    sim: &Simulation<ContactLaws>,
    laws: ContactLaws,
) -> Result<Simulation<ContactLaws>, Box<dyn std::error::Error>> {
    let p = sim.particles();
    let lengths = sim.domain().periodic_box().map(|b| b.lengths).unwrap();
    let idx: Vec<usize> = (0..p.len()).filter(|&k| p.cluster[k] == 0).collect();
    let x = unwrap(
        &idx.iter().map(|&k| p.position[k]).collect::<Vec<_>>(),
        lengths,
    );
    let mut alone = Particles::new();
    let mut new_index = BTreeMap::new();
    for (n, (&k, x)) in idx.iter().zip(&x).enumerate() {
        let density = p.mass[k] / (4.0 / 3.0 * std::f64::consts::PI * p.radius[k].powi(3));
        alone.push_sphere(*x, p.radius[k], density, p.species[k]);
        alone.cluster[n] = 0;
        alone.velocity[n] = p.velocity[k];
        alone.angular_velocity[n] = p.angular_velocity[k];
        new_index.insert(k, n);
    }
    let bonds: Vec<_> = sim
        .contacts()
        .filter_map(|c| {
            let (p, i) = (new_index.get(&c.p)?, new_index.get(&c.i)?);
            Some((*p.min(i), *p.max(i), *c.history))
        })
        .collect();
    let mut out = Simulation::new(alone, laws, Domain::Open, sim.settings().clone())?;
    seed_bonds(&mut out, &bonds);
    Ok(out)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize, default: &str| args.get(i).cloned().unwrap_or_else(|| default.into());
    let p = preset(&arg(0, "febex-water-nc")).ok_or("unknown preset")?;
    let restart = arg(1, "runs/nc20/restart_1_isotropic.json");
    let steps: u64 = arg(2, "100000").parse()?;
    let every: u64 = arg(3, "2000").parse()?;
    let mode = arg(4, "sample");
    let tangential = arg(5, "none");
    let ModelParameters::DualPorosity(model) = p.model else {
        return Err("a dual-porosity preset is needed".into());
    };
    let mut laws = contact_laws(&p.model)?;
    if tangential == "restitution" {
        let m = 0.5 * model.density_kg_per_m3 * 4.0 / 3.0
            * std::f64::consts::PI
            * model.particle_radius_m.powi(3);
        for (_, intra, law) in laws.iter_mut() {
            if let (true, Some(f)) = (intra, law.sliding) {
                let f = f.params();
                let c = damping_for_restitution(f.stiffness, model.restitution, m)?;
                law.sliding = Some(SlidingFriction::new(
                    f.stiffness,
                    Damping::Absolute(c),
                    f.friction,
                )?);
            }
        }
    }
    let mut sim = Simulation::from_state(read_state(restart.as_ref())?, laws.clone())?;
    for a in 0..3 {
        sim.set_control(a, AxisControl::Fixed)?;
    }
    if mode == "cluster" {
        sim = cluster_alone(&sim, laws)?;
    }
    let dt = sim.settings().dt;
    println!(
        "# dt {dt:.3e} s, {} particles, {mode}, tangential damping {tangential}",
        sim.particles().len()
    );
    println!("step t_s K K_com K_rigid_rot K_internal K_spin U_bonds U_inter K/U sigma_mean_pa");
    let mut done = 0;
    loop {
        let lengths = sim
            .domain()
            .periodic_box()
            .map(|b| b.lengths)
            .unwrap_or(Vec3::repeat(f64::INFINITY));
        let m = sim.measures();
        let s = split(sim.particles(), lengths);
        let cluster = &sim.particles().cluster;
        let (mut bonds, mut inter) = (0.0, 0.0);
        for c in sim.contacts() {
            if cluster[c.p] == cluster[c.i] && cluster[c.p] != NO_CLUSTER {
                bonds += c.elastic_energy;
            } else {
                inter += c.elastic_energy;
            }
        }
        let sigma = m
            .periodic
            .as_ref()
            .map(|b| (b.contact_stress + b.kinetic_stress).trace() / 3.0)
            .unwrap_or(0.0);
        println!(
            "{done} {:.4e} {:.4e} {:.4e} {:.4e} {:.4e} {:.4e} {:.4e} {:.4e} {:.4e} {:.4e}",
            done as f64 * dt,
            m.kinetic_energy,
            s.centre_of_mass,
            s.rigid_rotation,
            s.internal,
            s.spin,
            bonds,
            inter,
            m.energy_ratio,
            sigma
        );
        if done >= steps {
            break;
        }
        sim.run(every)?;
        done += every;
    }
    Ok(())
}
