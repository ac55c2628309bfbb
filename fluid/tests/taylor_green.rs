//! Taylor-Green vortex in a fully periodic box: decay rate and observed convergence orders.
//!
//! 2D Taylor-Green vortex (Taylor & Green 1937; e.g. Kim & Moin 1985, J. Comput. Phys. 59,
//! sec. 4): `u = U sin(kx) cos(ky) F(t)`, `v = -U cos(kx) sin(ky) F(t)`,
//! `F = exp(-2 nu k^2 t)` is an exact Navier-Stokes solution (the advection is balanced by
//! the pressure `p = rho U^2 F^2 (cos 2kx + cos 2ky) / 4`); the kinetic energy decays as
//! `F^2 = exp(-4 nu k^2 t)`.

mod common;

use common::{max_abs, periodic_box, rms};
use fluid::{Component, FluidSolver, ViscousScheme};
use std::f64::consts::PI;

const NU: f64 = 0.01; // m^2/s, Re = U L / nu = 100
const K: f64 = 2.0 * PI; // 1/m, one vortex pair in the unit box
const T_END: f64 = 0.25; // s, F(T) = exp(-2 nu k^2 T) ~ 0.82

fn taylor_green(n: usize, dt: f64, scheme: ViscousScheme) -> FluidSolver {
    // nz = 1: the flow is 2D and z-independent; the z direction is a single periodic cell.
    let mut s = FluidSolver::new(&periodic_box([n, n, 1], NU, scheme)).unwrap();
    s.set_velocity(
        |x| (K * x[0]).sin() * (K * x[1]).cos(),
        |x| -(K * x[0]).cos() * (K * x[1]).sin(),
        |_| 0.0,
    );
    let steps = (T_END / dt).round() as usize;
    assert!((steps as f64 * dt - T_END).abs() < 1e-12);
    for _ in 0..steps {
        s.step(dt).unwrap();
    }
    s
}

/// RMS error of (u, v) against the exact solution at t = T_END, relative to U = 1 m/s.
fn error_vs_exact(s: &FluidSolver) -> f64 {
    let g = s.grid();
    let f = (-2.0 * NU * K * K * s.time()).exp();
    let [nx, ny, nz] = g.cells;
    let mut e = Vec::with_capacity(2 * g.len());
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let id = g.index(i, j, k);
                let xu = g.position(Component::U, i, j, k);
                let xv = g.position(Component::V, i, j, k);
                e.push(s.u()[id] - f * (K * xu[0]).sin() * (K * xu[1]).cos());
                e.push(s.v()[id] + f * (K * xv[0]).cos() * (K * xv[1]).sin());
            }
        }
    }
    rms(&e)
}

#[test]
fn energy_decay_rate_matches_analytic() {
    let n = 32;
    let dt = T_END / 200.0;
    let mut s =
        FluidSolver::new(&periodic_box([n, n, 1], NU, ViscousScheme::CrankNicolson)).unwrap();
    s.set_velocity(
        |x| (K * x[0]).sin() * (K * x[1]).cos(),
        |x| -(K * x[0]).cos() * (K * x[1]).sin(),
        |_| 0.0,
    );
    let e0 = s.kinetic_energy();
    for _ in 0..200 {
        s.step(dt).unwrap();
    }
    let rate = (e0 / s.kinetic_energy()).ln() / s.time();
    let exact = 4.0 * NU * K * K;
    // The second-order Laplacian sees k^2 as (2 - 2 cos(k dx)) / dx^2, i.e. the decay rate is
    // low by (k dx)^2 / 12 = 3.2e-3 at n = 32; the measured rate must show exactly that
    // deficit to within 1e-6 (measured 8e-8: what is left is the O(dt^2) time error and the
    // nonlinear truncation error of the advection at this resolution).
    let dx = 1.0 / n as f64;
    let modified = exact * (2.0 - 2.0 * (K * dx).cos()) / (K * dx).powi(2);
    let rel = rate / exact - 1.0;
    let rel_mod = rate / modified - 1.0;
    println!(
        "TG decay rate {rate:.6} 1/s vs exact {exact:.6} (rel {rel:.2e}), vs modified-wavenumber \
         {modified:.6} (rel {rel_mod:.2e}), max div {:.1e}",
        s.max_divergence()
    );
    assert!(rel_mod.abs() < 1e-6, "{rel_mod}");
    assert!(rel.abs() < 4e-3, "{rel}");
    // Divergence after projection at round-off: |div| ~ eps |u| / dx = 7e-15 1/s; bound 1e-11.
    assert!(s.max_divergence() < 1e-11);
}

#[test]
fn second_order_in_space() {
    // dt fixed and small (the time error, ~1e-7, is below 5% of the finest spatial error).
    let dt = T_END / 1000.0;
    let e: Vec<f64> = [16, 32, 64]
        .iter()
        .map(|&n| error_vs_exact(&taylor_green(n, dt, ViscousScheme::CrankNicolson)))
        .collect();
    let p1 = (e[0] / e[1]).log2();
    let p2 = (e[1] / e[2]).log2();
    println!(
        "TG space: rms err {:.3e} {:.3e} {:.3e}, orders {p1:.3} {p2:.3}",
        e[0], e[1], e[2]
    );
    // Second order: each halving of dx must cut the error by 4 (order 2 +- 0.1).
    assert!(
        (p1 - 2.0).abs() < 0.1 && (p2 - 2.0).abs() < 0.1,
        "{p1} {p2}"
    );
}

#[test]
fn second_order_in_time() {
    // Fixed grid, three time steps; the observed order comes from successive differences,
    // p = log2(|u_dt - u_dt/2| / |u_dt/2 - u_dt/4|), so the (fixed) spatial error cancels.
    for scheme in [ViscousScheme::CrankNicolson, ViscousScheme::AdamsBashforth2] {
        let n = 24;
        let base = match scheme {
            ViscousScheme::CrankNicolson => T_END / 25.0,
            // AB2 viscous limit at n = 24, nu = 0.01: dx^2/(8 nu) = 1.1e-2 s; stay below it.
            ViscousScheme::AdamsBashforth2 => T_END / 50.0,
        };
        let runs: Vec<FluidSolver> = [1.0, 0.5, 0.25]
            .iter()
            .map(|f| taylor_green(n, base * f, scheme))
            .collect();
        let diff = |a: &FluidSolver, b: &FluidSolver| {
            let d: Vec<f64> = a
                .u()
                .iter()
                .zip(b.u())
                .chain(a.v().iter().zip(b.v()))
                .map(|(x, y)| x - y)
                .collect();
            rms(&d)
        };
        let d1 = diff(&runs[0], &runs[1]);
        let d2 = diff(&runs[1], &runs[2]);
        let p = (d1 / d2).log2();
        println!("TG time {scheme:?}: diffs {d1:.3e} {d2:.3e}, order {p:.3}");
        // Second order in time (AB2 + CN/AB2 + SMAC with incremental pressure): 2 +- 0.15.
        assert!((p - 2.0).abs() < 0.15, "{scheme:?}: {p}");
        // w stays 0 up to the round-off the packed u + i w Helmholtz transform leaks into it.
        assert!(max_abs(runs[2].w()) < 1e-14);
    }
}
