//! A restored lattice continues bitwise (the checkpoint of `fluid-lbm` holds the populations
//! and the step count only), with a particle in a sheared, body-forced box.

use lbm::{LbmParams, LbmSolver, Particle};

fn solver() -> LbmSolver {
    let dx = 0.125e-6;
    let p = LbmParams {
        size: [2e-6; 3],
        cells: [16; 3],
        walls: true,
        wall_velocity: [-0.1, 0.1],
        density: 1113.0,
        viscosity: 21e-3,
        body_force: [0.0, 0.0, 50.0],
        dt: (1.0 / 6.0) * dx * dx * 1113.0 / 21e-3,
    };
    let mut s = LbmSolver::new(&p).unwrap();
    s.set_particles(&[Particle {
        position: [0.9e-6, 1.1e-6, 1.0e-6],
        velocity: [0.01, -0.002, 0.0],
        angular_velocity: [0.0, 0.0, -3e4],
        radius: 0.27e-6,
    }]);
    s
}

#[test]
fn restored_lattice_continues_bitwise() {
    let mut a = solver();
    for _ in 0..60 {
        a.step();
    }
    let mut b = solver();
    for _ in 0..30 {
        b.step();
    }
    let (f, steps) = b.state();
    let mut c = solver();
    c.restore(f.to_vec(), steps).unwrap();
    for _ in 0..30 {
        c.step();
    }
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(a.state().0), bits(c.state().0));
    assert_eq!(a.state().1, c.state().1);
    assert_eq!(bits(&a.velocity(0)), bits(&c.velocity(0)));
}
