//! Stokes mode (`FluidParams::advection = false`, chosen by the scene analysis at vanishing
//! Reynolds number): the solver then integrates the unsteady Stokes equations, whose
//! discrete solution is known exactly for a sum of shear waves.
//!
//! u = sin(k z), w = sin(2 k x) in a periodic box is divergence-free, and each wave is an
//! eigenvector of the discrete Laplacian with eigenvalue -lambda, lambda = (2 - 2 cos kh)/h^2.
//! Crank-Nicolson in increment form then multiplies each by g = (1 - a lambda)/(1 + a lambda),
//! a = nu dt / 2, per step. With advection the waves interact: (u.grad)u is not a gradient
//! (it would be with equal wavenumbers, as for Taylor-Green), so the comparison also shows
//! that the switch acts.

mod common;

use std::f64::consts::PI;

use fluid::{FluidSolver, ViscousScheme};

/// Largest |u - g_1^n sin(k z)| and |w - g_2^n sin(2 k x)| after `steps` steps.
fn deviation(advection: bool, steps: usize) -> f64 {
    let n = 16;
    let nu = 0.05;
    let mut p = common::periodic_box([n, 4, n], nu, ViscousScheme::CrankNicolson);
    p.advection = advection;
    let mut s = FluidSolver::new(&p).unwrap();
    let k = 2.0 * PI;
    s.set_velocity(|x| (k * x[2]).sin(), |_| 0.0, |x| (2.0 * k * x[0]).sin());
    let h = 1.0 / n as f64;
    let dt = 0.2 * h; // CFL 0.4
    for _ in 0..steps {
        s.step(dt).unwrap();
    }
    let a = 0.5 * nu * dt;
    let g = |k: f64| {
        let lambda = (2.0 - 2.0 * (k * h).cos()) / (h * h);
        ((1.0 - a * lambda) / (1.0 + a * lambda)).powi(steps as i32)
    };
    let (g1, g2) = (g(k), g(2.0 * k));
    let grid = s.grid().clone();
    let [nx, ny, nz] = grid.cells;
    let mut worst: f64 = 0.0;
    for kk in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let id = grid.index(i, j, kk);
                let xu = grid.position(fluid::Component::U, i, j, kk);
                let xw = grid.position(fluid::Component::W, i, j, kk);
                worst = worst
                    .max((s.u()[id] - g1 * (k * xu[2]).sin()).abs())
                    .max((s.w()[id] - g2 * (2.0 * k * xw[0]).sin()).abs())
                    .max(s.v()[id].abs());
            }
        }
    }
    worst
}

#[test]
fn stokes_mode_decays_each_wave_at_the_discrete_rate() {
    // 40 steps: g_1^40 = 0.37 and g_2^40 = 0.02, still well above round-off.
    let stokes = deviation(false, 40);
    assert!(stokes < 1e-12, "Stokes mode deviates by {stokes:e}");
    let navier_stokes = deviation(true, 40);
    eprintln!(
        "deviation from the discrete Stokes solution: {stokes:e} without advection, {navier_stokes:e} with it"
    );
    assert!(
        navier_stokes > 1e-4,
        "with advection the waves should interact, deviation only {navier_stokes:e}"
    );
}
