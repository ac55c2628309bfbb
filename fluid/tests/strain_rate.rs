//! The local strain rate behind the apparent solid fraction (paper section 4.4).

mod common;

use common::couette;
use fluid::{FluidSolver, Sphere, ViscousScheme};

/// Plane Couette: sqrt(2 S:S) = |dU/dy| in every cell, the wall cells included (the one-sided
/// difference is exact for a linear profile), so no cell is immobile below the shear rate and
/// every cell is below twice it.
#[test]
fn simple_shear_has_the_shear_rate_everywhere() {
    let params = couette([8, 12, 6], ViscousScheme::CrankNicolson);
    let mut s = FluidSolver::new(&params).unwrap();
    s.set_linear_shear_profile();
    let rate = params.mean_shear_rate();
    assert!(rate > 0.0);
    for (i, j, k) in [(0, 0, 0), (3, 5, 2), (7, 11, 5), (2, 1, 4)] {
        let r = s.local_strain_rate(i, j, k);
        assert!(
            (r / rate - 1.0).abs() < 1e-12,
            "cell ({i},{j},{k}): {r} vs {rate}"
        );
    }
    let mut mask = fluid::ApparentScratch::default();
    assert_eq!(s.apparent_solid_fraction(0.999 * rate, &[], &mut mask), 0.0);
    assert_eq!(s.apparent_solid_fraction(1.001 * rate, &[], &mut mask), 1.0);
    assert_eq!(s.apparent_solid_fraction(0.0, &[], &mut mask), 0.0);
    // A sphere adds its cells (centres inside), the periodic images included: 4/3 pi r^3
    // within the discretisation of a sphere of 3 cells radius (+-15 %).
    let h = s.grid().spacing[0];
    let r = 3.0 * h;
    let sphere = Sphere {
        position: [0.2 * h, 6.0 * h, 0.5 * h],
        radius: r,
        ..Sphere::default()
    };
    let cells = s.apparent_solid_fraction(0.5 * rate, &[sphere], &mut mask) * (8 * 12 * 6) as f64;
    let exact = 4.0 / 3.0 * std::f64::consts::PI * 27.0;
    assert!(
        (cells / exact - 1.0).abs() < 0.15,
        "{cells} cells vs {exact}"
    );
}

/// A rigid translation with the walls (no slip) has no strain anywhere; a pure extension u = e x, v = -e y keeps
/// sqrt(2 S:S) = 2 e (S = diag(e, -e, 0)). Periodic in x breaks u = e x at the seam, so the
/// extension is checked in interior cells only.
#[test]
fn rigid_motion_is_immobile_and_extension_has_its_rate() {
    let mut params = couette([8, 8, 8], ViscousScheme::CrankNicolson);
    params.wall_velocity = [0.3, 0.3];
    let mut s = FluidSolver::new(&params).unwrap();
    s.set_velocity(|_| 0.3, |_| 0.0, |_| 0.0);
    assert_eq!(
        s.apparent_solid_fraction(1e-9, &[], &mut fluid::ApparentScratch::default()),
        1.0
    );
    let e = 1e4;
    params.wall_velocity = [0.0, 0.0];
    let mut s = FluidSolver::new(&params).unwrap();
    s.set_velocity(|x| e * x[0], |x| -e * x[1], |_| 0.0);
    for (i, j, k) in [(2, 3, 4), (4, 4, 1), (5, 2, 6)] {
        let r = s.local_strain_rate(i, j, k);
        assert!(
            (r / (2.0 * e) - 1.0).abs() < 1e-9,
            "cell ({i},{j},{k}): {r}"
        );
    }
}
