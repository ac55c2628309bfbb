//! Contract tests: determinism, advance(n) = n steps, a checkpoint restored bitwise, timers,
//! periodic wrap, wall shear, the external-load length check, non-finite state located.

use dem::arrangement::{Amount, Region, random};
use dem::{DemParams, DemSolver};

fn sheared(seed: u64) -> DemSolver {
    sheared_with(seed, dem::ContactParams::default(), None)
}

fn sheared_with(
    seed: u64,
    contact: dem::ContactParams,
    lubrication: Option<dem::LubricationParams>,
) -> DemSolver {
    let domain = [3e-6, 3e-6, 3e-6];
    let mut p = random(
        &Region::new(domain, true),
        0.27e-6,
        2500.0,
        Amount::VolumeFraction(0.3),
        seed,
    )
    .unwrap();
    let mut rng = dem::rng::Rng::new(seed + 1);
    for v in p.velocity.iter_mut() {
        *v = [
            rng.uniform(-2.0, 2.0),
            rng.uniform(-2.0, 2.0),
            rng.uniform(-2.0, 2.0),
        ];
    }
    let mut params = DemParams {
        domain,
        contact,
        lubrication,
        ..DemParams::default()
    };
    params.wall_velocity = params.couette_wall_velocity(1e5);
    DemSolver::new(params, p).unwrap()
}

/// Same input, same output bit for bit; advance(n) equals n calls of step().
#[test]
fn deterministic_and_advance_equals_steps() {
    let mut a = sheared(3);
    let mut b = sheared(3);
    a.advance(2000);
    for _ in 0..2000 {
        b.step();
    }
    assert_eq!(a.particles(), b.particles());
    assert_eq!(a.diagnostics(), b.diagnostics());
    assert_eq!(a.time(), 2000.0 * 1e-10);
}

/// Timers accumulate per stage and count steps; positions stay wrapped in [0, L) in x and z.
#[test]
fn timers_and_wrap() {
    let mut s = sheared(4);
    s.advance(500);
    let t = s.timers();
    assert_eq!(t.steps, 500);
    assert!(t.neighbour > std::time::Duration::ZERO);
    assert!(t.contacts > std::time::Duration::ZERO);
    assert!(t.dlvo > std::time::Duration::ZERO);
    assert!(t.integration > std::time::Duration::ZERO);
    assert_eq!(t.drag, std::time::Duration::ZERO); // drag closure off
    let l = s.params().domain;
    for x in &s.particles().position {
        assert!((0.0..l[0]).contains(&x[0]) && (0.0..l[2]).contains(&x[2]));
        assert!(x[1] > 0.0 && x[1] < l[1]);
    }
    s.reset_timers();
    assert_eq!(s.timers().steps, 0);
}

/// A particle resting on the moving bottom wall with friction is dragged along -x: the wall
/// force on wall 0 has a +x component (the particle resists), and the impulse accumulates.
#[test]
fn moving_wall_drags_particle() {
    let mut p = dem::Particles::default();
    let r = 0.27e-6;
    p.push(r, 2500.0, [1e-6, r - 2e-10, 1e-6]);
    let mut params = DemParams {
        domain: [3e-6, 3e-6, 3e-6],
        dlvo: None,
        contact: dem::ContactParams {
            tangential_stiffness: 500.0,
            ..Default::default()
        },
        ..DemParams::default()
    };
    params.wall_velocity = [-0.01, 0.01];
    let mut s = DemSolver::new(params, p).unwrap();
    s.advance(5);
    let d = s.diagnostics();
    assert!(s.particles().velocity[0][0] < 0.0);
    assert!(d.wall_force[0][0] > 0.0 && d.wall_impulse[0][0] > 0.0);
}

#[test]
#[should_panic(expected = "set_external_load")]
fn external_load_length_checked() {
    let mut s = sheared(5);
    s.set_external_load(&[[0.0; 3]], &[[0.0; 3]]);
}

/// A non-finite hydrodynamic load is found and named as such (the coupled run stops on
/// it within the step); a healthy state has none.
#[test]
fn non_finite_state_is_located() {
    let mut s = sheared(5);
    s.advance(10);
    assert_eq!(s.first_non_finite(), None);
    let n = s.particles().len();
    let mut f = vec![[0.0; 3]; n];
    f[3][1] = f64::NAN;
    s.set_external_load(&f, &vec![[0.0; 3]; n]);
    s.advance(1);
    let msg = s.first_non_finite().expect("the NaN is found");
    assert!(
        msg.starts_with("particle 3 (index 3)") && msg.contains("external (hydrodynamic) load"),
        "{msg}"
    );
}

/// What a solver of the checkpoint test has on beyond the plain contact law.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Extra {
    None,
    /// The parallel scheme's lag correction.
    Lag,
    /// The serial scheme's drag response.
    DragResponse,
    /// Rolling and twisting resistance (their displacements carried per pair).
    Rolling,
    /// The lubrication correction (its kept pair coefficients carried).
    Lubrication,
}

/// Macro steps of 10 sub-steps with a new external load each (as in a coupled run;
/// through [`DemSolver::set_lagged_load`] when a load correction is on).
fn macro_steps(s: &mut DemSolver, from: usize, count: usize, extra: Extra) {
    let n = s.particles().len();
    for m in from..from + count {
        let f: Vec<[f64; 3]> = (0..n)
            .map(|i| [1e-12 * ((i + m) % 7) as f64, -1e-12, 0.0])
            .collect();
        let t = vec![[0.0, 0.0, 1e-19 * m as f64]; n];
        if matches!(extra, Extra::Lag | Extra::DragResponse) {
            s.set_lagged_load(&f, &t);
        } else {
            s.set_external_load(&f, &t);
        }
        s.advance(10);
    }
}

