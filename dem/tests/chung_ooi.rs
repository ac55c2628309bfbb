//! DEM benchmark tests of Chung & Ooi (2011, Granular Matter 13, 643-656), numbered as there:
//! Test 1 elastic normal impact of two identical spheres; Test 2 elastic normal impact of a
//! sphere with a rigid plane; Test 3 normal impact with a plane at different restitution
//! coefficients; Test 4 oblique impact with a plane at constant speed and different incident
//! angles; Test 5 oblique impact with a plane at constant normal and different tangential
//! velocities; Test 7 oblique impact of two identical spheres.
//!
//! Chung & Ooi specify Hertz-Mindlin contacts for glass and aluminium spheres; this crate uses
//! the paper's linear Cundall-Strack law, so the oracle here is the analytic solution of the
//! same test geometry with the linear law (the benchmark's structure, not its Hertzian
//! numbers): duration pi/w_d, peak overlap v sqrt(m*/kn), restitution e_n, and the normalised
//! rebound-angle curves of Maw, Barber & Fawcett / Thornton in the stick and gross-sliding
//! limits. Particles: silica, r = 0.27 um (Table 1), approach 0.1 m/s, so delta/r ~ 1e-4 and
//! the lever-arm correction r - delta/2 is negligible at the tolerances below.

#![allow(clippy::needless_range_loop)] // component loops mirror the formulas

mod common;
use common::*;
use dem::{ContactParams, DemSolver, Particles};

const V: f64 = 0.1;

fn wall_shot(contact: ContactParams, dt: f64, vx: f64, vy: f64) -> DemSolver {
    let mut p = Particles::default();
    // Gap 2e-11 m above the wall at y = 0, moving down.
    p.push_moving(R, RHO, [2e-6, R + 2e-11, 2e-6], [vx, -vy, 0.0], [0.0; 3]);
    DemSolver::new(collision_params(contact, dt, true), p).unwrap()
}

/// Test 1: two identical spheres, elastic, head on at +-V. Linear law: contact duration
/// pi sqrt(m*/kn) (m* = m/2), peak overlap 2V sqrt(m*/kn), speeds unchanged. dt = t_c/1000:
/// counting whole steps gives a duration error below 2 dt = 0.2 %, tolerance 0.3 %; Verlet's
/// energy error is O((w dt)^2) ~ 1e-5, tolerance 1e-4 on speed and 1e-3 on peak overlap.
#[test]
fn test1_elastic_normal_impact_two_spheres() {
    let m_eff = 0.5 * mass(R);
    let c = ContactParams::default();
    let tc = contact_duration(c.normal_stiffness, m_eff, 1.0);
    let dt = tc / 1000.0;
    let gap = 2e-11;
    let p = pair(
        [2e-6 - R - gap / 2.0, 2e-6, 2e-6],
        [V, 0.0, 0.0],
        [2e-6 + R + gap / 2.0, 2e-6, 2e-6],
        [-V, 0.0, 0.0],
    );
    let mut s = DemSolver::new(collision_params(c, dt, false), p).unwrap();
    let mut peak = 0.0f64;
    let mut steps = 0;
    let mut started = false;
    for _ in 0..5000 {
        s.step();
        let ov = s.diagnostics().max_overlap;
        peak = peak.max(ov);
        if ov > 0.0 {
            started = true;
            steps += 1;
        } else if started {
            break;
        }
    }
    let duration = steps as f64 * dt;
    let peak_exact = 2.0 * V * (m_eff / c.normal_stiffness).sqrt();
    println!("test1: duration {duration:e} vs {tc:e}, peak {peak:e} vs {peak_exact:e}");
    assert!((duration / tc - 1.0).abs() < 3e-3);
    assert!((peak / peak_exact - 1.0).abs() < 1e-3);
    let v = &s.particles().velocity;
    assert!((v[0][0] + V).abs() < 1e-4 * V, "{:?}", v[0]);
    assert!((v[1][0] - V).abs() < 1e-4 * V);
}

