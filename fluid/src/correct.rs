//! Projection (SMAC correction): `u^(n+1) = u* - dt grad phi`, and the pressure update
//! `p^(n+1) = p^n + rho (phi - nu dt/2 L phi)` (the last term only with Crank-Nicolson;
//! Brown, Cortez & Minion 2001; CaNS, Costa 2018, eq. 9), with `L phi = div(u*) / dt`.

use crate::kernel;
use crate::params::ViscousScheme;
use crate::solver::FluidSolver;

impl FluidSolver {
    /// Projects the velocity onto divergence-free fields and updates the pressure (Pa).
    pub(crate) fn correct(&mut self, dt: f64) {
        let st = &self.stencil;
        let phi = &self.phi[..];
        let walls = st.walls;
        kernel::update(st.n, &mut self.u, |i, j, k, x| {
            *x -= dt * st.grad_x(phi, i, j, k)
        });
        kernel::update(st.n, &mut self.v, |i, j, k, x| {
            if !(walls && j == 0) {
                *x -= dt * st.grad_y(phi, i, j, k);
            }
        });
        kernel::update(st.n, &mut self.w, |i, j, k, x| {
            *x -= dt * st.grad_z(phi, i, j, k)
        });
        let rho = self.params.density;
        let half_nu = match self.params.viscous {
            ViscousScheme::CrankNicolson => 0.5 * self.nu,
            ViscousScheme::AdamsBashforth2 => 0.0,
        };
        let div = &self.div[..];
        kernel::update(st.n, &mut self.p, |i, j, k, x| {
            let id = st.id(i, j, k);
            *x += rho * (phi[id] - half_nu * div[id]);
        });
    }
}
