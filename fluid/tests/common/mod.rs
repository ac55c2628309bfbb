//! Helpers shared by the integration tests.
#![allow(dead_code)]

use fluid::{FluidParams, ViscousScheme, YBoundary};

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