/// Test 2: sphere on a rigid plane, elastic: m* = m, duration pi sqrt(m/kn), speed restored.
/// Tolerances as Test 1.
#[test]
fn test2_elastic_normal_impact_wall() {
    let c = ContactParams::default();
    let tc = contact_duration(c.normal_stiffness, mass(R), 1.0);
    let dt = tc / 1000.0;
    let mut s = wall_shot(c, dt, 0.0, V);
    let steps = run_through_contact(&mut s, 5000);
    let duration = steps as f64 * dt;
    println!("test2: duration {duration:e} vs {tc:e}");
    assert!((duration / tc - 1.0).abs() < 3e-3);
    let v = s.particles().velocity[0];
    assert!((v[1] - V).abs() < 1e-4 * V, "{v:?}");
}

fn measured_restitution(e: f64, dt_over_tc: f64) -> f64 {
    let c = ContactParams {
        normal_restitution: e,
        ..ContactParams::default()
    };
    let tc = contact_duration(c.normal_stiffness, mass(R), e);
    let mut s = wall_shot(c, tc * dt_over_tc, 0.0, V);
    run_through_contact(&mut s, 10_000);
    s.particles().velocity[0][1] / V
}

/// Test 3: normal impact on a plane for e_n = 0.1 ... 1: the rebound/impact speed ratio equals
/// e_n (analytic for the linear dashpot with beta(e_n)), at dt = t_c/1000 (measured below:
/// largest error 2e-6), tolerance 1e-5. Second order (predicted full-step velocity in the
/// dashpot): the error drops 4x when dt halves, checked at e_n = 0.3 (ratio < 0.35).
#[test]
fn test3_normal_impact_wall_restitution() {
    for e in [0.1, 0.3, 0.5, 0.7, 0.9, 1.0] {
        let got = measured_restitution(e, 1e-3);
        println!(
            "test3: e_n = {e}: measured {got:.6} (error {:.2e})",
            got - e
        );
        assert!((got - e).abs() < 1e-5, "e_n = {e}: measured {got}");
    }
    let e1 = (measured_restitution(0.3, 2e-3) - 0.3).abs();
    let e2 = (measured_restitution(0.3, 1e-3) - 0.3).abs();
    println!("test3: convergence e_n = 0.3: error {e1:.3e} at t_c/500, {e2:.3e} at t_c/1000");
    assert!(e2 < 0.35 * e1, "not second order: {e1} -> {e2}");
}

/// The paper's dt = 1e-10 s is coarse for 0.54 um silica on a wall (10 steps per contact).
/// At the paper's e_n = 1 the rebound speed is kept to 0.21 % (measured), at e_n = 0.5 to
/// 1.5 % (measured 0.5074; with the plain half-step velocity in the dashpot it was 0.561).
/// Tolerance 0.5 % and 2 %: the second-order error ~ (w dt)^2 / 4 ~ 2.5 % at 10 steps per
/// contact bounds both.
#[test]
fn paper_time_step_restitution() {
    for (e, lo, hi) in [(1.0, 0.995, 1.005), (0.5, 0.49, 0.51)] {
        let c = ContactParams {
            normal_restitution: e,
            ..ContactParams::default()
        };
        let mut s = wall_shot(c, 1e-10, 0.0, V);
        let rep = s.stability();
        run_through_contact(&mut s, 1000);
        let got = s.particles().velocity[0][1] / V;
        println!(
            "paper dt: e_n = {e}: measured {got:.4}, {:.1} steps per contact",
            rep.steps_per_contact
        );
        assert!(got > lo && got < hi, "e_n = {e}: {got}");
    }
}

