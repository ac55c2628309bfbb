//! Plane Couette flow: the steady linear profile and the start-up transient.

mod common;

use common::{couette, max_abs, max_diff};
use fluid::{FluidError, FluidSolver, ViscousScheme};
use std::f64::consts::PI;

/// Analytic start-up of plane Couette flow between walls at -U/2 (y = 0) and +U/2 (y = h),
/// fluid at rest at t = 0. Separation of variables (e.g. Pozrikidis, Introduction to
/// Theoretical and Computational Fluid Dynamics, 2nd ed. 2011, sec. 6.14 on unsteady
/// unidirectional flows; Schlichting & Gersten, Boundary-Layer Theory, ch. 5): with the steady
/// profile `u_s = U (y/h - 1/2)` the deviation `theta = u - u_s` has `theta(0) = theta(h) = 0`
/// and `theta(y, 0) = U (1/2 - y/h)`, whose sine series has only even terms:
/// `u = U (y/h - 1/2) + sum_{n even} 2U/(n pi) sin(n pi y / h) exp(-nu n^2 pi^2 t / h^2)`.
fn couette_startup(y: f64, t: f64, h: f64, u: f64, nu: f64) -> f64 {
    let mut s = u * (y / h - 0.5);
    for n in (2..4000).step_by(2) {
        let nf = n as f64;
        let decay = (-nu * nf * nf * PI * PI * t / (h * h)).exp();
        if decay < 1e-18 {
            break;
        }
        s += 2.0 * u / (nf * PI) * (nf * PI * y / h).sin() * decay;
    }
    s
}

#[test]
fn steady_linear_profile_is_kept_to_round_off() {
    // The image-ghost wall closure is exact for linear profiles, and the linear profile has no
    // advective or pressure contribution, so it is a discrete steady state.
    let params = couette([16, 40, 16], ViscousScheme::CrankNicolson);
    let mut s = FluidSolver::new(&params).unwrap();
    s.set_linear_shear_profile();
    let initial = s.u().to_vec();
    // 10x the explicit viscous limit: the default use, far beyond what AB2 would allow.
    let dt = 10.0 * s.stable_dt().viscous_explicit;
    let mut d = None;
    for _ in 0..50 {
        d = Some(s.step(dt).unwrap());
    }
    let d = d.unwrap();
    let u_scale = 0.5 * params.mean_shear_rate() * params.size[1];
    let tau = params.viscosity * params.mean_shear_rate();
    // Tolerances: round-off of ~50 steps on O(1) numbers, 1e-12 relative.
    let du = max_diff(s.u(), &initial) / u_scale;
    let dv = max_abs(s.v()) / u_scale;
    let dw = max_abs(s.w()) / u_scale;
    println!("steady Couette: |du|/U = {du:.2e}, |v|/U = {dv:.2e}, |w|/U = {dw:.2e}");
    assert!(du < 1e-12 && dv < 1e-12 && dw < 1e-12);
    for (side, t) in d.wall_shear_stress.iter().enumerate() {
        let rel = (t / tau - 1.0).abs();
        println!("wall {side}: tau = {t:.6e} Pa (mu U/h = {tau:.6e} Pa), rel err {rel:.2e}");
        assert!(rel < 1e-12, "wall {side}: {t} vs {tau}");
    }
    // Mean profile at the cell centres is the line itself.
    let ys = s.grid().cell_centres_y();
    let [u0, u1] = params.wall_velocity;
    let want: Vec<f64> = ys
        .iter()
        .map(|y| u0 + (u1 - u0) * y / params.size[1])
        .collect();
    assert!(max_diff(&s.mean_profile(), &want) / u_scale < 1e-12);
    assert!(d.max_divergence * params.size[1] / u_scale < 1e-10);
}

/// Runs the start-up transient to `t_end` (s) with `dt` and returns (mean profile, solver).
fn startup(ny: usize, viscous: ViscousScheme, dt: f64, t_end: f64) -> (Vec<f64>, FluidSolver) {
    let params = couette([4, ny, 4], viscous);
    let mut s = FluidSolver::new(&params).unwrap();
    let steps = (t_end / dt).round() as usize;
    for _ in 0..steps {
        s.step(dt).unwrap();
    }
    (s.mean_profile(), s)
}

/// Max error of the start-up profile against the series, relative to U.
fn startup_error(ny: usize, t_end: f64) -> f64 {
    let p = couette([4, ny, 4], ViscousScheme::CrankNicolson);
    let nu = p.kinematic_viscosity();
    let dy = p.size[1] / ny as f64;
    // Diffusion-limited dt ~ dy^2 so the O(dt^2) time error (~dy^4) is negligible.
    let dt = 0.25 * dy * dy / nu;
    let (prof, s) = startup(ny, ViscousScheme::CrankNicolson, dt, t_end);
    let u = p.wall_velocity[1] - p.wall_velocity[0];
    let want: Vec<f64> = s
        .grid()
        .cell_centres_y()
        .iter()
        .map(|&y| couette_startup(y, s.time(), p.size[1], u, nu))
        .collect();
    max_diff(&prof, &want) / u
}

