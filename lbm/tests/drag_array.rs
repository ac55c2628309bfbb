//! Stokes drag on a simple cubic array of spheres (fully periodic box, body force) against
//! Zick & Homsy (1982), `../shared/reference/zick_homsy_1982_sc_drag.csv`: the lattice
//! Boltzmann solver's own particle coupling (partially saturated cells), for the
//! comparison with the DNS's immersed boundary in `docs/validation.md`.
//!
//! `K = F / (6 pi mu a U)`, `U` the superficial velocity: the mean over all nodes, which is
//! the volume flux through any x-plane over its area (mass is conserved at every node, the
//! covered ones included). Steady Stokes limit: g small (Re ~ 1e-4), tau+ = 1; converged when
//! U changes by less than 1e-7 of itself per 100 lattice steps.
//!
//! The body force acts on the fluid only, so the measured force lacks the mean gradient's
//! share on the sphere's volume, `rho g (4/3) pi a^3`, which is added (the CSV's note).

use lbm::{LbmParams, LbmSolver, Particle};
use std::f64::consts::PI;

/// (K, d/h, lattice steps).
fn drag(phi: f64, n: usize) -> (f64, f64, usize) {
    let (l, mu, rho, g) = (1.0, 1.0, 1.0, 1e-4);
    let dx = l / n as f64;
    let p = LbmParams {
        size: [l; 3],
        cells: [n; 3],
        walls: false,
        wall_velocity: [0.0; 2],
        density: rho,
        viscosity: mu,
        body_force: [g, 0.0, 0.0],
        dt: (1.0 / 6.0) * dx * dx * rho / mu,
    };
    let a = (3.0 * phi / (4.0 * PI)).cbrt() * l;
    let mut s = LbmSolver::new(&p).unwrap();
    // On a node (a cell centre), as in the DNS test.
    let c = ((n / 2) as f64 + 0.5) * dx;
    s.set_particles(&[Particle {
        position: [c; 3],
        radius: a,
        ..Particle::default()
    }]);
    let mean = |s: &LbmSolver| s.velocity(0).iter().sum::<f64>() / (n * n * n) as f64;
    let mut u_old = 0.0;
    let mut steps = 0;
    while steps < 200_000 {
        s.reset_sums();
        for _ in 0..100 {
            s.step();
        }
        steps += 100;
        let u = mean(&s);
        if ((u - u_old) / u).abs() < 1e-7 {
            break;
        }
        u_old = u;
    }
    let f = s.loads()[0].force[0];
    // The drag of the pressure-driven problem: the measured force plus the mean gradient's
    // part on the sphere's volume (the CSV's note; waLBerla does the same).
    let f_zh = f + rho * g * 4.0 / 3.0 * PI * a.powi(3);
    (f_zh / (6.0 * PI * mu * a * mean(&s)), 2.0 * a / dx, steps)
}

/// The error table at two volume fractions and two resolutions each. Partially saturated
/// cells converge fast but start far: measured -19.5 % at d/h 6.0 and -5.3 % at 11.9 (phi =
/// 0.064; observed order 1.9), -25.6 % at 6.2 and -11.4 % at 9.9 (phi = 0.125; order 1.7).
/// Bounds: order above 1.2; at the finer resolution below 8 % (d/h 11.9) and 15 % (9.9).
/// Always low: the particle is hydrodynamically smaller than its geometric radius, and the
/// fluid leaks through its partly covered cells (at d/h 6 the centre node moves at 0.2 U).
#[test]
fn simple_cubic_array_drag_against_zick_homsy() {
    println!("| phi | d/h | cells | K | K_ZH | error | lattice steps |");
    println!("|---|---|---|---|---|---|---|");
    for (phi, kzh, [n0, n1], bound) in [
        (0.064, 2.810, [12, 24], 0.08),
        (0.125, 4.292, [10, 16], 0.15),
    ] {
        let mut errors = Vec::new();
        for n in [n0, n1] {
            let (k, d, steps) = drag(phi, n);
            let e = k / kzh - 1.0;
            println!(
                "| {phi} | {d:.2} | {n}^3 | {k:.4} | {kzh} | {:+.2} % | {steps} |",
                100.0 * e
            );
            assert!(
                e < 0.0,
                "phi {phi}, d/h {d:.2}: error {e:+.4}: PSM drag above Zick-Homsy"
            );
            errors.push((d, e.abs()));
        }
        let order = (errors[0].1 / errors[1].1).ln() / (errors[1].0 / errors[0].0).ln();
        println!("phi {phi}: observed order {order:.2}");
        assert!(order > 1.2, "phi {phi}: order {order:.2}");
        assert!(
            errors[1].1 < bound,
            "phi {phi}: error {:.4} at d/h {:.2}",
            errors[1].1,
            errors[1].0
        );
    }
}
