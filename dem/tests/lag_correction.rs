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