#[test]
fn startup_transient_matches_series_with_second_order_convergence() {
    let p = couette([4, 16, 4], ViscousScheme::CrankNicolson);
    let t_diff = p.size[1].powi(2) / p.kinematic_viscosity(); // h^2/nu, s
    let t_end = 0.05 * t_diff; // the transient is well developed but far from steady
    let e16 = startup_error(16, t_end);
    let e32 = startup_error(32, t_end);
    let order = (e16 / e32).log2();
    println!("Couette start-up: err/U ny=16 {e16:.3e}, ny=32 {e32:.3e}, order {order:.2}");
    // Second-order scheme: the error must shrink ~4x per halving of dy (order 2 +- 0.2,
    // allowing for the higher-order terms at these coarse grids), and at ny = 32 it is
    // ~(pi dy/h)^2 / 12 ~ 1e-3 of U or below.
    assert!((order - 2.0).abs() < 0.2, "order {order}");
    assert!(e32 < 2e-3, "error {e32}");
}

#[test]
fn implicit_and_explicit_viscous_agree_at_small_dt() {
    let p = couette([4, 24, 4], ViscousScheme::AdamsBashforth2);
    let s = FluidSolver::new(&p).unwrap();
    let dt = 0.5 * s.stable_dt().viscous_explicit;
    let t_end = 0.02 * p.size[1].powi(2) / p.kinematic_viscosity();
    let (ab2, _) = startup(24, ViscousScheme::AdamsBashforth2, dt, t_end);
    let (cn, _) = startup(24, ViscousScheme::CrankNicolson, dt, t_end);
    let u = p.wall_velocity[1] - p.wall_velocity[0];
    let diff = max_diff(&ab2, &cn) / u;
    println!("AB2 vs CN viscous at dt = half the AB2 limit: max diff / U = {diff:.2e}");
    // Both are second order in time; at a diffusion number of 1/8 their difference is the
    // O(dt^2) truncation, measured ~1e-5 of U; 1e-4 fails if either scheme is wrong
    // (an O(dt) error would be ~1e-2).
    assert!(diff < 1e-4, "diff {diff}");
}

#[test]
fn implicit_is_stable_at_ten_times_the_explicit_limit_and_explicit_is_refused() {
    let p = couette([4, 24, 4], ViscousScheme::CrankNicolson);
    let mut s = FluidSolver::new(&p).unwrap();
    let dt = 10.0 * s.stable_dt().viscous_explicit;
    let u = p.wall_velocity[1] - p.wall_velocity[0];
    let ke_steady = {
        let mut t = FluidSolver::new(&p).unwrap();
        t.set_linear_shear_profile();
        t.kinetic_energy()
    };
    let t_end = 1.0 * p.size[1].powi(2) / p.kinematic_viscosity();
    let steps = (t_end / dt) as usize;
    for _ in 0..steps {
        let d = s.step(dt).unwrap();
        // Start-up from rest: the energy rises monotonically towards the steady value and
        // never overshoots it by more than round-off.
        assert!(d.kinetic_energy <= ke_steady * (1.0 + 1e-9));
    }
    let ys = s.grid().cell_centres_y();
    let want: Vec<f64> = ys.iter().map(|&y| u * (y / p.size[1] - 0.5)).collect();
    // After one diffusion time h^2/nu the slowest mode (n = 2) has decayed by
    // exp(-4 pi^2) ~ 7e-18 and CN damps the fast modes by |1 - a|/(1 + a) < 1 per step;
    // 1e-9 of U (measured ~1e-16) is far below any sign of instability.
    let err = max_diff(&s.mean_profile(), &want) / u;
    println!("CN at 10x explicit limit, {steps} steps: profile err/U {err:.2e}");
    assert!(err < 1e-9);

    let mut e = FluidSolver::new(&couette([4, 24, 4], ViscousScheme::AdamsBashforth2)).unwrap();
    let lim = e.stable_dt();
    match e.step(10.0 * lim.viscous_explicit) {
        Err(FluidError::UnstableTimeStep {
            bound,
            max_stable_dt,
            ..
        }) => {
            assert!(bound.contains("viscous"));
            assert_eq!(max_stable_dt, lim.max_dt);
            let msg = e.step(10.0 * lim.viscous_explicit).unwrap_err().to_string();
            println!("refusal: {msg}");
            assert!(msg.contains("largest stable time step"));
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
    assert_eq!(e.time(), 0.0);
}
