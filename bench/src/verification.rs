//! The verification cases of the bench: each solver stage against its exact or published
//! reference, timed.

use std::f64::consts::PI;
use std::time::Instant;

use fluid::{FluidParams, FluidSolver, IbmParams, Kajishima2001Ibm, ViscousScheme, YBoundary};

use crate::*;

pub(crate) fn couette_startup(ny: usize, diffusion: f64) -> Row {
    let (l, mu, rho, u) = (1e-6, 21e-3, 1113.0, 0.1);
    let nu = mu / rho;
    let dy = l / ny as f64;
    let p = FluidParams {
        size: [4.0 * dy, l, 4.0 * dy],
        cells: [4, ny, 4],
        y_boundary: YBoundary::Walls,
        wall_velocity: [-0.5 * u, 0.5 * u],
        density: rho,
        viscosity: mu,
        body_force: [0.0; 3],
        viscous: ViscousScheme::CrankNicolson,
        advection: true,
    };
    let t0 = Instant::now();
    let mut s = FluidSolver::new(&p).expect("valid parameters");
    let t_end = 0.02 * l * l / nu;
    let steps = (t_end / (diffusion * dy * dy / nu)).round().max(1.0) as usize;
    let dt = t_end / steps as f64;
    for _ in 0..steps {
        s.step(dt).expect("stable");
    }
    let wall = t0.elapsed().as_secs_f64();
    // u = U (y/L - 1/2) + sum over even n of (2U / n pi) sin(n pi y / L) exp(-nu (n pi / L)^2 t)
    let exact = |y: f64| {
        let mut w = 0.0;
        for n in (2..400).step_by(2) {
            let k = n as f64 * PI / l;
            w += 2.0 * u / (n as f64 * PI) * (k * y).sin() * (-nu * k * k * t_end).exp();
        }
        u * (y / l - 0.5) + w
    };
    let mut err: f64 = 0.0;
    for j in 0..ny {
        let y = (j as f64 + 0.5) * dy;
        err = err.max((s.u()[s.grid().index(0, j, 0)] - exact(y)).abs() / u);
    }
    Row {
        case: "couette_startup",
        setting: format!("ny = {ny}, nu dt/dy^2 = {diffusion} ({steps} steps)"),
        wall_s: wall,
        error: err,
        reference: "series solution of the start-up".into(),
    }
}

pub(crate) fn taylor_green(n: usize, diffusion: f64) -> Row {
    let (l, mu, rho, u0) = (1e-6, 21e-3, 1113.0, 0.01);
    let nu = mu / rho;
    let h = l / n as f64;
    let p = FluidParams {
        size: [l, l, 4.0 * h],
        cells: [n, n, 4],
        y_boundary: YBoundary::Periodic,
        wall_velocity: [0.0; 2],
        density: rho,
        viscosity: mu,
        body_force: [0.0; 3],
        viscous: ViscousScheme::CrankNicolson,
        advection: true,
    };
    let k = 2.0 * PI / l;
    let t0 = Instant::now();
    let mut s = FluidSolver::new(&p).expect("valid parameters");
    s.set_velocity(
        |x| u0 * (k * x[0]).sin() * (k * x[1]).cos(),
        |x| -u0 * (k * x[0]).cos() * (k * x[1]).sin(),
        |_| 0.0,
    );
    let energy = |s: &FluidSolver| s.u().iter().chain(s.v()).map(|v| v * v).sum::<f64>();
    let e0 = energy(&s);
    let t_end = 1.0 / (2.0 * nu * k * k);
    let steps = (t_end / (diffusion * h * h / nu)).round().max(1.0) as usize;
    let dt = t_end / steps as f64;
    for _ in 0..steps {
        s.step(dt).expect("stable");
    }
    let wall = t0.elapsed().as_secs_f64();
    let want = (-4.0 * nu * k * k * t_end).exp();
    Row {
        case: "taylor_green",
        setting: format!("{n}^2 x 4, nu dt/h^2 = {diffusion} ({steps} steps)"),
        wall_s: wall,
        error: energy(&s) / e0 / want - 1.0,
        reference: "kinetic energy decay exp(-4 nu k^2 t)".into(),
    }
}