/// A dense sheared slurry with `extra` on.
fn solver(extra: Extra) -> DemSolver {
    let contact = if extra == Extra::Rolling {
        dem::ContactParams {
            rolling_stiffness: 1.0,
            rolling_friction: 0.1,
            twisting_stiffness: 0.5,
            twisting_friction: 0.05,
            ..Default::default()
        }
    } else {
        dem::ContactParams::default()
    };
    // Ethylene glycol on Table 1's grid, the default gaps and gap tolerance.
    let lubrication = (extra == Extra::Lubrication).then_some(dem::LubricationParams {
        viscosity: 21e-3,
        normal_activation_gap: 0.25e-6,
        normal_offset: 0.125e-6 * 0.45,
        pair_normal_offset: 0.125e-6 * 0.25,
        tangential_activation_gap: 62.5e-9,
        min_gap: 15e-9,
        gap_tolerance: 1e-3,
    });
    let mut s = sheared_with(5, contact, lubrication);
    match extra {
        Extra::Lag => s.enable_lag_correction(3.0, 21e-3),
        Extra::DragResponse => s.enable_drag_response(1.0, 21e-3),
        _ => {}
    }
    s
}

/// Stopping after 30 macro steps, saving, restoring into a fresh solver and going on gives
/// bitwise the state of the uninterrupted solver: a dense sheared slurry with DLVO, so
/// contacts with tangential history, list rebuilds and wall contacts are all carried; with
/// a load correction on, its reference velocities; with rolling resistance, the pairs'
/// rolling and twisting displacements; with lubrication, its kept pair coefficients.
#[test]
fn restored_solver_continues_bitwise() {
    for extra in [
        Extra::None,
        Extra::Lag,
        Extra::DragResponse,
        Extra::Rolling,
        Extra::Lubrication,
    ] {
        restored_solver_continues_bitwise_with(extra);
    }
}

fn restored_solver_continues_bitwise_with(extra: Extra) {
    use slurry_kit::checkpoint::{StateReader, StateWriter};
    let mut a = solver(extra);
    macro_steps(&mut a, 0, 60, extra);
    let mut b = solver(extra);
    macro_steps(&mut b, 0, 30, extra);
    let dir = std::env::temp_dir().join(format!("dem-ckpt-{}-{extra:?}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let w = StateWriter::create(&dir, "dem", 30).unwrap();
    b.save_state(&w).unwrap();
    w.commit().unwrap();
    let mut c = solver(extra);
    c.restore_state(&StateReader::open(&dir, "dem", 30).unwrap())
        .unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    macro_steps(&mut c, 30, 30, extra);
    assert!(a.neighbour_list().builds() > 2, "the list was rebuilt");
    assert!(a.diagnostics().contact_count > 0, "there are contacts");
    // Bitwise: PartialEq on f64 would also accept -0.0 == 0.0.
    let bits = |v: &[[f64; 3]]| v.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
    let (pa, pc) = (a.particles(), c.particles());
    assert_eq!(bits(&pa.position), bits(&pc.position));
    assert_eq!(bits(&pa.velocity), bits(&pc.velocity));
    assert_eq!(bits(&pa.angular_velocity), bits(&pc.angular_velocity));
    assert_eq!(bits(a.forces()), bits(c.forces()));
    assert_eq!(a.diagnostics(), c.diagnostics());
    assert_eq!(
        a.take_mean_pair_virial_xy().to_bits(),
        c.take_mean_pair_virial_xy().to_bits()
    );
}

/// With the DLVO forces evaluated every 4 steps (an impulse of the interval), a solver saved
/// in the middle of an interval (step 150) and restored goes on bitwise: which steps carry
/// the impulse follows the step count, and the stored force holds it.
#[test]
fn restored_solver_continues_bitwise_between_dlvo_evaluations() {
    use slurry_kit::checkpoint::{StateReader, StateWriter};
    let make = || {
        let mut s = sheared(7);
        let mut params = s.params().clone();
        params.dlvo_every = dem::DlvoInterval::Steps(4);
        s = DemSolver::new(params, s.particles().clone()).unwrap();
        assert_eq!(s.dlvo_every(), 4);
        s
    };
    let mut a = make();
    a.advance(303);
    let mut b = make();
    b.advance(150);
    let dir = std::env::temp_dir().join(format!("dem-ckpt-{}-dlvo-every", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let w = StateWriter::create(&dir, "dem", 150).unwrap();
    b.save_state(&w).unwrap();
    w.commit().unwrap();
    let mut c = make();
    c.restore_state(&StateReader::open(&dir, "dem", 150).unwrap())
        .unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    c.advance(153);
    let bits = |v: &[[f64; 3]]| v.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
    let (pa, pc) = (a.particles(), c.particles());
    assert_eq!(bits(&pa.position), bits(&pc.position));
    assert_eq!(bits(&pa.velocity), bits(&pc.velocity));
    assert_eq!(bits(a.forces()), bits(c.forces()));
    assert_eq!(
        a.take_mean_pair_virial_xy().to_bits(),
        c.take_mean_pair_virial_xy().to_bits()
    );
}
