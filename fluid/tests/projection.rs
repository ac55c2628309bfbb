//! Projection to round-off divergence, energy conservation of the advection operator, the
//! AB2 stability bound, and the step refusal messages.

mod common;

use common::{couette, max_abs, noise, periodic_box};
use fluid::operators::Stencil;
use fluid::{FluidError, FluidParams, FluidSolver, ViscousScheme, YBoundary};

fn random_solver(params: &FluidParams, amp: f64) -> FluidSolver {
    let mut s = FluidSolver::new(params).unwrap();
    let n = s.grid().len();
    let (a, b, c) = (noise(n, 1), noise(n, 2), noise(n, 3));
    let vel = s.velocity_mut();
    for q in 0..n {
        vel.u[q] = amp * a[q];
        vel.v[q] = amp * b[q];
        vel.w[q] = amp * c[q];
    }
    s
}

fn both_boundaries() -> [FluidParams; 2] {
    let walls = FluidParams {
        cells: [16, 12, 10],
        ..couette([16, 12, 10], ViscousScheme::CrankNicolson)
    };
    let periodic = FluidParams {
        y_boundary: YBoundary::Periodic,
        ..walls.clone()
    };
    [walls, periodic]
}

#[test]
fn divergence_after_projection_is_round_off() {
    for p in both_boundaries() {
        let amp = 0.25; // m/s, the Couette wall speed
        let mut s = random_solver(&p, amp);
        let before = s.max_divergence();
        s.project();
        let after = s.max_divergence();
        // Bound: after projection the divergence is round-off of differences of O(amp)
        // velocities over dx, ~ eps amp / dx times a small factor (measured 2e-15 amp/dx,
        // i.e. ~1.5e-9 1/s here, against 3e6 1/s before). We require < 1e-13 amp / dx;
        // any inconsistency between the discrete divergence, gradient and Poisson operator
        // would leave O(1e-3..1) amp/dx.
        let scale = amp / p.size[0] * p.cells[0] as f64;
        println!(
            "{:?}: max div before {before:.2e} 1/s, after {after:.2e} 1/s ({:.1e} of amp/dx)",
            p.y_boundary,
            after / scale
        );
        assert!(after < 1e-13 * scale, "{after}");
        // The projection is idempotent (a second one changes the field by round-off only).
        let u1 = s.u().to_vec();
        s.project();
        assert!(common::max_diff(&u1, s.u()) < 1e-13 * amp);
    }
}

#[test]
fn advection_conserves_kinetic_energy_of_solenoidal_fields() {
    // Morinishi et al. (1998): the staggered divergence form conserves sum(u . N(u)) dV = 0 when
    // the discrete continuity equation holds. Check to round-off on a projected random field
    // (with walls the advective wall fluxes vanish because v = 0 there; the wall velocity does
    // not enter the advection stencil).
    for p in both_boundaries() {
        {
            let mut s = random_solver(&p, 0.25);
            s.project();
            let st = Stencil::new(s.grid(), p.y_boundary == YBoundary::Walls);
            let [nx, ny, nz] = p.cells;
            let (u, v, w) = (s.u(), s.v(), s.w());
            let (mut sum, mut abs_sum) = (0.0, 0.0);
            for k in 0..nz {
                for j in 0..ny {
                    for i in 0..nx {
                        let id = st.id(i, j, k);
                        for t in [
                            u[id] * st.adv_u(u, v, w, i, j, k),
                            v[id] * st.adv_v(u, v, w, i, j, k),
                            w[id] * st.adv_w(u, v, w, i, j, k),
                        ] {
                            sum += t;
                            abs_sum += t.abs();
                        }
                    }
                }
            }
            let rel = sum.abs() / abs_sum;
            println!("{:?}: sum u.N / sum |u.N| = {rel:.2e}", p.y_boundary);
            // Round-off of a sum of ~6000 terms: ~1e-16 * sqrt(6000) ~ 1e-14; bound 1e-12.
            assert!(rel < 1e-12, "{rel}");
        }
    }
}

