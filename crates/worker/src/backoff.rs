//! Capped exponential backoff with seeded jitter, for every retry against the
//! coordinator. Jitter spreads a fleet of workers that lost the coordinator at
//! the same moment, so they do not all knock again in the same millisecond.

use std::time::Duration;

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

/// Delay generator: attempt `n` waits a uniform draw in `[d/2, d]` with
/// `d = min(cap, base * 2^n)` ("equal jitter": never less than half the nominal
/// delay, so the backoff still grows).
#[derive(Debug, Clone)]
pub struct Backoff {
    base: Duration,
    cap: Duration,
    attempt: u32,
    rng: Pcg64,
}

impl Backoff {
    /// A backoff starting at `base`, never above `cap`, with jitter drawn from `seed`.
    pub fn new(base: Duration, cap: Duration, seed: u64) -> Self {
        Self {
            base,
            cap: cap.max(base),
            attempt: 0,
            rng: Pcg64::seed_from_u64(seed),
        }
    }

    /// The nominal (jitter-free) delay of the next attempt.
    fn nominal(&self) -> Duration {
        // 2^20 * base is far beyond any sensible cap; stop doubling there.
        let factor = 1u32 << self.attempt.min(20);
        self.base.saturating_mul(factor).min(self.cap)
    }

    /// The delay before the next retry; each call counts one more failure.
    pub fn next_delay(&mut self) -> Duration {
        let nominal = self.nominal();
        self.attempt = self.attempt.saturating_add(1);
        nominal.mul_f64(self.rng.random_range(0.5..=1.0))
    }

    /// The delay before the next retry when the coordinator asked for
    /// `retry_after`: at least that long (but never above the cap, so a
    /// wrong header cannot park the worker), else the plain backoff.
    pub fn next_delay_honouring(&mut self, retry_after: Option<Duration>) -> Duration {
        let drawn = self.next_delay();
        retry_after.map_or(drawn, |asked| drawn.max(asked.min(self.cap)))
    }

    /// Forget the failures after a success, so the next outage starts small.
    pub fn reset(&mut self) {
        self.attempt = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ms(v: u64) -> Duration {
        Duration::from_millis(v)
    }

    #[test]
    fn delays_double_within_jitter_and_stop_at_the_cap() {
        let mut b = Backoff::new(ms(100), ms(1000), 7);
        // Nominal sequence 100, 200, 400, 800, 1000, 1000: each draw lies in [d/2, d].
        for nominal in [100, 200, 400, 800, 1000, 1000, 1000] {
            let d = b.next_delay();
            assert!(
                d >= ms(nominal / 2) && d <= ms(nominal),
                "{d:?} vs {nominal} ms"
            );
        }
    }

    #[test]
    fn reset_starts_again_from_the_base() {
        let mut b = Backoff::new(ms(100), ms(10_000), 1);
        for _ in 0..6 {
            b.next_delay();
        }
        b.reset();
        assert!(b.next_delay() <= ms(100));
    }

    #[test]
    fn same_seed_same_delays_other_seed_other_delays() {
        let draw = |seed| {
            let mut b = Backoff::new(ms(100), ms(5000), seed);
            (0..8).map(|_| b.next_delay()).collect::<Vec<_>>()
        };
        assert_eq!(draw(3), draw(3));
        assert_ne!(draw(3), draw(4));
    }

    #[test]
    fn a_retry_after_above_the_backoff_is_waited_and_the_cap_still_bounds_it() {
        // First nominal delay 100 ms: a 5 s Retry-After wins over its draw...
        let mut b = Backoff::new(ms(100), ms(60_000), 2);
        assert_eq!(b.next_delay_honouring(Some(ms(5000))), ms(5000));
        // ...a shorter one leaves the draw (nominal 200 ms, so in [100, 200])...
        let d = b.next_delay_honouring(Some(ms(1)));
        assert!(d >= ms(100) && d <= ms(200), "{d:?}");
        // ...and none beyond the cap is honoured.
        let mut capped = Backoff::new(ms(100), ms(2000), 2);
        assert_eq!(capped.next_delay_honouring(Some(ms(3_600_000))), ms(2000));
    }

    #[test]
    fn huge_attempt_counts_do_not_overflow() {
        let mut b = Backoff::new(Duration::from_secs(1), Duration::from_secs(60), 0);
        for _ in 0..200 {
            assert!(b.next_delay() <= Duration::from_secs(60));
        }
    }
}
