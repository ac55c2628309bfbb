//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use fluid::{FluidParams, ViscousScheme, YBoundary};

/// A global allocator that forwards to the system one and counts the calls
/// (allocations and reallocations) made by threads inside [`counted`], for
/// the no-allocation tests: install it with
/// `#[global_allocator] static GLOBAL: common::Counting = common::Counting;`.
/// Counting only the measured thread keeps the test harness's own threads
/// (which allocate now and then) out of the count: with a process-wide count
/// the test failed in about one run in six on a loaded machine.
pub struct Counting;

static ALLOCS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    static TRACKED: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

fn count_if_tracked() {
    if TRACKED.try_with(|t| t.get()).unwrap_or(false) {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
    }
}

/// Runs `f` on this thread and returns its result with the number of
/// allocations this thread made meanwhile (run solvers in a one-thread
/// rayon pool, so all their work is on this thread).
pub fn counted<R>(f: impl FnOnce() -> R) -> (R, usize) {
    let before = ALLOCS.load(Ordering::SeqCst);
    TRACKED.with(|t| t.set(true));
    let r = f();
    TRACKED.with(|t| t.set(false));
    (r, ALLOCS.load(Ordering::SeqCst) - before)
}

// SAFETY: forwards to the system allocator, only counting calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_if_tracked();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_if_tracked();
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// Max |a - b|.
pub fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}

/// Max |a|.
pub fn max_abs(a: &[f64]) -> f64 {
    a.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// Root-mean-square of a.
pub fn rms(a: &[f64]) -> f64 {
    (a.iter().map(|x| x * x).sum::<f64>() / a.len() as f64).sqrt()
}

/// The paper's Couette cell (ethylene glycol, 5 um, shear rate 1e5 1/s) on `cells`.
pub fn couette(cells: [usize; 3], viscous: ViscousScheme) -> FluidParams {
    FluidParams {
        cells,
        viscous,
        ..FluidParams::default()
    }
}

/// Fully periodic unit box (L = 1 m) of unit density and viscosity `nu` (m^2/s).
pub fn periodic_box(cells: [usize; 3], nu: f64, viscous: ViscousScheme) -> FluidParams {
    FluidParams {
        size: [1.0, 1.0, 1.0],
        cells,
        y_boundary: YBoundary::Periodic,
        wall_velocity: [0.0; 2],
        density: 1.0,
        viscosity: nu,
        body_force: [0.0; 3],
        viscous,
        advection: true,
    }
}

/// Deterministic pseudo-random numbers in [-1, 1) (64-bit LCG, Knuth MMIX constants).
pub fn noise(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        })
        .collect()
}