#[test]
fn ab2_viscous_bound_is_sharp() {
    // The most negative eigenvalue of the discrete Laplacian on an even periodic grid is
    // -4 (1/dx^2 + 1/dy^2 + 1/dz^2), attained by the checkerboard (-1)^(i+j+k). With
    // u = -v = eps (-1)^(i+j+k) on a cube the field is discretely solenoidal, so it is an exact
    // eigenmode of the viscous step. AB2 is stable for nu dt sum 4/h^2 <= 1 (interval [-1, 0]):
    // 2% below the bound the mode decays, 2% above it grows (roots of
    // z^2 - (1 + 3h/2) z + h/2 at h = -1.02: |z| = 1.013 per step).
    let grow = |factor: f64| {
        let p = periodic_box([8, 8, 8], 1e-3, ViscousScheme::AdamsBashforth2);
        let mut s = FluidSolver::new(&p).unwrap();
        let eps = 1e-9;
        s.set_velocity(
            |x| {
                let idx =
                    (x[0] * 8.0).round() + (x[1] * 8.0 - 0.5).round() + (x[2] * 8.0 - 0.5).round();
                eps * if idx as i64 % 2 == 0 { 1.0 } else { -1.0 }
            },
            |x| {
                let idx =
                    (x[0] * 8.0 - 0.5).round() + (x[1] * 8.0).round() + (x[2] * 8.0 - 0.5).round();
                -eps * if idx as i64 % 2 == 0 { 1.0 } else { -1.0 }
            },
            |_| 0.0,
        );
        assert!(s.max_divergence() < 1e-20);
        let dt = factor * s.stable_dt().viscous_explicit;
        let e0 = s.kinetic_energy();
        for _ in 0..400 {
            s.step_unchecked(dt).unwrap();
        }
        (s.kinetic_energy() / e0).sqrt()
    };
    let below = grow(0.98);
    let above = grow(1.02);
    println!(
        "AB2 checkerboard amplitude after 400 steps: 0.98x limit {below:.2e}, 1.02x {above:.2e}"
    );
    assert!(below < 1e-3, "{below}");
    assert!(above > 1e2, "{above}");
}

#[test]
fn refuses_advective_cfl_and_bad_dt() {
    let p = couette([8, 8, 8], ViscousScheme::CrankNicolson);
    let mut s = FluidSolver::new(&p).unwrap();
    s.set_linear_shear_profile();
    let lim = s.stable_dt();
    assert_eq!(lim.viscous, f64::INFINITY);
    // max|u| = U/2 = 0.25 m/s, dx = 5e-6/8 m: advective limit 0.5 dx / 0.25.
    let want = 0.5 * (5e-6 / 8.0) / 0.25;
    assert!((lim.advective / want - 1.0).abs() < 1e-12);
    let err = s.step(1.5 * lim.advective).unwrap_err();
    let msg = err.to_string();
    println!("{msg}");
    assert!(matches!(err, FluidError::UnstableTimeStep { .. }));
    assert!(msg.contains("advective CFL") && msg.contains(&format!("{:e}", lim.max_dt)));
    assert!(matches!(s.step(-1.0), Err(FluidError::InvalidTimeStep(_))));
    assert!(matches!(
        s.step(f64::NAN),
        Err(FluidError::InvalidTimeStep(_))
    ));
    // The limit itself is accepted and the CFL reported is then MAX_CFL.
    let d = s.step(lim.advective).unwrap();
    assert!((d.cfl - fluid::MAX_CFL).abs() < 1e-12);
    assert!(max_abs(s.v()) < 1e-12);
}

#[test]
fn invalid_params_are_rejected_with_a_message() {
    let mut p = FluidParams::default();
    p.cells[1] = 1;
    let e = FluidSolver::new(&p).unwrap_err().to_string();
    assert!(e.contains("at least 2 cells in y"), "{e}");
    let p = FluidParams {
        viscosity: -1.0,
        ..FluidParams::default()
    };
    assert!(
        FluidSolver::new(&p)
            .unwrap_err()
            .to_string()
            .contains("viscosity")
    );
}