pub(crate) fn drag_array(n: usize) -> Row {
    let (phi, k_zh, g) = (0.125, 4.292, 1e-3);
    let p = FluidParams {
        size: [1.0; 3],
        cells: [n; 3],
        y_boundary: YBoundary::Periodic,
        wall_velocity: [0.0; 2],
        density: 1.0,
        viscosity: 1.0,
        body_force: [g, 0.0, 0.0],
        viscous: ViscousScheme::AdamsBashforth2,
        advection: true,
    };
    let a = (3.0 * phi / (4.0 * PI)).cbrt();
    let h = 1.0 / n as f64;
    let t0 = Instant::now();
    let mut s = FluidSolver::new(&p).expect("valid parameters");
    let mut ibm = Kajishima2001Ibm::new(&p, 1, a, IbmParams::default()).expect("valid IBM");
    let c = ((n / 2) as f64 + 0.5) * h;
    ibm.spheres_mut()[0].position = [c; 3];
    ibm.spheres_mut()[0].radius = a;
    // Started near the answer (only the converged value matters); converged when the
    // slowest viscous mode's remaining change is below 1e-5 of U.
    let u_start = g / (6.0 * PI * a * k_zh);
    s.set_velocity(|_| u_start, |_| 0.0, |_| 0.0);
    let dt = 0.08 * h * h;
    let n_slow = 1.0 / (4.0 * PI * PI) / dt;
    let mean = |s: &FluidSolver| s.u().iter().sum::<f64>() / s.u().len() as f64;
    let mut u_old = mean(&s);
    for it in 1..=40_000 {
        ibm.step(&mut s, dt).expect("stable");
        let u = mean(&s);
        if it > 2 && n_slow * ((u - u_old) / u).abs() < 1e-5 {
            break;
        }
        u_old = u;
    }
    let k = g / (6.0 * PI * a * mean(&s));
    Row {
        case: "drag_array",
        setting: format!("d/h = {:.1} ({n}^3)", 2.0 * a / h),
        wall_s: t0.elapsed().as_secs_f64(),
        error: k / k_zh - 1.0,
        reference: "Zick & Homsy (1982) at phi = 0.125".into(),
    }
}

/// A torque-free sphere at the centre of a plane Couette cell (fluid + immersed boundary;
/// its rotation integrated from the IBM torque, I dω/dt = T): it turns with the fluid at
/// ω_z = -γ̇/2 (Jeffery 1922, unbounded Stokes flow; the walls 2.5 radii away slow it a
/// little, part of the error). The sphere's radius is a sixth of the gap; `n` cells.
pub(crate) fn free_sphere(n: usize) -> Row {
    let gamma = 1e-2; // 1/s: Re = gamma a^2 / nu ~ 3e-4
    let h = 1.0 / n as f64;
    let a = 1.0 / 6.0;
    let t0 = Instant::now();
    let (mut s, mut ibm) =
        fluid::scenes::sphere_in_unit_couette(n, gamma, a, ViscousScheme::CrankNicolson)
            .expect("valid scene");
    // Density 10: the rotational relaxation time rho_p a^2 / (15 mu) = 0.019 is several
    // steps, so the explicit update of omega is stable; the steady rate does not depend on it.
    let inertia = 0.4 * 10.0 * 4.0 / 3.0 * PI * a.powi(5);
    let dt = h * h; // nu dt / h^2 = 1
    // Ten channel viscous times (Ly^2 / (pi^2 nu)) and 50 rotational relaxation times.
    let steps = (1.0 / dt).ceil() as usize;
    let mut omega = 0.0;
    for _ in 0..steps {
        ibm.step(&mut s, dt).expect("stable step");
        omega += dt * ibm.loads()[0].torque[2] / inertia;
        ibm.spheres_mut()[0].angular_velocity = [0.0, 0.0, omega];
    }
    Row {
        case: "free_sphere_shear",
        setting: format!("d/h = {:.0} ({n}^3), {steps} steps", 2.0 * a / h),
        wall_s: t0.elapsed().as_secs_f64(),
        error: omega / (-0.5 * gamma) - 1.0,
        reference: "omega = -gamma_dot / 2 (Jeffery 1922; unbounded)".into(),
    }
}
