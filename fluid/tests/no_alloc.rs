//! The time loop does not allocate: a counting global allocator sees no allocation during
//! steps after the first two (which may size rayon's per-thread state).

mod common;

#[global_allocator]
static GLOBAL: common::Counting = common::Counting;

/// The counter itself sees an allocation on the measured thread.
#[test]
fn the_counter_counts() {
    let (v, n) = common::counted(|| vec![1u8; 100]);
    assert_eq!(v.len(), 100);
    assert!(n >= 1, "{n}");
}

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
            advection: true,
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
            common::counted(|| {
                for q in 0..20 {
                    // A changing dt exercises the Helmholtz refactorisation too.
                    s.step(dt * (1.0 - 0.01 * (q % 2) as f64)).unwrap();
                }
            })
            .1
        });
        println!("{y:?} {visc:?}: {count} allocations in 20 steps");
        assert_eq!(count, 0, "{y:?} {visc:?}");
    }
}
