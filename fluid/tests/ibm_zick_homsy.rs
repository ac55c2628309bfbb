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
//! speed it up; with Crank-Nicolson at large dt the stiff modes inside the sphere can be
//! slower, see `drag_with`), is below 1e-5 and the particle force is within 5e-5 of `G L^3`. The drag of this scheme does not depend on dt (measured:
//! 4.25248 at nu dt/h^2 = 0.02, 0.04 and 0.08 alike, d/h = 6.2, phi = 0.125).

use fluid::{FluidParams, FluidSolver, IbmParams, Kajishima2001Ibm, ViscousScheme, YBoundary};
use std::f64::consts::PI;
use std::time::Instant;

/// (K, d/h, steps, seconds, F / (G L^3)) with AB2 at nu dt / h^2 = 0.08 and the default IBM.
fn drag(phi: f64, n: usize, k_ref: f64) -> (f64, f64, usize, f64, f64) {
    drag_with(
        phi,
        n,
        k_ref,
        ViscousScheme::AdamsBashforth2,
        0.08,
        IbmParams::default(),
    )
}

/// (K, d/h, steps, seconds, F / (G L^3)) with the viscous `scheme` at the diffusion number
/// `nu dt / h^2 = diffusion` and the IBM parameters `ibm_params`.
fn drag_with(
    phi: f64,
    n: usize,
    k_ref: f64,
    scheme: ViscousScheme,
    diffusion: f64,
    ibm_params: IbmParams,
) -> (f64, f64, usize, f64, f64) {
    let g = 1e-3;
    let p = FluidParams {
        size: [1.0; 3],
        cells: [n; 3],
        y_boundary: YBoundary::Periodic,
        wall_velocity: [0.0; 2],
        density: 1.0,
        viscosity: 1.0,
        body_force: [g, 0.0, 0.0],
        viscous: scheme,
        advection: true,
    };
    let a = (3.0 * phi / (4.0 * PI)).cbrt();
    let h = 1.0 / n as f64;
    let mut s = FluidSolver::new(&p).unwrap();
    let mut ibm = Kajishima2001Ibm::new(&p, 1, a, ibm_params).unwrap();
    // Centre on a cell centre at every resolution (same alignment for the order estimate).
    let c = ((n / 2) as f64 + 0.5) * h;
    ibm.spheres_mut()[0].position = [c; 3];
    ibm.spheres_mut()[0].radius = a;
    let u0 = g / (6.0 * PI * a * k_ref);
    s.set_velocity(|_| u0, |_| 0.0, |_| 0.0);
    let dt = diffusion * h * h;
    let tau = 1.0 / (4.0 * PI * PI);
    let t0 = Instant::now();
    let mean = |s: &FluidSolver| s.u().iter().sum::<f64>() / s.u().len() as f64;
    let mut u_old = mean(&s);
    // Decay time of the slowest mode, in steps: the box's viscous mode (tau / dt), or with
    // Crank-Nicolson the stiffest mode inside the sphere, where the forced implicit step
    // multiplies the error by `c lambda / (1 + c lambda)`, `c lambda <= (nu dt / 2) 12 / h^2`
    // (`1 + 6 nu dt / h^2` steps; with AB2 at 0.08 tau / dt is the larger).
    let n_slow = (tau / dt).max(1.0 + 6.0 * diffusion);
    let mut steps = 0;
    for it in 1..=40_000 {
        ibm.step(&mut s, dt).unwrap();
        let u = mean(&s);
        steps = it;
        // The box's momentum balance too (|1 - F / (G L^3)| = (U/g) |dU/dt| once the inner
        // flow has settled): with Crank-Nicolson at nu dt/h^2 >> 1 the start oscillates, and
        // a turning point of U alone passes the first test (measured: F / (G L^3) = 1.0028
        // there at nu dt/h^2 = 8, d/h 9.9). With AB2 the second test never binds (measured).
        let f = ibm.loads()[0].force[0] / g;
        if it > 2 && n_slow * ((u - u_old) / u).abs() < 1e-5 && (f - 1.0).abs() < 5e-5 {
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

/// The error table at three volume fractions and d/h ~ 6, 10, 16 (phi = 0.064 at d/h 16 is
/// `dilute_array_drag_at_d_over_h_16`, run in parallel). Tolerances, for a first-order diffuse-interface IBM (error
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

/// The third resolution of the dilute array (phi = 0.064, d/h = 15.9 on 32^3), apart so it
/// runs beside the table above (the most expensive case, ~1-2 min here); same tolerances.
#[test]
fn dilute_array_drag_at_d_over_h_16() {
    let (phi, kzh) = (0.064, 2.810);
    let (k, d, steps, secs, f) = drag(phi, 32, kzh);
    let e = k / kzh - 1.0;
    println!(
        "| {phi} | {d:.2} | 32^3 | {k:.4} | {kzh} | {:+.2} % | {steps} | {secs:.2} |",
        100.0 * e
    );
    assert!((f - 1.0).abs() < 1e-4, "F / (G L^3) = {f}");
    assert!(e.abs() < 0.025, "phi {phi}, d/h {d:.2}: error {e:+.4}");
}

/// Crank-Nicolson (the coupled runs' scheme) at nu dt / h^2 = 0.5, 2 and 8, phi = 0.125,
/// d/h 6.2 and 9.9: the forcing enters the right-hand side of the implicit viscous solve, so
/// the steady state is that of the explicit scheme (at a steady state both reduce to
/// `(1 - alpha') R + alpha' (u_p - u) / dt = 0` point by point, `R` the explicit tendency),
/// and with the default `alpha'` rescaling it does not depend on dt.
///
/// Checks: (i) K against Zick & Homsy with the tolerances of the AB2 table (5 % at d/h ~ 6,
/// 2.5 % at d/h ~ 10; the spatial error of the diffuse interface); (ii) the spread over dt,
/// `|K_CN / K_AB2 - 1|` with `K_AB2` the AB2 value at nu dt/h^2 = 0.08 on the same grid,
/// below 0.1 % (the steady states are equal; what is left is the stopping rule's remaining
/// error, bounded by ~1e-5 tau / tau_slow plus the slow creep of the stiffest modes inside
/// the sphere, measured up to ~0.02 %). Forcing after the implicit solve, the previous
/// scheme, gave K = 3.53 / 2.50 / 1.24 at d/h 6.2 (-18 to -71 %), so both checks can fail.
#[test]
fn crank_nicolson_drag_is_time_step_independent() {
    let (phi, kzh) = (0.125, 4.292);
    println!("| scheme | nu dt/h^2 | d/h | K | K_ZH | error | K / K_AB2 - 1 | steps | time (s) |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for n in [10, 16] {
        let (k_ab2, d, steps, secs, _) = drag(phi, n, kzh);
        println!(
            "| AB2 | 0.08 | {d:.2} | {k_ab2:.4} | {kzh} | {:+.2} % | 0 | {steps} | {secs:.2} |",
            100.0 * (k_ab2 / kzh - 1.0)
        );
        for dn in [0.5, 2.0, 8.0] {
            let (k, d, steps, secs, f) = drag_with(
                phi,
                n,
                kzh,
                ViscousScheme::CrankNicolson,
                dn,
                IbmParams::default(),
            );
            let e = k / kzh - 1.0;
            let spread = k / k_ab2 - 1.0;
            println!(
                "| CN | {dn} | {d:.2} | {k:.4} | {kzh} | {:+.2} % | {:+.3} % | {steps} | {secs:.2} |",
                100.0 * e,
                100.0 * spread
            );
            assert!((f - 1.0).abs() < 1e-4, "F / (G L^3) = {f}");
            let tol = if d < 8.0 { 0.05 } else { 0.025 };
            assert!(
                e.abs() < tol,
                "CN nu dt/h^2 {dn}, d/h {d:.2}: error {e:+.4}"
            );
            assert!(
                spread.abs() < 1e-3,
                "CN nu dt/h^2 {dn}, d/h {d:.2}: K / K_AB2 - 1 = {spread:+.5}"
            );
        }
    }
}
