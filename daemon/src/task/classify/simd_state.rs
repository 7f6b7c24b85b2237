//! Clearing the upper halves of the AVX registers after faer calls.
//!
//! faer's SIMD kernels can return with the upper halves of the YMM/ZMM
//! registers dirty. On many Intel cores every later legacy-SSE instruction then
//! pays a state-transition penalty; measured here, glibc's `exp` ran ~30× slower
//! after one faer eigendecomposition (kernel evaluation for 1600 × 400 points:
//! 190 ms instead of 10 ms) until `vzeroupper` was executed. Intel's
//! optimisation manual prescribes `vzeroupper` after 256-bit AVX code and
//! before SSE code, which is what [`clear_upper_state`] does.

/// Executes `vzeroupper` when the CPU has AVX; a no-op elsewhere. Call after
/// faer routines, before scalar code that uses `exp` heavily.
#[inline]
pub(crate) fn clear_upper_state() {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: vzeroupper only requires AVX support, checked just above; it
            // zeroes bits 128.. of the vector registers, which no compiled code
            // in this (non-AVX) function keeps live across the intrinsic.
            unsafe { std::arch::x86_64::_mm256_zeroupper() };
        }
    }
}
