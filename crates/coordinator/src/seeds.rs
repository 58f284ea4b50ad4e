//! Job seeds derived from (campaign seed, iteration, index).

/// SplitMix64's finaliser: a bijective mix with full avalanche, so nearby
/// inputs give unrelated seeds.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of job `index` of `iteration` in a campaign seeded `campaign_seed`.
pub fn job_seed(campaign_seed: u64, iteration: u64, index: u64) -> u64 {
    mix(mix(mix(campaign_seed) ^ iteration) ^ index)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;

    #[test]
    fn seeds_are_reproducible_and_distinct_across_a_campaign() {
        assert_eq!(job_seed(7, 2, 3), job_seed(7, 2, 3));
        let seeds: HashSet<u64> = (0..50)
            .flat_map(|it| (0..200).map(move |i| job_seed(7, it, i)))
            .collect();
        assert_eq!(seeds.len(), 50 * 200, "no collision among 10 000 jobs");
        assert_ne!(
            job_seed(7, 0, 1),
            job_seed(7, 1, 0),
            "iteration and index are not interchangeable"
        );
    }
}
