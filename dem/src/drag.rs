//! Optional Stokes-drag closure in the imposed linear shear flow (an approximation, off by default).
//!
//! u(y) = (shear_rate (y - Ly/2), 0, 0), fluid rotation Omega = (0, 0, -shear_rate/2);
//! F = 6 pi mu a (u(y) - v), T = 8 pi mu a^3 (Omega - omega) (isolated sphere, Stokes flow).

use crate::params::StokesDrag;
use crate::vec3::add_assign;
use std::f64::consts::PI;

/// Adds the drag force (N) and torque (N m) of every particle.
pub(crate) fn stokes_drag(
    d: &StokesDrag,
    ly: f64,
    x: &[[f64; 3]],
    v: &[[f64; 3]],
    w: &[[f64; 3]],
    r: &[f64],
    f: &mut [[f64; 3]],
    t: &mut [[f64; 3]],
) {
    let oz = -0.5 * d.shear_rate;
    for i in 0..x.len() {
        let a = r[i];
        let c = 6.0 * PI * d.viscosity * a;
        let ux = d.shear_rate * (x[i][1] - 0.5 * ly);
        add_assign(&mut f[i], [c * (ux - v[i][0]), -c * v[i][1], -c * v[i][2]]);
        let cr = 8.0 * PI * d.viscosity * a * a * a;
        add_assign(
            &mut t[i],
            [-cr * w[i][0], -cr * w[i][1], cr * (oz - w[i][2])],
        );
    }
}