/// Normalised incident and rebound quantities of an oblique wall impact (Thornton's psi):
/// psi1 = 2 v_t0 / (mu (1+e) v_n0), psi2 = 2 v_cp / (mu (1+e) v_n0) with v_cp the tangential
/// velocity of the contact point after impact; spin Omega = w_z R / v_n0 ... returned raw.
fn oblique_wall(c: ContactParams, vt0: f64, vn0: f64) -> (f64, f64, f64) {
    let tc = contact_duration(c.normal_stiffness, mass(R), c.normal_restitution);
    let mut s = wall_shot(c, tc / 1000.0, vt0, vn0);
    run_through_contact(&mut s, 10_000);
    let p = s.particles();
    let (v, w) = (p.velocity[0], p.angular_velocity[0]);
    // Contact point at -R y: v_cp = v_x + w_z R.
    (v[0], w[2], v[0] + w[2] * R)
}

/// Tests 4 and 5 (oblique impact on a plane), elastic (e_n = e_t = 1), kt/kn = 2/7 so the
/// tangential (stick) and normal oscillators have the same frequency (m_t = 2m/7):
/// * stick for psi1 <= 3.5 (mu kn / kt * 2/(1+e) ... = v_t0/v_n0 <= 3.5 mu): the contact-point
///   velocity reverses exactly, psi2 = -psi1, and v_x = 3/7 v_t0, w_z R = -10/7 v_t0;
/// * gross sliding for psi1 >= 7: psi2 = psi1 - 7 and w_z R = -(5/2) mu (1+e) v_n0.
///
/// Test 4 varies the angle at constant speed, test 5 the tangential speed at constant normal
/// speed; both sample the same normalised curve. Measured errors are below 1e-4 relative;
/// tolerance 2e-3 of psi1 (and of the spin), the size of the O(w dt) ~ 3e-3 first-order terms.
#[test]
fn test4_test5_oblique_wall_impact() {
    let c = ContactParams {
        tangential_stiffness: 2000.0 * 2.0 / 7.0,
        normal_restitution: 1.0,
        tangential_restitution: 1.0,
        friction: 0.1,
        ..ContactParams::default()
    };
    let mu = c.friction;
    let norm = |vn0: f64| 2.0 / (mu * 2.0 * vn0);
    // Test 4: constant speed V, incident angles (deg from the normal).
    let mut cases = vec![];
    for ang in [2.0f64, 5.0, 10.0, 19.0, 40.0, 60.0] {
        let a = ang.to_radians();
        cases.push((V * a.sin(), V * a.cos()));
    }
    // Test 5: constant normal speed V, tangential speeds.
    for k in [0.05, 0.2, 0.3, 0.5, 0.8, 1.5] {
        cases.push((k * V, V));
    }
    for (vt0, vn0) in cases {
        let (vx, wz, vcp) = oblique_wall(c, vt0, vn0);
        let psi1 = vt0 * norm(vn0);
        let psi2 = vcp * norm(vn0);
        println!(
            "oblique wall: psi1 {psi1:7.3} psi2 {psi2:8.4} w_z R/v_n0 {:8.5}",
            wz * R / vn0
        );
        if psi1 <= 3.5 {
            assert!(
                (psi2 + psi1).abs() < 2e-3 * psi1,
                "stick psi1 {psi1}: psi2 {psi2}"
            );
            assert!((vx / vt0 - 3.0 / 7.0).abs() < 2e-3);
            assert!((wz * R / vt0 + 10.0 / 7.0).abs() < 2e-3 * 10.0 / 7.0);
        } else if psi1 >= 7.0 {
            assert!(
                (psi2 - (psi1 - 7.0)).abs() < 2e-3 * psi1,
                "slide psi1 {psi1}: {psi2}"
            );
            let spin = -2.5 * mu * 2.0 * vn0;
            assert!((wz * R / spin - 1.0).abs() < 2e-3);
        } else {
            // Transition (stick-slip): between full reversal and the sliding line.
            assert!(
                psi2 > -psi1 && psi2 < psi1 - 7.0 + 3.5,
                "psi1 {psi1}: {psi2}"
            );
        }
    }
}

