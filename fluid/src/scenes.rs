//! Verification scenes shared by the crate's tests and `slurry bench`, built in one place so
//! that the bench times exactly the scene the tests verify.

use crate::{
    FluidError, FluidParams, FluidSolver, IbmParams, Kajishima2001Ibm, ViscousScheme, YBoundary,
};

/// One sphere of radius `a` (m) on the centre plane of a unit plane-Couette cell: a 1 m
/// cube of `n`³ cells, ρ = 1 kg/m³, μ = 1 Pa s, walls at ∓γ̇/2 m/s (`shear_rate` γ̇, 1/s),
/// the flow started from the linear profile. The sphere sits on the plane y = 1/2, where
/// the undisturbed flow is at rest, off the grid's symmetry points in x and z (by +0.31
/// and −0.17 cells), held still until the caller sets its motion.
pub fn sphere_in_unit_couette(
    n: usize,
    shear_rate: f64,
    a: f64,
    viscous: ViscousScheme,
) -> Result<(FluidSolver, Kajishima2001Ibm), FluidError> {
    let p = FluidParams {
        size: [1.0; 3],
        cells: [n; 3],
        y_boundary: YBoundary::Walls,
        wall_velocity: [-0.5 * shear_rate, 0.5 * shear_rate],
        density: 1.0,
        viscosity: 1.0,
        body_force: [0.0; 3],
        viscous,
        advection: true,
    };
    let h = 1.0 / n as f64;
    let mut s = FluidSolver::new(&p)?;
    s.set_linear_shear_profile();
    let mut ibm = Kajishima2001Ibm::new(&p, 1, a, IbmParams::default())?;
    let sphere = &mut ibm.spheres_mut()[0];
    sphere.position = [0.5 + 0.31 * h, 0.5, 0.5 - 0.17 * h];
    sphere.radius = a;
    Ok((s, ibm))
}
