//! Run-time selection of the instruction set for the crate's vectorisable loops.
//!
//! The crate is built for the baseline target (x86-64: SSE2), so that one binary runs
//! everywhere. The few hot loops that benefit from wider vectors (kernel matrices, their
//! gradients, the unblocked leaves of the SPD inverse, cross-covariances) are written once as
//! an `#[inline(always)]` function and compiled three times by [`multiversion!`]: with
//! AVX-512F, with AVX2, and for the baseline, the best one chosen at run time
//! (`is_x86_feature_detected!`, which caches its answer). Only the vector width changes: no
//! variant enables FMA, and Rust never contracts or reorders floating-point operations, so
//! all three perform the same IEEE operations in the same order and give bit-identical
//! results on every machine.

/// Define `fn name(args) -> ret` that calls the `#[inline(always)]` function `body` with the
/// same arguments, compiled for AVX-512F or AVX2 when the CPU has them (x86-64), for the
/// baseline target otherwise.
///
/// ```ignore
/// multiversion! {
///     /// Docs of the dispatching function.
///     pub(crate) fn scale(v: &mut [f64], s: f64) => scale_body
/// }
/// #[inline(always)]
/// fn scale_body(v: &mut [f64], s: f64) { for x in v { *x *= s } }
/// ```
macro_rules! multiversion {
    (
        $(#[$meta:meta])*
        $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)? => $body:ident
    ) => {
        $(#[$meta])*
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx512f")]
                fn avx512($($arg: $ty),*) $(-> $ret)? {
                    $body($($arg),*)
                }
                #[target_feature(enable = "avx2")]
                fn avx2($($arg: $ty),*) $(-> $ret)? {
                    $body($($arg),*)
                }
                if std::arch::is_x86_feature_detected!("avx512f") {
                    // SAFETY: the CPU supports AVX-512F (checked just above).
                    return unsafe { avx512($($arg),*) };
                }
                if std::arch::is_x86_feature_detected!("avx2") {
                    // SAFETY: the CPU supports AVX2 (checked just above).
                    return unsafe { avx2($($arg),*) };
                }
            }
            $body($($arg),*)
        }
    };
}

pub(crate) use multiversion;
