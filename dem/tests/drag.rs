//! The optional Stokes-drag closure: relaxation to the imposed shear flow, u(y) and Omega.

#![allow(clippy::needless_range_loop)] // component loops mirror the formulas

use dem::{DemParams, DemSolver, Particles, StokesDrag};

/// A sphere at rest at height y in shear flow gamma (y - Ly/2) relaxes to u(y) with time
/// tau = m/(6 pi mu a) and spins up to Omega = -gamma/2 with tau_r = I/(8 pi mu a^3). After
/// 40 tau both are reached to 1e-9 relative (exp(-40) ~ 4e-18; the discrete decay factor per
/// step differs from exp(-dt/tau) by O((dt/tau)^2), which changes the rate, not the limit).
/// At t = tau the velocity is 1 - 1/e of the target: measured 6e-4 relative at dt/tau = 0.05
/// (drag on the predicted full-step velocity; the plain half-step velocity gave 1.4 %);
/// tolerance 2e-3.
#[test]
fn relaxes_to_imposed_shear() {
    let gamma = 1e5;
    let mu = 21e-3;
    let a = 0.27e-6;
    let y = 3.5e-6;
    let mut p = Particles::default();
    p.push(a, 2500.0, [2.5e-6, y, 2.5e-6]);
    let m = p.mass(0);
    let tau = m / (6.0 * std::f64::consts::PI * mu * a);
    let params = DemParams {
        dt: tau / 20.0,
        dlvo: None,
        stokes_drag: Some(StokesDrag {
            viscosity: mu,
            shear_rate: gamma,
        }),
        ..DemParams::default()
    };
    let mut s = DemSolver::new(params, p).unwrap();
    let u = gamma * (y - 2.5e-6);
    s.advance(20);
    let v = s.particles().velocity[0][0];
    let want = u * (1.0 - (-1.0f64).exp());
    println!("drag: v(tau) = {v:e}, analytic {want:e}");
    assert!((v / want - 1.0).abs() < 2e-3);
    s.advance(780);
    let v = s.particles().velocity[0];
    let w = s.particles().angular_velocity[0];
    assert!((v[0] / u - 1.0).abs() < 1e-9, "{v:?}");
    assert!((w[2] / (-0.5 * gamma) - 1.0).abs() < 1e-9, "{w:?}");
    assert!(s.stability().drag_relaxation_time.unwrap() < tau);
}

/// Off by default: a moving particle keeps its velocity.
#[test]
fn no_hydrodynamic_force_by_default() {
    let mut p = Particles::default();
    p.push_moving(0.27e-6, 2500.0, [2.5e-6; 3], [0.1, 0.0, 0.0], [0.0; 3]);
    let mut s = DemSolver::new(
        DemParams {
            dlvo: None,
            ..DemParams::default()
        },
        p,
    )
    .unwrap();
    s.advance(100);
    assert_eq!(s.particles().velocity[0], [0.1, 0.0, 0.0]);
}
