//! A sphere in plane Couette flow (the dilute-viscosity check of the lattice Boltzmann
//! solver on its own): held at mid-gap, rotating at the torque-free rate -γ̇/2, a = 4.32 dx
//! as in the paper (Table 1), φ = 0.0103 in a 4 µm box (D/L = 0.27).
//!
//! Reference: Einstein's η_r - 1 = 2.5 φ, from the wall stress (momentum exchange), to 10 %
//! (measured −6.3 %: the finite resolution of the partially saturated cells, and the walls).
//! The torque at -γ̇/2 must vanish: below 2 % of 4 π μ a³ γ̇ (measured 0.7 %).

use lbm::{LbmParams, LbmSolver, Particle};
use std::f64::consts::PI;

#[test]
fn sphere_in_shear_raises_the_wall_stress_by_einstein() {
    let n = 32;
    let l = 4e-6;
    let (mu, rho, rate) = (21e-3, 1113.0, 1e5);
    let dx = l / n as f64;
    let p = LbmParams {
        size: [l; 3],
        cells: [n; 3],
        walls: true,
        wall_velocity: [-0.5 * rate * l, 0.5 * rate * l],
        density: rho,
        viscosity: mu,
        body_force: [0.0; 3],
        dt: (1.0 / 6.0) * dx * dx * rho / mu,
    };
    let mut s = LbmSolver::new(&p).unwrap();
    let a = 0.54e-6;
    s.set_particles(&[Particle {
        position: [0.5 * l; 3],
        velocity: [0.0; 3],
        angular_velocity: [0.0, 0.0, -0.5 * rate],
        radius: a,
    }]);
    for _ in 0..1000 {
        s.step();
    }
    s.reset_sums();
    for _ in 0..100 {
        s.step();
    }
    let phi = 4.0 / 3.0 * PI * a.powi(3) / l.powi(3);
    let tw = s.wall_shear_stress();
    let excess = 0.5 * (tw[0] + tw[1]) / (mu * rate) - 1.0;
    let torque = s.loads()[0].torque[2] / (4.0 * PI * mu * a.powi(3) * rate);
    println!(
        "a/dx = {:.2}, phi = {phi:.4}: (eta_r - 1) / (2.5 phi) = {:.4}, torque / (4 pi mu a^3 rate) = {torque:.2e}",
        a / dx,
        excess / (2.5 * phi)
    );
    assert!((excess / (2.5 * phi) - 1.0).abs() < 0.10, "{excess}");
    assert!(torque.abs() < 0.02, "{torque}");
}
