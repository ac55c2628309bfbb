//! Pressure Poisson equation of the projection, eq. (5): `L phi = div(u*) / dt` with
//! `d phi / dy = 0` on the walls, solved directly ([`crate::spectral`]).

use crate::kernel;
use crate::solver::FluidSolver;

impl FluidSolver {
    /// Divergence of `u*` into `div` and the solution `phi` (m^2/s^2) into `phi`.
    pub(crate) fn poisson(&mut self, dt: f64) {
        let st = &self.stencil;
        let (u, v, w) = (&self.u[..], &self.v[..], &self.w[..]);
        kernel::fill(st.n, &mut self.div, |i, j, k| st.div(u, v, w, i, j, k));
        let div = &self.div;
        let inv_dt = 1.0 / dt;
        kernel::fill(st.n, &mut self.phi, |i, j, k| div[st.id(i, j, k)] * inv_dt);
        self.spectral.solve(&self.op_p, &mut self.phi);
    }
}
