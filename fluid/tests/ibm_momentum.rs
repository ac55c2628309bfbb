//! Momentum balance of the IBM in a fully periodic box: the fluid's momentum change over a
//! step equals the body force plus the forcing, and the forcing equals minus the sum of the
//! particles' forcing loads, to round-off; with overlapping bands, a sphere across the
//! periodic boundary, translation and rotation.

use fluid::{FluidParams, FluidSolver, IbmParams, Kajishima2001Ibm, ViscousScheme, YBoundary};

mod common;

#[test]
fn total_forcing_equals_minus_sum_of_particle_forces() {
    let n = 20;
    let g = [0.3, -0.2, 0.1];
    let p = FluidParams {
        size: [1.0; 3],
        cells: [n; 3],
        y_boundary: YBoundary::Periodic,
        wall_velocity: [0.0; 2],
        density: 1.3,
        viscosity: 0.05,
        body_force: g,
        viscous: ViscousScheme::CrankNicolson,
        advection: true,
    };
    let mut s = FluidSolver::new(&p).unwrap();
    s.set_velocity(
        |x| 0.1 * (6.3 * x[1]).sin(),
        |x| 0.05 * (6.3 * x[2]).cos(),
        |x| 0.02 * (6.3 * x[0]).sin(),
    );
    s.project();
    let mut ibm = Kajishima2001Ibm::new(&p, 3, 0.16, IbmParams::default()).unwrap();
    {
        let sp = ibm.spheres_mut();
        // Across the periodic corner; two with overlapping bands.
        sp[0].position = [0.97, 0.02, 0.5];
        sp[1].position = [0.4, 0.5, 0.45];
        sp[2].position = [0.4, 0.5, 0.78];
        for (i, q) in sp.iter_mut().enumerate() {
            q.radius = 0.16 - 0.02 * i as f64;
            q.velocity = [0.05 * i as f64, -0.03, 0.02];
            q.angular_velocity = [0.5, -1.0 + i as f64, 0.7];
        }
    }
    let dv = s.grid().cell_volume();
    let rho = p.density;
    let mom = |s: &FluidSolver| [s.u(), s.v(), s.w()].map(|f| rho * dv * f.iter().sum::<f64>());
    let dt = 0.004;
    let mut worst: f64 = 0.0;
    let mut scale: f64 = 0.0;
    let mut roundoff: f64 = 0.0;
    for _ in 0..5 {
        let before = mom(&s);
        ibm.step(&mut s, dt).unwrap();
        let after = mom(&s);
        // Size of the summed terms, N: the round-off of the momentum sums is ~eps of it.
        let abs_sum: f64 = [s.u(), s.v(), s.w()]
            .iter()
            .map(|f| f.iter().map(|x| x.abs()).sum::<f64>())
            .sum();
        roundoff = roundoff.max(rho * dv * abs_sum / dt);
        for d in 0..3 {
            let fluid_rate = (after[d] - before[d]) / dt;
            let body = rho * g[d];
            let particles: f64 = ibm.loads().iter().map(|l| l.forcing_force[d]).sum();
            // d/dt (fluid momentum) = rho g V - sum_p F_forcing,p  (V = 1 m^3).
            worst = worst.max((fluid_rate - body + particles).abs());
            scale = scale.max(particles.abs());
        }
    }
    println!(
        "momentum balance residual {worst:.2e} N on a forcing of {scale:.2e} N (sum of |terms| {roundoff:.2e} N)"
    );
    assert!(scale > 1e-3);
    // Round-off: 24 000 values summed; 1e-13 of the sum of their magnitudes is ~500 eps.
    assert!(worst < 1e-13 * roundoff, "{worst:e}");
}
