//! The parallel scheme's lag correction (`DemSolver::set_lagged_load`) on a model of the
//! fluid: one sphere whose load at fluid step k is `G - B v`, with `v` its velocity at the
//! end of step k-1 (the kinematics the fluid saw) and `B = 6 pi mu a` (Stokes). The fluid
//! step is `g = B dt_f / m = 1.5` particle response times.
//!
//! - Serial (the load of step k drives step k): `e_k = (1 - g) e_(k-1)`, stable (|1 - g| = 0.5).
//! - Parallel, uncorrected (the load of step k-1): `e_k = e_(k-1) - g e_(k-2)`, whose roots
//!   have modulus sqrt(g) = 1.22: it grows.
//! - Parallel, corrected with `beta = B`: over the sub-steps the load is
//!   `G - B v_ref - B (v - v_ref) = G - B v`, the drag integrated implicitly, so it relaxes
//!   to the terminal velocity `G / B` (better damped than the serial scheme).

use dem::{DemParams, DemSolver, Particles};

const MU: f64 = 21e-3;
const A: f64 = 0.27e-6;
const G: f64 = 1e-9;
const SUBSTEPS: usize = 300;
const MACRO_STEPS: usize = 40;

/// A sphere at rest in the middle of the box and its Stokes coefficient B, N s/m.
fn sphere() -> (DemSolver, f64) {
    let mut p = Particles::default();
    p.push(A, 2500.0, [2.5e-6; 3]);
    let b = 6.0 * std::f64::consts::PI * MU * A;
    let tau = p.mass(0) / b;
    let params = DemParams {
        // dt_f = SUBSTEPS dt = 1.5 tau
        dt: 1.5 * tau / SUBSTEPS as f64,
        dlvo: None,
        ..DemParams::default()
    };
    (DemSolver::new(params, p).unwrap(), b)
}

/// The model fluid's load from the kinematics of the previous step.
fn load(s: &DemSolver, b: f64) -> [[f64; 3]; 1] {
    [[G - b * s.particles().velocity[0][0], 0.0, 0.0]]
}

/// `|v / (G / B) - 1|` after the macro steps, the load of step k-1 (parallel) or k.
fn run(lagged: bool, correction: Option<f64>) -> f64 {
    let (mut s, b) = sphere();
    if let Some(factor) = correction {
        s.enable_lag_correction(factor, MU);
    }
    let none = [[0.0; 3]];
    // The fluid's load of step 0 (before any step): its initial zero load.
    let mut previous = none;
    for _ in 0..MACRO_STEPS {
        let now = load(&s, b);
        let f = if lagged { previous } else { now };
        previous = now;
        if correction.is_some() {
            s.set_lagged_load(&f, &none);
        } else {
            s.set_external_load(&f, &none);
        }
        s.advance(SUBSTEPS);
    }
    let e = (s.particles().velocity[0][0] / (G / b) - 1.0).abs();
    println!("lagged {lagged}, correction {correction:?}: relative error {e:e}");
    e
}

#[test]
fn the_serial_scheme_relaxes_to_the_terminal_velocity() {
    let e = run(false, None);
    // 0.5^40 ~ 1e-12
    assert!(e < 1e-9, "serial: relative error {e:e}");
}

#[test]
fn the_uncorrected_lag_grows() {
    let e = run(true, None);
    // The model's roots give sqrt(1.5)^40 ~ 3e3 times the initial error (1); measured 134
    // (the sub-steps integrate the held load exactly, the model lumps it).
    assert!(e > 10.0, "uncorrected lag: relative error {e:e}");
}

/// With the coefficient the model's own (factor 1), and off by a factor 2 either way (the
/// model's stability window: `e_k = a e_(k-1) - (1 - a)(1/c - 1) e_(k-2)`, `a = exp(-c g)`,
/// moduli 0.71 at c = 2 and 0.73 at c = 0.5).
#[test]
fn the_corrected_lag_relaxes_to_the_terminal_velocity() {
    for (factor, tol) in [(1.0, 1e-9), (2.0, 1e-4), (0.5, 1e-4)] {
        let e = run(true, Some(factor));
        assert!(e < tol, "factor {factor}: relative error {e:e}");
    }
}

/// The correction is taken at the new velocity of each sub-step (implicit), so a large
/// coefficient does not go unstable within the sub-steps: here the rotational one is
/// `beta_r dt_p / (2 I) = 12.5` (factor 50, dt_p = 0.15 tau_p), where the explicit form
/// would multiply the spin's deviation by 1 - 2 x = -24 per sub-step. A sphere spun up by
/// one macro step's torque, then left without load: the correction pulls the spin back
/// toward the reference, and the deviation stays below the kick.
#[test]
fn a_large_coefficient_is_stable_within_the_sub_steps() {
    let mut p = Particles::default();
    p.push(A, 2500.0, [2.5e-6; 3]);
    let (m, inertia) = (p.mass(0), p.inertia(0));
    let tau = m / (6.0 * std::f64::consts::PI * MU * A);
    let dt = 0.15 * tau;
    let params = DemParams {
        dt,
        dlvo: None,
        ..DemParams::default()
    };
    let mut s = DemSolver::new(params, p).unwrap();
    s.enable_lag_correction(50.0, MU);
    // One macro step of 10 sub-steps with a torque that would add 1e5 rad/s, and a force
    // that would add 0.01 m/s; then none.
    let kick = (
        [[0.01 * m / (10.0 * dt), 0.0, 0.0]],
        [[0.0, 0.0, 1e5 * inertia / (10.0 * dt)]],
    );
    let none = [[0.0; 3]];
    s.set_lagged_load(&kick.0, &kick.1);
    s.advance(10);
    let (mut v_max, mut w_max) = (0.0f64, 0.0f64);
    for _ in 0..20 {
        s.set_lagged_load(&none, &none);
        s.advance(10);
        let (v, w) = (s.particles().velocity[0], s.particles().angular_velocity[0]);
        assert!(v[0].is_finite() && w[2].is_finite(), "{v:?} {w:?}");
        (v_max, w_max) = (v_max.max(v[0].abs()), w_max.max(w[2].abs()));
    }
    println!("largest |v| {v_max:e} m/s, |w| {w_max:e} rad/s over 20 macro steps");
    assert!(v_max <= 0.01 && w_max <= 1e5, "v {v_max:e}, w {w_max:e}");
    assert!(w_max > 0.0, "the kick moved nothing");
}
