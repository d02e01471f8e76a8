//! Run-time choice of SIMD instructions for the CPD loops, without `unsafe` in this crate: `pulp`'s `V3`
//! token proves that the CPU has AVX2 and FMA (it detects them once, at run time), and `V3::vectorize`
//! runs a closure compiled with those features enabled.
//!
//! `pulp` was added because of a measurement (callgrind, `frame_profile cpd 20 6`; the figures are in
//! the crate README): the E-step on `wide`'s f64x4, which fixes its instructions at compile time (SSE2 on
//! the x86-64 baseline, two 128-bit instructions per f64x4 operation), was ~60 % of the workload's
//! instructions.

use std::sync::OnceLock;

/// The instructions the E-step (and the dense M-step) run on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum SimdPath {
    /// 256-bit AVX2 vectors with FMA: x86 CPUs of the x86-64-v3 level (AVX2, FMA, BMI1/2, LZCNT, ...;
    /// `pulp`'s `V3`), detected at run time.
    Avx2Fma,
    /// `wide`'s f64x4 as compiled for the build target: SSE2 on the x86-64 baseline.
    Baseline,
}

impl SimdPath {
    /// The path the E-step takes on this machine: [`SimdPath::Avx2Fma`] when the CPU has AVX2 and FMA,
    /// else [`SimdPath::Baseline`]. Setting the environment variable `BELT_VISION_SIMD=baseline` forces
    /// the baseline (to test or time it on an AVX2 machine). Detected once per process.
    pub fn detect() -> Self {
        static PATH: OnceLock<SimdPath> = OnceLock::new();
        *PATH.get_or_init(|| {
            let forced = std::env::var("BELT_VISION_SIMD").is_ok_and(|v| v == "baseline");
            if !forced && Self::Avx2Fma.is_available() {
                Self::Avx2Fma
            } else {
                Self::Baseline
            }
        })
    }

    /// Whether this CPU can run the path.
    pub fn is_available(self) -> bool {
        match self {
            #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
            Self::Avx2Fma => pulp::x86::V3::is_available(),
            #[cfg(not(any(target_arch = "x86", target_arch = "x86_64")))]
            Self::Avx2Fma => false,
            Self::Baseline => true,
        }
    }

    /// A short name for reports.
    pub fn name(self) -> &'static str {
        match self {
            Self::Avx2Fma => "AVX2+FMA (256-bit, pulp)",
            Self::Baseline => "baseline (wide f64x4; SSE2 on x86-64)",
        }
    }

    /// The paths this CPU can run, the baseline last (both on an AVX2 machine; the tests that take a
    /// path run each).
    #[cfg(test)]
    pub(crate) fn test_paths() -> Vec<SimdPath> {
        let all = [SimdPath::Avx2Fma, SimdPath::Baseline];
        let paths: Vec<_> = all.into_iter().filter(|p| p.is_available()).collect();
        if paths.len() < all.len() {
            eprintln!("note: this CPU runs only {paths:?}; the AVX2 path is not tested here");
        }
        paths
    }
}

/// Runs `f` compiled for `path`: under [`SimdPath::Avx2Fma`] (when available) with AVX2 and FMA enabled
/// (`f` itself must be `#[inline(always)]`, else it stays a separate function compiled for the baseline),
/// so that the loops inlined into it (`#[inline(always)]`) are vectorised 256 bits wide. The compiler
/// neither reorders floating-point sums nor fuses a multiply and an add by itself, so plain scalar code
/// gives bit-identical results on both paths; only explicit `mul_add`s differ.
#[inline(always)]
pub(crate) fn vectorized<R>(path: SimdPath, f: impl FnOnce() -> R) -> R {
    match path {
        #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
        SimdPath::Avx2Fma => match pulp::x86::V3::try_new() {
            Some(simd) => simd.vectorize(f),
            None => f(),
        },
        _ => f(),
    }
}
