//! Run-time choice of the instruction set for the stencil kernels.
//!
//! The kernels are written once, as plain loops over equal-length slices, and compiled three
//! times: for the baseline x86-64 target (SSE2, two `f64` per instruction), with AVX2 (four)
//! and with AVX-512 (eight). The crate-private macro `multiversion!` makes the wrapper that
//! picks the widest the CPU has, at run time, as rustfft does for its FFTs. All versions do
//! the same IEEE operations in the same order per point (no fused multiply-add: Rust never
//! contracts `a * b + c`, and no reduction is reordered), so the results are bit for bit the
//! same whichever runs; tests check it ([`set_level`]). What each level gains is in
//! `docs/performance.md`. The FFTs are not covered: rustfft chooses its own code from the
//! CPU (with fused multiply-adds where it has AVX and FMA), whatever the level here.

use std::sync::atomic::{AtomicU8, Ordering};

/// An instruction set the kernels are compiled for, narrowest first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    /// The target's baseline (SSE2 on x86-64).
    Baseline = 1,
    /// AVX2.
    Avx2 = 2,
    /// AVX-512 (foundation).
    Avx512 = 3,
}

impl Level {
    /// Every level, narrowest first.
    pub const ALL: [Level; 3] = [Level::Baseline, Level::Avx2, Level::Avx512];

    /// The level's name, as `SLURRY_SIMD` takes it.
    pub fn name(self) -> &'static str {
        match self {
            Level::Baseline => "baseline",
            Level::Avx2 => "avx2",
            Level::Avx512 => "avx512",
        }
    }

    fn from_u8(x: u8) -> Self {
        match x {
            3 => Level::Avx512,
            2 => Level::Avx2,
            _ => Level::Baseline,
        }
    }
}

/// 0: not decided yet; else the `Level` in use.
static LEVEL: AtomicU8 = AtomicU8::new(0);

/// Held while a test switches the level ([`each_level`]), so that one test does not switch
/// it under another's comparison (the tests of a binary run in parallel).
#[cfg(test)]
static LEVEL_SWITCH: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// `run()` with each instruction set the CPU has: its result, asserted the same bit for bit
/// with each (`what` names the case in the message).
#[cfg(test)]
pub(crate) fn each_level<T: PartialEq>(mut run: impl FnMut() -> T, what: &str) -> T {
    let _switch = LEVEL_SWITCH.lock().unwrap_or_else(|e| e.into_inner());
    let want = (set_level(Level::Baseline), run());
    for level in Level::ALL {
        let got = (set_level(level), run());
        assert!(
            got.1 == want.1,
            "{what}: {:?} differs from {:?}",
            got.0,
            want.0
        );
    }
    want.1
}

/// The instruction set the kernels run with: the widest the CPU has, capped by
/// [`set_level`] or, before any call of it, by the environment variable `SLURRY_SIMD`
/// (`baseline`, `avx2` or `avx512`; another value is ignored).
#[inline]
pub fn level() -> Level {
    match LEVEL.load(Ordering::Relaxed) {
        0 => {
            let cap = std::env::var("SLURRY_SIMD")
                .ok()
                .and_then(|v| Level::ALL.into_iter().find(|l| l.name() == v))
                .unwrap_or(Level::Avx512);
            set_level(cap)
        }
        x => Level::from_u8(x),
    }
}

/// Runs the kernels with `cap`, or the widest level below it that the CPU has, for the
/// whole process; returns the level chosen. The results are the same either way; this is for
/// tests and for timing one level against another.
pub fn set_level(cap: Level) -> Level {
    let l = cap.min(detect());
    LEVEL.store(l as u8, Ordering::Relaxed);
    l
}

/// The widest level the CPU has.
fn detect() -> Level {
    #[cfg(target_arch = "x86_64")]
    {
        // The AVX-512 version is compiled with AVX2 too: a (virtual) CPU could report one
        // without the other.
        if std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx2")
        {
            return Level::Avx512;
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            return Level::Avx2;
        }
    }
    Level::Baseline
}

