//! Plane Poiseuille flow driven by a uniform body force between walls at rest.

mod common;

use common::{couette, max_abs, max_diff};
use fluid::{FluidSolver, ViscousScheme};

#[test]
fn parabolic_profile_is_the_discrete_steady_state() {
    // Body force g (m/s^2) in x, walls at rest. Continuous solution (e.g. White, Viscous Fluid
    // Flow, 3rd ed., eq. 3-34): u(y) = g y (h - y) / (2 nu).
    // The centred second difference is exact for a parabola, so the interior equations hold
    // exactly; the image-ghost wall closure u(-1) = -u(0) is exact only for linear profiles and
    // shifts the discrete solution by the constant c with 2c = -(u(-dy/2) + u(dy/2)) =
    // g dy^2 / (4 nu): the discrete steady state is u_j = g y_j (h - y_j) / (2 nu) + g dy^2/(8 nu)
    // (a relative O(dy^2) = (dy/h)^2 offset from the continuous one). The wall shear stress
    // is exact: mu du/dy = +rho g h / 2 at y = 0 and -rho g h / 2 at y = h (force balance).
    for scheme in [ViscousScheme::CrankNicolson, ViscousScheme::AdamsBashforth2] {
        let mut p = couette([4, 16, 4], scheme);
        p.wall_velocity = [0.0, 0.0];
        let g = 1e4; // m/s^2 (gives a centreline velocity ~ 1.8e-3 m/s)
        p.body_force = [g, 0.0, 0.0];
        let nu = p.kinematic_viscosity();
        let h = p.size[1];
        let dy = h / p.cells[1] as f64;
        let mut s = FluidSolver::new(&p).unwrap();
        let lim = s.stable_dt();
        // CN: dt making the slowest mode's CN factor (1-a)/(1+a) vanish, a = nu dt pi^2/(2 h^2);
        // AB2: its stability limit (the steady state does not depend on dt).
        let dt = match scheme {
            ViscousScheme::CrankNicolson => 2.0 * h * h / (nu * std::f64::consts::PI.powi(2)),
            ViscousScheme::AdamsBashforth2 => lim.viscous_explicit,
        };
        let steps = match scheme {
            ViscousScheme::CrankNicolson => 3000,
            ViscousScheme::AdamsBashforth2 => 3000,
        };
        let mut d = None;
        for _ in 0..steps {
            d = Some(s.step(dt).unwrap());
        }
        let d = d.unwrap();
        let want: Vec<f64> = s
            .grid()
            .cell_centres_y()
            .iter()
            .map(|&y| g * y * (h - y) / (2.0 * nu) + g * dy * dy / (8.0 * nu))
            .collect();
        let umax = max_abs(&want);
        let err = max_diff(&s.mean_profile(), &want) / umax;
        let tau = p.density * g * h / 2.0;
        let [t0, t1] = d.wall_shear_stress;
        let tau_err = (t0 / tau - 1.0).abs().max((t1 / -tau - 1.0).abs());
        let plane_err = max_diff(s.u(), &{
            // every x-z point of a y-row equals the row mean (no spurious 3D motion)
            let mut m = vec![0.0; s.u().len()];
            let prof = s.mean_profile();
            let [nx, ny, nz] = p.cells;
            for k in 0..nz {
                for j in 0..ny {
                    for i in 0..nx {
                        m[s.grid().index(i, j, k)] = prof[j];
                    }
                }
            }
            m
        }) / umax;
        println!(
            "Poiseuille {scheme:?}: profile err {err:.2e}, wall stress err {tau_err:.2e}, \
             3D err {plane_err:.2e}, |v|,|w| {:.1e} {:.1e}",
            max_abs(s.v()),
            max_abs(s.w())
        );
        // Round-off after the transient has decayed below it (slowest mode factor per step
        // ~0.99 for AB2 over 3000 steps and 0 for CN; the CN fast modes decay like 0.98^n):
        // 1e-10 relative.
        assert!(err < 1e-10, "{scheme:?}: {err}");
        assert!(tau_err < 1e-10, "{scheme:?}: {tau_err}");
        assert!(plane_err < 1e-12);
        assert!(max_abs(s.v()) < 1e-12 * umax && max_abs(s.w()) < 1e-12 * umax);
    }
}
