//! Run-time choice of the instruction set for the stencil kernels.
//!
//! The kernels are written once, as plain loops over equal-length slices, and compiled twice:
//! for the baseline x86-64 target (SSE2, two `f64` per instruction) and with AVX2 enabled
//! (four per instruction); [`multiversion!`] makes the wrapper that picks one at run time, as
//! rustfft does for its FFTs. Both versions do the same IEEE operations in the same order
//! per point (no fused multiply-add: Rust never contracts `a * b + c`, and no reduction is
//! reordered), so the results are bit for bit the same whichever runs; tests check it
//! ([`set_wide`]).

use std::sync::atomic::{AtomicU8, Ordering};

/// 0: not decided yet; 1: baseline; 2: AVX2.
static WIDE: AtomicU8 = AtomicU8::new(0);

/// Whether the AVX2 versions of the kernels run: the CPU has AVX2 and neither
/// [`set_wide`]`(false)` nor the environment variable `SLURRY_SIMD=baseline` said otherwise.
#[inline]
pub fn wide() -> bool {
    match WIDE.load(Ordering::Relaxed) {
        0 => {
            let on = detect() && std::env::var("SLURRY_SIMD").map_or(true, |v| v != "baseline");
            WIDE.store(if on { 2 } else { 1 }, Ordering::Relaxed);
            on
        }
        w => w == 2,
    }
}

/// Chooses the AVX2 kernels (`true`, if the CPU has AVX2) or the baseline ones (`false`),
/// for the whole process. The results are the same either way; this is for tests and for
/// timing one against the other.
pub fn set_wide(on: bool) {
    WIDE.store(if on && detect() { 2 } else { 1 }, Ordering::Relaxed);
}

fn detect() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// `multiversion!(fn name(a: A, b: B) -> R => body);` defines `fn name(a: A, b: B) -> R`
/// that calls `body(a, b)` compiled with AVX2 when [`wide`] says so, and the baseline `body`
/// otherwise (`-> R` optional). `body` must be `#[inline(always)]`, so that it is compiled
/// into each version.
macro_rules! multiversion {
    ($(#[$m:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)?
        => $body:path;) => {
        $(#[$m])*
        #[allow(clippy::too_many_arguments)]
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2")]
                #[allow(clippy::too_many_arguments)]
                fn avx2($($arg: $ty),*) $(-> $ret)? {
                    $body($($arg),*)
                }
                if $crate::simd::wide() {
                    // SAFETY: `wide()` is true only on a CPU with AVX2 (checked at run time).
                    return unsafe { avx2($($arg),*) };
                }
            }
            $body($($arg),*)
        }
    };
}
pub(crate) use multiversion;
