//! The first iteration's design: a Halton sequence scrambled by random digit permutations
//! (one permutation per dimension and digit position, drawn from the campaign's seed), so
//! that it no longer starts at the lower corner and differs between seeds.

use rand::RngExt;
use rand_pcg::Pcg64;

/// `n` points of the scrambled Halton sequence in `[0, 1)^dim`.
pub fn scrambled_halton(n: usize, dim: usize, rng: &mut Pcg64) -> Vec<Vec<f64>> {
    let bases = first_primes(dim);
    // Enough digits that the truncated tail is below double precision.
    let perms: Vec<Vec<Vec<u64>>> = bases
        .iter()
        .map(|&b| {
            let digits = (53.0 * 2f64.ln() / (b as f64).ln()).ceil() as usize;
            (0..digits).map(|_| permutation(b, rng)).collect()
        })
        .collect();
    (0..n as u64)
        .map(|i| {
            bases
                .iter()
                .zip(&perms)
                .map(|(&b, p)| radical_inverse(i, b, p))
                .collect()
        })
        .collect()
}

/// The scrambled radical inverse of `i` in base `b`, every digit position permuted.
fn radical_inverse(mut i: u64, b: u64, perms: &[Vec<u64>]) -> f64 {
    let inv = 1.0 / b as f64;
    let mut scale = inv;
    let mut value = 0.0;
    for perm in perms {
        value += perm[(i % b) as usize] as f64 * scale;
        i /= b;
        scale *= inv;
    }
    value.min(1.0 - f64::EPSILON)
}

/// A uniformly random permutation of `0..b` (Fisher–Yates).
fn permutation(b: u64, rng: &mut Pcg64) -> Vec<u64> {
    let mut p: Vec<u64> = (0..b).collect();
    for k in (1..p.len()).rev() {
        p.swap(k, rng.random_range(0..=k));
    }
    p
}

/// The first `n` primes, the Halton bases.
fn first_primes(n: usize) -> Vec<u64> {
    let mut primes: Vec<u64> = Vec::with_capacity(n);
    let mut c = 2u64;
    while primes.len() < n {
        if primes
            .iter()
            .take_while(|&&p| p * p <= c)
            .all(|&p| !c.is_multiple_of(p))
        {
            primes.push(c);
        }
        c += 1;
    }
    primes
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn unscrambled_radical_inverse_matches_van_der_corput() {
        // Identity permutations give the textbook sequence: base 2 → 0, 1/2, 1/4, 3/4; base 3 → 1/3, 2/3, 1/9.
        let id = |b: u64| vec![(0..b).collect::<Vec<_>>(); 40];
        let v: Vec<f64> = (0..4).map(|i| radical_inverse(i, 2, &id(2))).collect();
        assert_eq!(v, vec![0.0, 0.5, 0.25, 0.75]);
        assert!((radical_inverse(3, 3, &id(3)) - 1.0 / 9.0).abs() < 1e-15);
        assert_eq!(first_primes(6), vec![2, 3, 5, 7, 11, 13]);
    }

    #[test]
    fn scrambled_design_is_stratified_seeded_and_in_the_cube() {
        let mut rng = Pcg64::seed_from_u64(7);
        let pts = scrambled_halton(64, 5, &mut rng);
        assert!(pts.iter().flatten().all(|&u| (0.0..1.0).contains(&u)));
        // Digit scrambling keeps the base-2 stratification: each half of dimension 0 holds 32 points,
        // and each third of dimension 1 holds 21 or 22 of the first 64.
        assert_eq!(pts.iter().filter(|p| p[0] < 0.5).count(), 32);
        for k in 0..3 {
            let c = pts.iter().filter(|p| (p[1] * 3.0) as usize == k).count();
            assert!((21..=22).contains(&c), "third {k}: {c}");
        }
        let again = scrambled_halton(64, 5, &mut Pcg64::seed_from_u64(7));
        assert_eq!(pts, again);
        let other = scrambled_halton(64, 5, &mut Pcg64::seed_from_u64(8));
        assert_ne!(pts, other);
    }
}
