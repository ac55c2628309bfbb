//! Energy conservation at e_n = 1 over many collisions, dissipation with damping and friction,
//! exact momentum, and exact integration of a constant external load.

#![allow(clippy::needless_range_loop)] // component loops mirror the formulas

mod common;
use common::*;
use dem::arrangement::{Amount, Region, random};
use dem::{ContactParams, DemParams, DemSolver, DlvoParams};

fn gas(contact: ContactParams, dlvo: Option<DlvoParams>, dt: f64) -> DemSolver {
    let domain = [3e-6, 3e-6, 3e-6];
    let mut p = random(
        &Region::new(domain, false),
        R,
        RHO,
        Amount::VolumeFraction(0.25),
        11,
    )
    .unwrap();
    // Random velocities of ~10 m/s (seeded): many collisions in a short run.
    let mut rng = dem::rng::Rng::new(5);
    for v in p.velocity.iter_mut() {
        *v = [
            rng.uniform(-10.0, 10.0),
            rng.uniform(-10.0, 10.0),
            rng.uniform(-10.0, 10.0),
        ];
    }
    let params = DemParams {
        domain,
        y_walls: false,
        dt,
        contact,
        dlvo,
        ..DemParams::default()
    };
    DemSolver::new(params, p).unwrap()
}

fn total_energy(s: &DemSolver) -> f64 {
    let d = s.diagnostics();
    d.kinetic_energy_translational + d.kinetic_energy_rotational + d.contact_energy + d.dlvo_energy
}

/// e_n = 1, frictionless, DLVO off: ~ 100 particles at phi = 0.25 with 10 m/s velocities for
/// 2e-7 s (hundreds of collisions, counted). Velocity Verlet is symplectic: the total energy
/// (kinetic + spring) has no drift, only an O((w dt)^2) bounded oscillation. At dt = 2e-11 s
/// (t_c / 36) the measured largest relative deviation is 2.8e-4 (in-contact oscillation, no
/// drift); tolerance 1e-3. (A tangential-history bug once showed up here as 3.5 %.)
/// Momentum is conserved to roundoff (1e-12 of sum m |v|).
#[test]
fn energy_conserved_elastic_gas() {
    let c = ContactParams {
        normal_restitution: 1.0,
        friction: 0.0,
        ..ContactParams::default()
    };
    let mut s = gas(c, None, 2e-11);
    let e0 = total_energy(&s);
    let p0 = s.diagnostics().momentum;
    let pscale: f64 = (0..s.particles().len())
        .map(|i| s.particles().mass(i) * dem::vec3::norm(s.particles().velocity[i]))
        .sum();
    let mut worst = 0.0f64;
    let mut collisions = 0usize;
    let mut prev = 0;
    for step in 0..10_000 {
        s.step();
        let d = s.diagnostics();
        // Lower bound on collision starts: increases of the overlapping-pair count.
        collisions += d.overlap_count.saturating_sub(prev);
        prev = d.overlap_count;
        if step % 10 == 0 {
            worst = worst.max((total_energy(&s) / e0 - 1.0).abs());
        }
    }
    let p1 = s.diagnostics().momentum;
    println!(
        "elastic gas: N = {}, >= {collisions} collision starts sampled, max |dE/E| = {worst:.3e}",
        s.particles().len()
    );
    assert!(collisions > 300, "too few collisions: {collisions}");
    assert!(worst < 1e-3);
    for k in 0..3 {
        assert!((p1[k] - p0[k]).abs() < 1e-12 * pscale);
    }
}

/// The elastic, frictionless gas with DLVO on (water, A = 1.42e-20 J, zeta -30 mV, so vdW
/// matters), its DLVO forces evaluated every `every` steps: the worst relative energy error,
/// sampled every `sample` steps (whole intervals), 50 times.
fn dlvo_gas_energy_error(every: u32, sample: usize) -> f64 {
    let c = ContactParams {
        normal_restitution: 1.0,
        friction: 0.0,
        ..ContactParams::default()
    };
    let dlvo = DlvoParams {
        hamaker: 1.42e-20,
        zeta_potential: -0.03,
        relative_permittivity: 78.4,
        ..DlvoParams::default()
    };
    let s = gas(c, Some(dlvo), 2e-11);
    let mut params = s.params().clone();
    params.dlvo_every = dem::DlvoInterval::Steps(every);
    let mut s = DemSolver::new(params, s.particles().clone()).unwrap();
    assert_eq!(s.dlvo_every(), every);
    let e0 = total_energy(&s);
    let mut worst = 0.0f64;
    for _ in 0..50 {
        s.advance(sample);
        worst = worst.max((total_energy(&s) / e0 - 1.0).abs());
    }
    println!(
        "gas with DLVO every {every} step(s): max |dE/E| = {worst:.3e}, DLVO energy now {:e} J",
        s.diagnostics().dlvo_energy
    );
    worst
}

/// The gas with DLVO on (conservative with the clamp), friction 0. The force truncation at
/// the cutoff (tolerance 1e-3 of the force at the clamp) is a negligible energy jump at these
/// speeds; measured 2.9e-4, tolerance 1e-3.
#[test]
fn energy_conserved_with_dlvo() {
    assert!(dlvo_gas_energy_error(1, 100) < 1e-3);
}

/// The same gas with the DLVO forces evaluated every 8 steps, as the impulse of the interval
/// (multiple time stepping; 8 dt is a ninth of the contact period at this step): symplectic
/// too, so no drift; sampled at the ends of intervals. Measured 3.1e-4 (every step: 2.9e-4);
/// tolerance 1e-3.
#[test]
fn energy_conserved_with_dlvo_evaluated_every_8_steps() {
    assert!(dlvo_gas_energy_error(8, 96) < 1e-3);
}

