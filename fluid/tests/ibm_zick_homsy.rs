//! Stokes drag on a simple cubic array of spheres (fully periodic box, mean pressure
//! gradient) against Zick & Homsy (1982), `../shared/reference/zick_homsy_1982_sc_drag.csv`.
//!
//! Convention (the CSV's notes): `K = F / (6 pi mu a U)`, `U` the superficial velocity, and
//! the mean pressure gradient acts on the WHOLE cell, `F = G L^3`. Here `G = rho g` is the
//! solver's body force, which acts at every grid point including those inside the sphere;
//! the IBM cancels it there, so in the steady state the particle force is exactly `G L^3`
//! (checked) and `U` is the mean of `u` over all x-faces (= the volume flux through any
//! x-plane over `L^2`, the projection making every plane's flux equal).
//!
//! Set-up: the steady Stokes limit, `g = 1e-3 m/s^2` in a unit box (`Re = U L / nu ~ 1e-4`),
//! explicit viscous term (AB2, the paper's scheme) at the diffusion number `nu dt / h^2 =
//! 0.08`, started from the Zick–Homsy superficial velocity (only the converged value
//! matters). Converged when the remaining error of `U`, estimated as `tau |dU/dt| / U` with
//! `tau = L^2 / (4 pi^2 nu)` the slowest viscous decay time of the box (the spheres only
//! speed it up), is below 1e-5. The drag of this scheme does not depend on dt (measured:
//! 4.25248 at nu dt/h^2 = 0.02, 0.04 and 0.08 alike, d/h = 6.2, phi = 0.125).

use fluid::{FluidParams, FluidSolver, IbmParams, Kajishima2001Ibm, ViscousScheme, YBoundary};
use std::f64::consts::PI;
use std::time::Instant;

/// (K, d/h, steps, seconds, F / (G L^3)).
fn drag(phi: f64, n: usize, k_ref: f64) -> (f64, f64, usize, f64, f64) {
    let g = 1e-3;
    let p = FluidParams {
        size: [1.0; 3],
        cells: [n; 3],
        y_boundary: YBoundary::Periodic,
        wall_velocity: [0.0; 2],
        density: 1.0,
        viscosity: 1.0,
        body_force: [g, 0.0, 0.0],
        viscous: ViscousScheme::AdamsBashforth2,
    };
    let a = (3.0 * phi / (4.0 * PI)).cbrt();
    let h = 1.0 / n as f64;
    let mut s = FluidSolver::new(&p).unwrap();
    let mut ibm = Kajishima2001Ibm::new(&p, 1, a, IbmParams::default()).unwrap();
    // Centre on a cell centre at every resolution (same alignment for the order estimate).
    let c = ((n / 2) as f64 + 0.5) * h;
    ibm.spheres_mut()[0].position = [c; 3];
    ibm.spheres_mut()[0].radius = a;
    let u0 = g / (6.0 * PI * a * k_ref);
    s.set_velocity(|_| u0, |_| 0.0, |_| 0.0);
    let dt = 0.08 * h * h;
    let tau = 1.0 / (4.0 * PI * PI);
    let t0 = Instant::now();
    let mean = |s: &FluidSolver| s.u().iter().sum::<f64>() / s.u().len() as f64;
    let mut u_old = mean(&s);
    let mut steps = 0;
    for it in 1..=40_000 {
        ibm.step(&mut s, dt).unwrap();
        let u = mean(&s);
        steps = it;
        if it > 2 && tau * ((u - u_old) / dt).abs() / u < 1e-5 {
            break;
        }
        u_old = u;
    }
    assert!(steps < 40_000, "not converged");
    let u = mean(&s);
    let k = g / (6.0 * PI * a * u);
    let f = ibm.loads()[0].force[0] / g;
    (k, 2.0 * a / h, steps, t0.elapsed().as_secs_f64(), f)
}

/// The error table at three volume fractions and d/h ~ 6, 10, 16 (the densest array only
/// at 16, the cheapest box). Tolerances, for a first-order diffuse-interface IBM (error
/// ~ C h / d with C of order 0.3, e.g. Breugem 2012's uncorrected forcing): |error| below 5 %
/// at d/h ~ 6, below 2.5 % at d/h ~ 10 and 16. The force must equal G L^3 to 1e-4: the
/// box's momentum balance gives `1 - F/(G L^3) = (U/g) dU/dt`, which the stopping rule bounds
/// by `(U/g) 1e-5 / tau ~ 3e-5` (measured 3.0e-5).
#[test]
fn simple_cubic_array_drag_against_zick_homsy() {
    // (phi, K_ZH, cells per side): d/h = 2 n (3 phi / 4 pi)^(1/3).
    let cases: [(f64, f64, &[usize]); 3] = [
        (0.064, 2.810, &[12, 20]),
        (0.125, 4.292, &[10, 16, 26]),
        (0.216, 7.442, &[8, 14, 22]),
    ];
    println!("| phi | d/h | cells | K | K_ZH | error | steps | time (s) |");
    println!("|---|---|---|---|---|---|---|---|");
    let mut errors = Vec::new();
    for (phi, kzh, ns) in cases {
        let mut row = Vec::new();
        for &n in ns {
            let (k, d, steps, secs, f) = drag(phi, n, kzh);
            let e = k / kzh - 1.0;
            println!(
                "| {phi} | {d:.2} | {n}^3 | {k:.4} | {kzh} | {:+.2} % | {steps} | {secs:.2} |",
                100.0 * e
            );
            assert!((f - 1.0).abs() < 1e-4, "F / (G L^3) = {f}");
            let tol = if d < 8.0 { 0.05 } else { 0.025 };
            assert!(e.abs() < tol, "phi {phi}, d/h {d:.2}: error {e:+.4}");
            row.push((d, e));
        }
        errors.push((phi, row));
    }
    for (phi, row) in &errors {
        for w in row.windows(2) {
            let order = (w[0].1.abs() / w[1].1.abs()).ln() / (w[1].0 / w[0].0).ln();
            println!(
                "phi {phi}: observed order of |error| between d/h {:.1} and {:.1}: {order:.2}",
                w[0].0, w[1].0
            );
        }
    }
}