/// How e_t enters: with kt/kn = 2/7 and e_t = e_n, the sticking tangential oscillator is
/// identical to the normal one, so the contact-point velocity reverses with ratio e_t when the
/// contact ends: psi2 = -e_t psi1. Stick needs (2/7) v_t0/v_n0 <= mu, i.e. v_t0 <= 0.35 v_n0.
/// Measured within 2e-4; tolerance 2e-3 (first-order dashpot at dt = t_c/1000).
#[test]
fn tangential_restitution_in_stick() {
    for e in [0.5, 0.8] {
        let c = ContactParams {
            tangential_stiffness: 2000.0 * 2.0 / 7.0,
            normal_restitution: e,
            tangential_restitution: e,
            friction: 0.1,
            ..ContactParams::default()
        };
        let vt0 = 0.2 * V;
        let (_, _, vcp) = oblique_wall(c, vt0, V);
        println!("e_t = {e}: v_cp/v_t0 = {:.5}", vcp / vt0);
        assert!((vcp / vt0 + e).abs() < 2e-3 * e);
    }
}

/// Test 7 (two identical spheres, oblique, sliding throughout): each sphere's tangential
/// velocity changes by mu J_n / m and spin by mu J_n R / I, with J_n = m* (1+e) v_rel
/// (measured: 2.4e-3 of the change in v_t, 4e-4 in spin; tolerance 5e-3 / 2e-3, first-order
/// terms at dt = t_c/1000 and the brief elastic build-up of the tangential spring). Linear
/// and angular momentum are conserved to roundoff (equal and opposite forces, lever arms to
/// the common contact point); tolerance 1e-12 relative.
#[test]
fn test7_oblique_two_spheres() {
    let c = ContactParams {
        tangential_stiffness: 2000.0 * 2.0 / 7.0,
        normal_restitution: 1.0,
        tangential_restitution: 1.0,
        friction: 0.1,
        ..ContactParams::default()
    };
    let m = mass(R);
    let tc = contact_duration(c.normal_stiffness, 0.5 * m, 1.0);
    let gap = 2e-11;
    let (vn, vt) = (V, 2.0 * V); // tangential >> 3.5 mu (1+e) v_n / ... -> sliding throughout
    let p = pair(
        [2e-6 - R - gap / 2.0, 2e-6, 2e-6],
        [vn / 2.0, vt / 2.0, 0.0],
        [2e-6 + R + gap / 2.0, 2e-6, 2e-6],
        [-vn / 2.0, -vt / 2.0, 0.0],
    );
    let mut s = DemSolver::new(collision_params(c, tc / 1000.0, false), p).unwrap();
    let ang = |s: &DemSolver| {
        let p = s.particles();
        let mut l = [0.0; 3];
        for i in 0..2 {
            let mi = p.mass(i);
            let (x, v, w) = (p.position[i], p.velocity[i], p.angular_velocity[i]);
            let c = dem::vec3::cross(x, dem::vec3::scale(v, mi));
            for k in 0..3 {
                l[k] += c[k] + p.inertia(i) * w[k];
            }
        }
        l
    };
    let l0 = ang(&s);
    run_through_contact(&mut s, 10_000);
    let l1 = ang(&s);
    let p = s.particles();
    let jn = 0.5 * m * 2.0 * vn;
    let dvt = c.friction * jn / m;
    let dw = c.friction * jn * R / p.inertia(0);
    println!(
        "test7: v_t {:e} (expect {:e}), w_z {:e} (expect {:e})",
        p.velocity[0][1],
        vt / 2.0 - dvt,
        p.angular_velocity[0][2],
        -dw
    );
    assert!((p.velocity[0][1] - (vt / 2.0 - dvt)).abs() < 5e-3 * dvt);
    assert!((p.angular_velocity[0][2] + dw).abs() < 2e-3 * dw);
    assert!((p.angular_velocity[1][2] + dw).abs() < 2e-3 * dw);
    let mom = s.diagnostics().momentum;
    for k in 0..3 {
        assert!(mom[k].abs() < 1e-12 * m * V, "momentum {mom:?}");
    }
    let lscale = m * V * 2e-6;
    for k in 0..3 {
        assert!(
            (l1[k] - l0[k]).abs() < 1e-12 * lscale,
            "angular momentum {l0:?} -> {l1:?}"
        );
    }
}
