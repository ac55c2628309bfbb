//! The time loop does not allocate: a counting global allocator sees no allocation during
//! steps after the first two (which may size rayon's per-thread state).

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator, only counting calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn steps_do_not_allocate() {
    use fluid::{FluidParams, FluidSolver, ViscousScheme, YBoundary};
    // Run inside a one-thread rayon pool: every code path of the solver runs (the parallel
    // loops execute on the worker), while rayon's own machinery stays out of the count (its
    // injector queue and, with several workers, work stealing allocate occasionally: 2
    // allocations in 20 steps measured with 2 workers, none of them in this crate).
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    for (y, visc) in [
        (YBoundary::Walls, ViscousScheme::CrankNicolson),
        (YBoundary::Walls, ViscousScheme::AdamsBashforth2),
        (YBoundary::Periodic, ViscousScheme::CrankNicolson),
    ] {
        let p = FluidParams {
            cells: [12, 10, 8],
            y_boundary: y,
            viscous: visc,
            ..FluidParams::default()
        };
        let mut s = FluidSolver::new(&p).unwrap();
        s.set_linear_shear_profile();
        let dt = 0.9
            * s.stable_dt()
                .max_dt
                .min(10.0 * s.stable_dt().viscous_explicit);
        let count = pool.install(|| {
            for _ in 0..2 {
                s.step(dt).unwrap();
            }
            let before = ALLOCS.load(Ordering::SeqCst);
            for q in 0..20 {
                // A changing dt exercises the Helmholtz refactorisation too.
                s.step(dt * (1.0 - 0.01 * (q % 2) as f64)).unwrap();
            }
            ALLOCS.load(Ordering::SeqCst) - before
        });
        println!("{y:?} {visc:?}: {count} allocations in 20 steps");
        assert_eq!(count, 0, "{y:?} {visc:?}");
    }
}
