//! The lubrication correction (`dem::lubrication`) in the particle solver: two spheres
//! pressed together in ethylene glycol approach at the squeeze film's quasi-steady speed
//! F / beta(h) at every gap (the implicit pair update is exact there, at a step where an
//! explicit one would be at its limit), conserving momentum; a dense cluster with a dozen
//! close neighbours per particle stays stable; a sphere sliding past a wall feels the
//! tangential force and torque of the published forms.

mod common;

use common::{R, RHO, collision_params};
use dem::lubrication::{WALL_SHEAR_COEFFICIENTS, log_factor, normal_coefficient};
use dem::{ContactParams, DemSolver, LubricationParams, Particles};
use std::f64::consts::PI;

/// Ethylene glycol (Table 1).
const MU: f64 = 21e-3;

fn lubrication() -> LubricationParams {
    LubricationParams {
        viscosity: MU,
        // The defaults at Table 1's 0.125 µm grid spacing.
        normal_activation_gap: 0.125e-6 * 2.0,
        normal_offset: 0.125e-6 * 0.45,
        pair_normal_offset: 0.125e-6 * 0.25,
        tangential_activation_gap: 0.125e-6 * 0.5,
        min_gap: 15e-9,
        gap_tolerance: 1e-3,
    }
}

#[test]
fn pressed_spheres_approach_at_the_squeeze_films_speed() {
    let l = lubrication();
    let mut params = collision_params(ContactParams::default(), 1e-10, false);
    params.lubrication = Some(l);
    let gap0 = 80e-9;
    let mut p = Particles::default();
    let c = 2e-6;
    p.push(R, RHO, [c - R - 0.5 * gap0, c, c]);
    p.push(R, RHO, [c + R + 0.5 * gap0, c, c]);
    let mut s = DemSolver::new(params, p).unwrap();
    // At the saturation gap the implicit update's rate beta dt (1/m_i + 1/m_j) is 0.47.
    let m = s.particles().mass(0);
    let beta_min = normal_coefficient(&l, 0.5 * R, l.min_gap, l.pair_normal_offset);
    println!(
        "beta dt (2/m) at the saturation gap: {:.3}",
        beta_min * 1e-10 * 2.0 / m
    );
    let press = 1e-10;
    s.set_external_load(&[[press, 0.0, 0.0], [-press, 0.0, 0.0]], &[[0.0; 3]; 2]);
    let mut checked = 0;
    for target in [40e-9, 25e-9, 18e-9] {
        loop {
            s.step();
            let p = s.particles();
            let gap = p.position[1][0] - p.position[0][0] - 2.0 * R;
            if gap <= target {
                let u = p.velocity[0][0] - p.velocity[1][0];
                let expected = press / normal_coefficient(&l, 0.5 * R, gap, l.pair_normal_offset);
                println!("gap {gap:e} m: approach {u:e} m/s, F / beta(h) = {expected:e} m/s");
                assert!(
                    (u / expected - 1.0).abs() < 0.01,
                    "gap {gap:e}: {u:e} vs {expected:e}"
                );
                // Momentum: the pressing loads cancel, so it stays zero.
                let mom = p.mass(0) * p.velocity[0][0] + p.mass(1) * p.velocity[1][0];
                assert!(mom.abs() < 1e-12 * p.mass(0) * u.abs(), "momentum {mom:e}");
                checked += 1;
                break;
            }
        }
    }
    assert_eq!(checked, 3);
}

#[test]
fn a_dense_cluster_with_many_close_neighbours_stays_stable() {
    // A simple cubic block of 27 spheres 16 nm apart (each inside the others' activation
    // gaps, six at the saturation gap and twelve more within reach of the shear terms),
    // started with random velocities: the damping only removes energy.
    let mut params = collision_params(ContactParams::default(), 1e-10, false);
    params.lubrication = Some(LubricationParams {
        normal_activation_gap: 0.4e-6,
        tangential_activation_gap: 0.4e-6,
        ..lubrication()
    });
    params.domain = [6e-6; 3];
    let mut p = Particles::default();
    let mut rng = dem::rng::Rng::new(7);
    let pitch = 2.0 * R + 16e-9;
    for i in 0..27 {
        let o = |k: usize| ((i / 3usize.pow(k as u32)) % 3) as f64 - 1.0;
        let v = [
            rng.uniform(-0.01, 0.01),
            rng.uniform(-0.01, 0.01),
            rng.uniform(-0.01, 0.01),
        ];
        p.push_moving(
            R,
            RHO,
            [
                3e-6 + o(0) * pitch,
                3e-6 + o(1) * pitch,
                3e-6 + o(2) * pitch,
            ],
            v,
            [0.0; 3],
        );
    }
    let mut s = DemSolver::new(params, p).unwrap();
    let energy = |s: &DemSolver| {
        let d = s.diagnostics();
        d.kinetic_energy_translational + d.kinetic_energy_rotational
    };
    let mut last = energy(&s);
    let start = last;
    for _ in 0..200 {
        s.advance(10);
        let e = energy(&s);
        assert!(
            e.is_finite() && e <= last * (1.0 + 1e-12),
            "energy {last:e} -> {e:e}"
        );
        last = e;
    }
    println!("kinetic energy {start:e} J -> {last:e} J over 2000 steps");
    assert!(last < 0.5 * start, "the film damps the relative motion");
}

