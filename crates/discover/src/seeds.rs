//! Simulator seeds: every run of a discovery gets its own seed, a pure function of the
//! discovery's seed, the stage and the run's index (same inputs, same numbers).

/// SplitMix64's finaliser: a well-mixed 64-bit value from any input.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of run `index` of `stage` (a small tag per stage and model) under `seed`.
pub fn derive(seed: u64, stage: u64, index: u64) -> u64 {
    mix(mix(mix(seed) ^ stage) ^ index)
}
