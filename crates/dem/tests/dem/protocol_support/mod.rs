//! Shared set-ups of the protocol tests: a preset's job on a small sample,
//! and the check that a shipped protocol file is its preset.

use smectite_dem::protocol::presets::preset;
use smectite_dem::protocol::spec::Protocol;
use smectite_dem::protocol::{Flow, ProtocolJob, RunOptions, RunOutput, run};

/// Preset `name`'s job on `clusters` clusters of `particles` particles (3
/// cluster templates) with every rate ×10, so that a run takes seconds: the
/// strain per step, the servo's rate and the δ0 ramp's α alike, so the path
/// stays the preset's.
pub fn small_job(name: &str, clusters: usize, particles: usize, seed: u64) -> ProtocolJob {
    let p = preset(name).unwrap();
    let mut sample = p.sample;
    sample.clusters = clusters;
    sample.particles_per_cluster = particles;
    sample.templates = 3;
    ProtocolJob {
        parameters: p.model,
        protocol: p.protocol.with_strain_rate_scaled(10.0),
        sample,
        seed,
    }
}

/// Runs `job` to its end with the default options.
pub fn run_job(job: &ProtocolJob) -> RunOutput {
    run(job, &RunOptions::default(), &mut |_| Flow::Continue).unwrap()
}

/// Asserts that `config/protocols/{name}.toml` parses, validates and equals
/// preset `name`'s protocol.
pub fn assert_file_is_preset(name: &str) {
    let path = format!(
        "{}/../../config/protocols/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let file: Protocol = toml::from_str(&text).unwrap();
    file.validate().unwrap();
    assert_eq!(file, preset(name).unwrap().protocol);
}
