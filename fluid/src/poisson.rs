//! Pressure Poisson equation of the projection, eq. (5): `L phi = div(u*) / dt` with
//! `d phi / dy = 0` on the walls, solved directly ([`crate::spectral`]).

use rayon::prelude::*;

use crate::solver::FluidSolver;

impl FluidSolver {
    /// Divergence of `u*` into `div` and the solution `phi` (m^2/s^2) into `phi`.
    pub(crate) fn poisson(&mut self, dt: f64) {
        let st = &self.stencil;
        let [nx, ny, _] = st.n;
        let fields = [&self.u[..], &self.v[..], &self.w[..]];
        let inv_dt = 1.0 / dt;
        // Row by row (`Stencil::div_row`, the arithmetic of `Stencil::div`).
        self.div
            .par_chunks_mut(nx * ny)
            .zip(self.phi.par_chunks_mut(nx * ny))
            .enumerate()
            .for_each(|(k, (dp, pp))| {
                for j in 0..ny {
                    let (dr, pr) = (&mut dp[j * nx..(j + 1) * nx], &mut pp[j * nx..(j + 1) * nx]);
                    st.div_row(fields, j, k, dr);
                    for (p, d) in pr.iter_mut().zip(dr.iter()) {
                        *p = d * inv_dt;
                    }
                }
            });
        self.spectral.solve(&self.op_p, &mut self.phi);
    }
}
