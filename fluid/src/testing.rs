//! Helpers shared by the crate's unit tests.

/// Deterministic pseudo-random numbers in [-1, 1) (64-bit LCG, Knuth MMIX constants).
pub(crate) fn noise(n: usize, seed: u64) -> Vec<f64> {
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

/// A plane-Couette solver on a 1 µm box of `cells` (water-like fluid, walls at ∓0.05 m/s),
/// started from the linear profile.
pub(crate) fn couette(cells: [usize; 3], viscous: crate::ViscousScheme) -> crate::FluidSolver {
    let p = crate::FluidParams {
        size: [1e-6; 3],
        cells,
        y_boundary: crate::YBoundary::Walls,
        wall_velocity: [-0.05, 0.05],
        density: 1000.0,
        viscosity: 1e-3,
        body_force: [0.0; 3],
        viscous,
        advection: true,
    };
    let mut s = crate::FluidSolver::new(&p).unwrap();
    s.set_linear_shear_profile();
    s
}
