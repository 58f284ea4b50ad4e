//! Hot loops compiled twice: for the baseline x86-64 (SSE2) and for AVX2,
//! chosen at run time when the CPU has it. Both are the same operations in
//! the same order (Rust does not fuse multiply-adds on its own), so they give
//! the same bits; AVX2's three-operand encoding drops most of the register
//! copies that SSE2's two-operand form needs (`crates/dem/README.md`,
//! "Performance").

/// Evaluates `$body` compiled for AVX2 when the CPU has it, else for the
/// baseline; `$avx2` names the AVX2 copy (one per use, for profiles).
macro_rules! with_best_features {
    ($avx2:ident, $body:expr) => {{
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2")]
        fn $avx2<R>(f: impl FnOnce() -> R) -> R {
            f()
        }
        #[cfg(target_arch = "x86_64")]
        let result = if $crate::cpu::avx2_available() {
            // SAFETY: the CPU was just found to support AVX2.
            unsafe {
                $avx2(
                    #[inline(always)]
                    || $body,
                )
            }
        } else {
            $body
        };
        #[cfg(not(target_arch = "x86_64"))]
        let result = $body;
        result
    }};
}

pub(crate) use with_best_features;

#[cfg(test)]
thread_local! {
    /// Set in tests to run the baseline code on this thread.
    pub(crate) static BASELINE_ONLY: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// True if the CPU has AVX2 (the check is cached by the standard library).
#[cfg(target_arch = "x86_64")]
#[inline]
pub(crate) fn avx2_available() -> bool {
    #[cfg(test)]
    if BASELINE_ONLY.with(std::cell::Cell::get) {
        return false;
    }
    std::arch::is_x86_feature_detected!("avx2")
}
