//! Contract tests: determinism, advance(n) = n steps, timers, periodic wrap, wall shear, and
//! the external-load length check.

use dem::arrangement::{Amount, Region, random};
use dem::{DemParams, DemSolver};

fn sheared(seed: u64) -> DemSolver {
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