/// Two spheres attracted from rest by van der Waals (water, pH 1.1, the force × 1e4 so that
/// they meet within 1e-6 s) gain the kinetic energy their DLVO energy loses: at the first
/// step with a gap below 20 nm, (1/2) m_red v² against V(h0) − V(h). Measured 1.5e-5 with
/// the forces at every step and 2.5e-4 every 4, 16 times as much: the impulse form is second
/// order in its interval, as velocity Verlet in its step. Asserted: below 5e-5 and 5e-4,
/// their ratio 8–32, and the two arrive on the same step within 1 %.
#[test]
fn an_attracted_pair_gains_the_dlvo_energy_with_the_forces_every_4_steps() {
    let dlvo = DlvoParams {
        hamaker: 1.42e-20,
        zeta_potential: -0.01,
        ionic_strength: 0.079,
        relative_permittivity: 78.4,
        force_scale: 1e4,
        ..DlvoParams::default()
    };
    let model = dem::Dlvo::new(&dlvo);
    let (h0, r) = (100e-9, R);
    let (mut arrival, mut error) = (Vec::new(), Vec::new());
    for every in [1, 4] {
        let mut p = dem::Particles::default();
        let c = 2e-6;
        p.push(r, RHO, [c - r - 0.5 * h0, c, c]);
        p.push(r, RHO, [c + r + 0.5 * h0, c, c]);
        let params = DemParams {
            domain: [4e-6, 4e-6, 4e-6],
            y_walls: false,
            dlvo: Some(dlvo),
            dlvo_every: dem::DlvoInterval::Steps(every),
            ..DemParams::default()
        };
        let mut s = DemSolver::new(params, p).unwrap();
        let m_red = 0.5 * s.particles().mass(0);
        let r_red = 0.5 * r;
        let gap = |s: &DemSolver| {
            let x = &s.particles().position;
            x[1][0] - x[0][0] - 2.0 * r
        };
        let mut steps = 0;
        while gap(&s) > 20e-9 {
            s.advance(every as usize);
            steps += every;
            assert!(steps < 200_000, "the pair never met");
        }
        let v = s.particles().velocity[1][0] - s.particles().velocity[0][0];
        let kinetic = 0.5 * m_red * v * v;
        let released = model.energy(h0, r_red) - model.energy(gap(&s), r_red);
        println!("every {every}: {steps} steps, kinetic {kinetic:e} J, released {released:e} J");
        error.push((kinetic / released - 1.0).abs());
        arrival.push(steps as f64);
    }
    assert!(error[0] < 5e-5 && error[1] < 5e-4, "{error:?}");
    assert!((8.0..32.0).contains(&(error[1] / error[0])), "{error:?}");
    assert!((arrival[1] / arrival[0] - 1.0).abs() < 0.01, "{arrival:?}");
}

/// With e_n < 1, e_t < 1 and friction the energy never exceeds its initial value (checked at
/// 50 samples, allowing the O((w dt)^2) Verlet oscillation of 1e-3) and ends clearly lower.
/// (Not checked sample to sample: the tangential spring stores and returns energy, and after a
/// Coulomb reset its stored energy includes the dashpot share, as in LAMMPS.)
#[test]
fn dissipation_with_damping_and_friction() {
    let c = ContactParams {
        normal_restitution: 0.7,
        tangential_stiffness: 500.0,
        ..ContactParams::default()
    };
    let mut s = gas(c, None, 2e-11);
    let e0 = total_energy(&s);
    let mut prev = e0;
    for _ in 0..50 {
        s.advance(100);
        prev = total_energy(&s);
        assert!(prev <= e0 * (1.0 + 1e-3), "energy rose: {e0} -> {prev}");
    }
    println!("damped gas: E/E0 = {:.4}", prev / e0);
    assert!(prev < 0.9 * e0);
    assert!(s.diagnostics().kinetic_energy_rotational > 0.0);
}

/// Constant external force and torque on a free sphere: velocity Verlet integrates constant
/// acceleration exactly: x = x0 + F t^2 / (2m), w = T t / I (tolerance 1e-12 relative:
/// roundoff over 1000 steps).
#[test]
fn external_load_held_over_substeps() {
    let mut p = dem::Particles::default();
    p.push(R, RHO, [1e-6, 1e-6, 1e-6]);
    let params = DemParams {
        y_walls: false,
        dlvo: None,
        ..DemParams::default()
    };
    let mut s = DemSolver::new(params, p).unwrap();
    let f = [1e-12, -2e-12, 0.5e-12];
    let t = [0.0, 0.0, 1e-19];
    s.set_external_load(&[f], &[t]);
    s.advance(1000);
    let time = s.time();
    let m = s.particles().mass(0);
    let inertia = s.particles().inertia(0);
    for k in 0..3 {
        let want = 1e-6 + 0.5 * f[k] / m * time * time;
        let got = s.particles().position[0][k];
        assert!((got - want).abs() < 1e-12 * 1e-6, "x[{k}] {got} vs {want}");
        let vw = f[k] / m * time;
        assert!((s.particles().velocity[0][k] - vw).abs() < 1e-12 * vw.abs().max(1e-30));
    }
    let w = s.particles().angular_velocity[0][2];
    assert!((w / (t[2] / inertia * time) - 1.0).abs() < 1e-12);
}
