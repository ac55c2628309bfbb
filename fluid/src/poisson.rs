//! Pressure Poisson equation of the projection, eq. (5): `L phi = div(u*) / dt` with
//! `d phi / dy = 0` on the walls, solved directly ([`crate::spectral`]).

use rayon::prelude::*;

use crate::operators::Stencil;
use crate::params::ViscousScheme;
use crate::simd::multiversion;
use crate::solver::FluidSolver;

impl FluidSolver {
    /// Divergence of `u*` into `div` (Crank-Nicolson only) and the solution `phi`
    /// (m^2/s^2) into `phi`; `poll` is called between the two
    /// ([`crate::StepHooks::between_stages`]).
    pub(crate) fn poisson(&mut self, dt: f64, poll: &mut dyn FnMut()) {
        let st = &self.stencil;
        let [nx, ny, _] = st.n;
        let fields = [&self.u[..], &self.v[..], &self.w[..]];
        let inv_dt = 1.0 / dt;
        // Only the Crank-Nicolson pressure update reads the divergence again
        // (`correct`); with AB2 it goes straight into the right-hand side.
        let keep = self.params.viscous == ViscousScheme::CrankNicolson;
        self.div
            .par_chunks_mut(nx * ny)
            .zip(self.phi.par_chunks_mut(nx * ny))
            .enumerate()
            .for_each(|(k, (dp, pp))| right_hand_side(st, fields, inv_dt, keep, dp, pp, k));
        poll();
        self.spectral.solve(&self.op_p, &mut self.phi);
    }
}

multiversion! {
    /// `div(u*) / dt` of z-plane `k` into `pp`, and `div(u*)` into `dp` if `keep`: row by row
    /// (`Stencil::div_row`, the arithmetic of `Stencil::div`).
    ///
    /// Compiled for the baseline, AVX2 and AVX-512 ([`crate::simd`]); the widest the CPU
    /// has runs.
    fn right_hand_side(
        st: &Stencil,
        fields: [&[f64]; 3],
        inv_dt: f64,
        keep: bool,
        dp: &mut [f64],
        pp: &mut [f64],
        k: usize,
    ) {
        let nx = st.n[0];
        for j in 0..st.n[1] {
            let (dr, pr) = (&mut dp[j * nx..(j + 1) * nx], &mut pp[j * nx..(j + 1) * nx]);
            if keep {
                st.div_row(fields, j, k, dr);
                for (p, d) in pr.iter_mut().zip(dr.iter()) {
                    *p = d * inv_dt;
                }
            } else {
                st.div_row(fields, j, k, pr);
                pr.iter_mut().for_each(|p| *p *= inv_dt);
            }
        }
    }
}