#[test]
fn a_sphere_pushed_along_a_wall_slides_and_rolls_at_the_films_steady_state() {
    // Pushed along x by F at a fixed 30 nm gap (no normal force), torque-free: the film's
    // resistance F.t = A (-v) - B w, T.b = C (-v) - D w (t = x, b = e x t = z with e = -y
    // toward the wall) gives the steady w = -C v / D and v = F / (A - B C / D): it slides
    // and rolls along the wall. The implicit update reaches that exactly.
    let l = lubrication();
    let mut params = collision_params(ContactParams::default(), 1e-10, true);
    params.lubrication = Some(l);
    let gap = 30e-9;
    let mut p = Particles::default();
    p.push(R, RHO, [2e-6, R + gap, 2e-6]);
    let mut s = DemSolver::new(params, p).unwrap();
    let force = 1e-12;
    s.set_external_load(&[[force, 0.0, 0.0]], &[[0.0; 3]]);
    let big_l = log_factor(&l, gap);
    let c = WALL_SHEAR_COEFFICIENTS;
    let pl = PI * MU * big_l;
    let (a, b) = (6.0 * pl * R * c[0], 6.0 * pl * R * R * c[2]);
    let (cc, d) = (8.0 * pl * R * R * c[1], 8.0 * pl * R * R * R * c[3]);
    let v = force / (a - b * cc / d);
    let w = -cc * v / d;
    // The slowest relaxation is the translation's, m / A = 5 us = 5e4 steps.
    s.advance(1_000_000);
    let got = (s.particles().velocity[0], s.particles().angular_velocity[0]);
    println!(
        "steady v {:e} m/s (expected {v:e}), w {:e} rad/s (expected {w:e})",
        got.0[0], got.1[2]
    );
    assert!((got.0[0] / v - 1.0).abs() < 1e-6, "{got:?}");
    assert!((got.1[2] / w - 1.0).abs() < 1e-6, "{got:?}");
    assert!(w < 0.0, "it rolls along +x on the bottom wall (w_z < 0)");
    assert!(got.0[1].abs() < 1e-12 && got.1[0].abs() < 1e-9, "{got:?}");
    // The wall carries the push: the force on wall 0 is F along x.
    let on_wall = s.diagnostics().wall_force[0][0];
    assert!((on_wall / force - 1.0).abs() < 1e-6, "{on_wall:e}");
    // And so does the interparticle stress: torque-free, the sphere's film force -F acts
    // a height R + gap above the wall with no torque to share its moment, d_y F_x =
    // -(R + gap) F (the symmetric virial would count half of it).
    let _ = s.take_mean_pair_virial_xy();
    s.advance(1000);
    let virial = s.take_mean_pair_virial_xy();
    let want = -(R + gap) * force;
    assert!(
        (virial / want - 1.0).abs() < 1e-6,
        "stress term {virial:e} vs {want:e}"
    );
}

/// The kept pair coefficients (`lubrication.gap_tolerance` = 1e-3) against the plain
/// evaluation at every step (0): a random φ = 0.3 slurry between sheared walls, started
/// with speeds of a 1e4 1/s shear, the pair and wall terms all acting. The coefficients
/// are within 1e-3 of the plain ones, so the velocities the correction changes (by its
/// own size, at most the speeds themselves) differ by at most about 1e-3 of the speeds.
#[test]
fn kept_coefficients_follow_the_plain_evaluation() {
    let run = |gap_tolerance: f64| {
        let domain = [3e-6, 3e-6, 3e-6];
        let p = common::random_slurry(domain, 0.3, 3, 4, 0.03);
        let mut params = collision_params(ContactParams::default(), 1e-10, true);
        params.domain = domain;
        params.wall_velocity = params.couette_wall_velocity(1e4);
        params.lubrication = Some(LubricationParams {
            gap_tolerance,
            ..lubrication()
        });
        let mut s = DemSolver::new(params, p).unwrap();
        s.advance(3000);
        let v = s.particles().velocity.clone();
        let w = s.particles().angular_velocity.clone();
        (v, w, s.take_mean_pair_virial_xy())
    };
    let (v0, w0, s0) = run(0.0);
    let (v1, w1, s1) = run(2.5e-4);
    let max = |a: &[[f64; 3]]| a.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    let diff = |a: &[[f64; 3]], b: &[[f64; 3]]| {
        a.iter()
            .flatten()
            .zip(b.iter().flatten())
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
    };
    let (dv, dw) = (diff(&v0, &v1) / max(&v0), diff(&w0, &w1) / max(&w0));
    let ds = (s1 / s0 - 1.0).abs();
    println!("kept against plain: velocities {dv:.2e}, spins {dw:.2e}, pair virial {ds:.2e}");
    assert!(dv < 1e-3 && dw < 1e-3 && ds < 1e-3, "{dv:e} {dw:e} {ds:e}");
    assert!(dv > 0.0, "the kept path is its own");
}
