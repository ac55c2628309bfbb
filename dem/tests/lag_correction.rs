//! The load corrections (`DemSolver::set_lagged_load`: the parallel scheme's lag correction, the serial scheme's drag response) on a model of the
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

/// The serial scheme's drag response (`DemSolver::enable_drag_response`) on the same model
/// fluid, the load of step k from the kinematics the sub-steps start from: with factor 1
/// the load over the sub-steps is `G - B v`, the Stokes drag integrated implicitly, so the
/// sphere follows the exact start-up `v(t) = (G / B)(1 - exp(-t / tau))` whatever the fluid
/// step; a held load overshoots it by the drag change within the step. Returns the largest
/// relative deviation from the exact curve over the macro steps, with `substeps` particle
/// steps of `1.5 tau / 300` each per fluid step.
fn start_up_error(response: Option<f64>, substeps: usize) -> f64 {
    let (mut s, b) = sphere();
    let tau = s.particles().mass(0) / b;
    if let Some(factor) = response {
        s.enable_drag_response(factor, MU);
    }
    let none = [[0.0; 3]];
    let mut worst = 0.0f64;
    while s.time() < 6.0 * tau {
        s.set_lagged_load(&load(&s, b), &none);
        s.advance(substeps);
        let exact = 1.0 - (-s.time() / tau).exp();
        worst = worst.max((s.particles().velocity[0][0] / (G / b) - exact).abs());
    }
    println!("response {response:?}, {substeps} sub-steps: largest deviation {worst:e}");
    worst
}

#[test]
fn the_drag_response_follows_the_exact_start_up_at_any_fluid_step() {
    // Fluid steps of 1.5 tau (as above), 0.5 tau and 0.05 tau.
    for substeps in [300, 100, 10] {
        let e = start_up_error(Some(1.0), substeps);
        // Velocity Verlet's own error at dt_p = tau / 200 (second order), not the splitting's.
        assert!(e < 1e-4, "{substeps} sub-steps: deviation {e:e}");
    }
}

#[test]
fn a_held_load_deviates_by_the_drag_change_within_the_fluid_step() {
    // Under a held load the velocity after k fluid steps of g = B dt_f / m response times is
    // 1 - (1 - g)^k (in units of G / B; the sub-steps integrate the held load exactly), against
    // the exact 1 - exp(-k g): a first-order error, 0.72 at g = 1.5 (the first step ends at
    // 1.5 against 0.78) and 0.0094 at g = 0.05.
    for (substeps, g) in [(300, 1.5f64), (10, 0.05)] {
        let model = (1..200)
            .map(|k| ((1.0 - g).powi(k) - (-(k as f64) * g).exp()).abs())
            .fold(0.0, f64::max);
        let e = start_up_error(None, substeps);
        assert!(
            (e / model - 1.0).abs() < 0.01,
            "held load, fluid step {g} tau: deviation {e:e}, first-order model {model:e}"
        );
    }
}

/// The reference moves with every load in the serial mode: a sphere at a steady velocity
/// under a load that balances it feels no correction, so it keeps that velocity.
#[test]
fn the_drag_response_leaves_a_balanced_sphere_alone() {
    let (mut s, b) = sphere();
    s.enable_drag_response(1.0, MU);
    let none = [[0.0; 3]];
    // Spin up to the terminal velocity with the exact load, then hold it there.
    for _ in 0..MACRO_STEPS {
        s.set_lagged_load(&load(&s, b), &none);
        s.advance(SUBSTEPS);
    }
    let v0 = s.particles().velocity[0][0];
    for _ in 0..5 {
        s.set_lagged_load(&load(&s, b), &none);
        s.advance(SUBSTEPS);
    }
    let v1 = s.particles().velocity[0][0];
    assert!(((v1 - v0) / v0).abs() < 1e-12, "{v0:e} -> {v1:e}");
}

/// The drag response acts on the particles alone (the fluid never receives it), so between
/// walls its first moment enters the pair virial (`take_mean_pair_virial_xy`) as a load
/// from the mid-plane, `(y − Ly/2) F_x − ½ T_z`: with it the particle stress balances the
/// wall stress. Oracle: the momentum budget of one sphere above the mid-plane under a held
/// force and torque over one fluid step, whose response share is the change of its momentum
/// and spin less the held load's impulse. Tolerance 1 %: the virial samples the response
/// once per sub-step at its implicit update, the kicks apply the mean of two neighbouring
/// values, which differs by half the last one over the 300 sub-steps (0.3 %).
#[test]
fn the_drag_response_enters_the_pair_virial_as_a_load_from_the_mid_plane() {
    let mut p = Particles::default();
    let y = 4e-6;
    p.push(A, 2500.0, [2.5e-6, y, 2.5e-6]);
    let (m, inertia) = (p.mass(0), p.inertia(0));
    let b = 6.0 * std::f64::consts::PI * MU * A;
    let tau = m / b;
    let params = DemParams {
        dt: 1.5 * tau / SUBSTEPS as f64,
        dlvo: None,
        ..DemParams::default()
    };
    let (dt, mid) = (params.dt, 0.5 * params.domain[1]);
    let mut s = DemSolver::new(params, p).unwrap();
    s.enable_drag_response(1.0, MU);
    // The torque opposite to the force's moment, so the two shares add up, of like size.
    let (g, q) = (G, -2.0 * (y - mid) * G);
    s.set_lagged_load(&[[g, 0.0, 0.0]], &[[0.0, 0.0, q]]);
    let _ = s.take_mean_pair_virial_xy();
    s.advance(SUBSTEPS);
    let virial = s.take_mean_pair_virial_xy();
    let span = SUBSTEPS as f64 * dt;
    let (v, w) = (
        s.particles().velocity[0][0],
        s.particles().angular_velocity[0][2],
    );
    let response_f = m * v / span - g;
    let response_t = inertia * w / span - q;
    let expected = (y - mid) * response_f - 0.5 * response_t;
    println!(
        "virial {virial:e} N m against the budget's {expected:e} (force share {:e}, torque share {:e})",
        (y - mid) * response_f,
        -0.5 * response_t
    );
    assert!(
        response_f / g < -0.3 && response_t / q < -0.3,
        "the response is too weak to test: {response_f:e} N, {response_t:e} N m"
    );
    assert!(
        (virial / expected - 1.0).abs() < 0.01,
        "virial {virial:e} against {expected:e}"
    );
}