/// `multiversion! { fn name(a: A, b: B) -> R { body } }` defines `fn name(a: A, b: B) -> R`
/// whose body is compiled once per level (baseline, AVX2, AVX-512) and run at the [`level`]
/// in use (`-> R` optional): the body goes into an `#[inline(always)]` inner function that
/// each version calls, so that it is compiled into each.
macro_rules! multiversion {
    ($(#[$m:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)?
        $body:block) => {
        $(#[$m])*
        #[allow(clippy::too_many_arguments)]
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[inline(always)]
            #[allow(clippy::too_many_arguments)]
            fn body($($arg: $ty),*) $(-> $ret)? $body
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2")]
                #[allow(clippy::too_many_arguments)]
                fn avx2($($arg: $ty),*) $(-> $ret)? {
                    body($($arg),*)
                }
                #[target_feature(enable = "avx2,avx512f")]
                #[allow(clippy::too_many_arguments)]
                fn avx512($($arg: $ty),*) $(-> $ret)? {
                    body($($arg),*)
                }
                match $crate::simd::level() {
                    // SAFETY: `level()` is at most the widest level the CPU has (checked at
                    // run time).
                    $crate::simd::Level::Avx512 => return unsafe { avx512($($arg),*) },
                    // SAFETY: as above.
                    $crate::simd::Level::Avx2 => return unsafe { avx2($($arg),*) },
                    $crate::simd::Level::Baseline => {}
                }
            }
            body($($arg),*)
        }
    };
}
pub(crate) use multiversion;

#[cfg(test)]
mod tests {
    use super::each_level;
    use crate::testing::{couette, noise};
    use crate::{FluidSolver, ViscousScheme, YBoundary};

    /// Whole steps (every kernel built by [`multiversion!`]: advection, viscous assembly,
    /// divergence, correction, diagnostics, the Thomas sweeps) leave the same fields and
    /// diagnostics, bit for bit, with each instruction set the CPU has: both viscous
    /// schemes, with and without advection, a disturbed Couette flow (walls; odd sizes, more
    /// rows than a viscous block, rows longer than the 16 lanes of the diagnostics) and a
    /// fully periodic box.
    #[test]
    fn every_level_steps_the_same() {
        let cases = [ViscousScheme::AdamsBashforth2, ViscousScheme::CrankNicolson]
            .into_iter()
            .flat_map(|v| [YBoundary::Walls, YBoundary::Periodic].map(|y| (v, y)))
            .flat_map(|(v, y)| [true, false].map(|a| (v, y, a)));
        for (viscous, y_boundary, advection) in cases {
            let run = || {
                let mut s = couette([19, 19, 6], viscous);
                if y_boundary == YBoundary::Periodic || !advection {
                    let params = crate::FluidParams {
                        y_boundary,
                        advection,
                        wall_velocity: if y_boundary == YBoundary::Periodic {
                            [0.0; 2]
                        } else {
                            s.params.wall_velocity
                        },
                        ..s.params.clone()
                    };
                    s = FluidSolver::new(&params).unwrap();
                    s.set_linear_shear_profile();
                }
                let n = s.grid.len();
                let du = noise(n, 7);
                let vel = s.velocity_mut();
                for (x, d) in vel.u.iter_mut().zip(&du) {
                    *x += 0.01 * d;
                }
                s.project();
                let dt = 0.5 * s.stable_dt().max_dt.min(s.stable_dt().viscous_explicit);
                let d: Vec<_> = (0..3).map(|_| s.step(dt).unwrap()).collect();
                (d, s.u.clone(), s.v.clone(), s.w.clone(), s.p.clone())
            };
            each_level(
                run,
                &format!("{viscous:?} {y_boundary:?} advection {advection}"),
            );
        }
    }
}
