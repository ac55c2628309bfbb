//! What a particle transmits to a wall: pressed onto the bottom wall, which moves in x, and
//! held back by a steady load X along −x below the Coulomb limit, the particle comes to
//! move with the wall, and then by its force balance the wall carries exactly −X in x and
//! the pressing load in y, whatever the contact law's springs and dashpots. The coupler
//! adds that, per wall area, to the fluid's wall shear stress; the particle stress counts
//! the wall force's virial.

mod common;

use common::{R, RHO, collision_params};
use dem::{ContactParams, DemSolver, Particles};

#[test]
fn a_particle_held_on_a_moving_wall_transmits_its_load() {
    // Some normal damping, so that any bounce dies away.
    let contact = ContactParams {
        normal_restitution: 0.5,
        ..ContactParams::default()
    };
    let mut params = collision_params(contact, 1e-10, true);
    let u_wall = 0.05;
    params.wall_velocity = [u_wall, -u_wall];
    // Pressed with F_n; held back with X = F_n mu / 2, below the Coulomb limit mu F_n.
    let f_n = 1e-9;
    let x_load = 0.5 * contact.friction * f_n;
    let mut p = Particles::default();
    // Resting at the overlap the pressing load holds against the normal spring.
    let overlap = f_n / contact.normal_stiffness;
    p.push_moving(
        R,
        RHO,
        [2e-6, R - overlap, 2e-6],
        [u_wall, 0.0, 0.0],
        [0.0; 3],
    );
    let mut s = DemSolver::new(params, p).unwrap();
    // The torque that balances the friction's about the centre (arm: the centre to the
    // contact point, r - overlap/2), so that the particle slides with the wall without
    // spinning up.
    let arm = R - 0.5 * overlap;
    s.set_external_load(&[[-x_load, -f_n, 0.0]], &[[0.0, 0.0, -x_load * arm]]);
    // Let the start-up transient (the tangential spring and the rolling) die away: the
    // damped contact periods are ~1e-9 s; 2e5 steps are 2e-5 s.
    s.advance(200_000);
    let before = s.diagnostics().wall_impulse;
    let _ = s.take_mean_pair_virial_xy();
    let steps = 20_000;
    s.advance(steps);
    let after = s.diagnostics().wall_impulse;
    // The wall as the contact's other member, at the foot of the particle's normal: the
    // symmetric virial ½ d_y F_x with d_y the centre's height and F_x = X the wall's
    // force on the particle, which enters the interparticle stress like a pair's.
    let virial = s.take_mean_pair_virial_xy();
    let want = 0.5 * s.particles().position[0][1] * x_load;
    assert!(
        (virial / want - 1.0).abs() < 1e-6,
        "wall virial {virial:e} vs {want:e}"
    );
    let span = steps as f64 * 1e-10;
    let mean = |k: usize| (after[0][k] - before[0][k]) / span;
    assert!(
        (mean(0) + x_load).abs() < 1e-6 * x_load,
        "x: {} vs {}",
        mean(0),
        -x_load
    );
    assert!(
        (mean(1) + f_n).abs() < 1e-6 * f_n,
        "y: {} vs {}",
        mean(1),
        -f_n
    );
    assert_eq!(after[1], [0.0; 3], "the top wall is untouched");
    let v = s.particles().velocity[0];
    assert!(
        (v[0] - u_wall).abs() < 1e-6 * u_wall,
        "moves with the wall: {v:?}"
    );
}
