//! Projection (SMAC correction): `u^(n+1) = u* - dt grad phi`, and the pressure update
//! `p^(n+1) = p^n + rho (phi - nu dt/2 L phi)` (the last term only with Crank-Nicolson;
//! Brown, Cortez & Minion 2001; CaNS, Costa 2018, eq. 9), with `L phi = div(u*) / dt`.

use rayon::prelude::*;

use crate::operators::Stencil;
use crate::params::ViscousScheme;
use crate::simd::multiversion;
use crate::solver::FluidSolver;

impl FluidSolver {
    /// Projects the velocity onto divergence-free fields and updates the pressure (Pa).
    ///
    /// Row kernels over contiguous x rows, parallel over z-planes: the same arithmetic per
    /// point as `u -= dt * Stencil::grad_x(phi)` (and `grad_y`, `grad_z`), tested against
    /// them (`correct_rows_match_point_operators`).
    pub(crate) fn correct(&mut self, dt: f64) {
        let st = &self.stencil;
        let plane = st.n[0] * st.n[1];
        let phi = &self.phi[..];
        let rho = self.params.density;
        let half_nu = match self.params.viscous {
            ViscousScheme::CrankNicolson => 0.5 * self.nu,
            ViscousScheme::AdamsBashforth2 => 0.0,
        };
        let div = &self.div[..];
        let (u, v, w) = (&mut self.u, &mut self.v, &mut self.w);
        let c = Correction {
            st,
            phi,
            div,
            dt,
            rho,
            half_nu,
        };
        // Velocity and pressure of each z-plane in one parallel loop.
        u.par_chunks_mut(plane)
            .zip(v.par_chunks_mut(plane))
            .zip(w.par_chunks_mut(plane))
            .zip(self.p.par_chunks_mut(plane))
            .enumerate()
            .for_each(|(k, (((pu, pv), pw), pp))| correct_plane(&c, pu, pv, pw, pp, k));
    }
}

/// What the correction of a plane reads: the stencil, `phi` (m^2/s^2) and `div(u*)` (1/s,
/// read only with Crank-Nicolson), `dt` (s), `rho` (kg/m^3), `nu / 2` (m^2/s, 0 with AB2).
struct Correction<'a> {
    st: &'a Stencil,
    phi: &'a [f64],
    div: &'a [f64],
    dt: f64,
    rho: f64,
    half_nu: f64,
}

multiversion! {
    /// `u -= dt grad phi` for the three components of z-plane `k` (`pu`, `pv`, `pw`, `pp`: that
    /// plane of u, v, w, p), row by row, and the pressure update.
    ///
    /// Compiled for the baseline, AVX2 and AVX-512 ([`crate::simd`]); the widest the CPU
    /// has runs.
    fn correct_plane(
        c: &Correction<'_>,
        pu: &mut [f64],
        pv: &mut [f64],
        pw: &mut [f64],
        pp: &mut [f64],
        k: usize,
    ) {
        let (st, phi, dt) = (c.st, c.phi, c.dt);
        let [nx, ny, _] = st.n;
        let plane = nx * ny;
        let [idx, idy, idz] = st.inv_h;
        let km = st.km[k];
        for j in 0..ny {
            let o = j * nx;
            let cr = &phi[k * plane + o..k * plane + o + nx];
            // u: the x neighbour, wrapped at i = 0.
            let ru = &mut pu[o..o + nx];
            ru[0] -= dt * ((cr[0] - cr[st.im[0]]) * idx);
            for i in 1..nx {
                ru[i] -= dt * ((cr[i] - cr[i - 1]) * idx);
            }
            // v: the row below (none on the wall face j = 0, where v stays 0).
            if !(st.walls && j == 0) {
                let b = st.id(0, st.jm[j], k);
                let s = &phi[b..b + nx];
                for (x, (pc, ps)) in pv[o..o + nx].iter_mut().zip(cr.iter().zip(s)) {
                    *x -= dt * ((pc - ps) * idy);
                }
            }
            // w: the row behind.
            let b = st.id(0, j, km);
            let s = &phi[b..b + nx];
            for (x, (pc, ps)) in pw[o..o + nx].iter_mut().zip(cr.iter().zip(s)) {
                *x -= dt * ((pc - ps) * idz);
            }
        }
        let (f, d) = (
            &phi[k * plane..(k + 1) * plane],
            &c.div[k * plane..(k + 1) * plane],
        );
        let rho = c.rho;
        if c.half_nu == 0.0 {
            // AB2: `f - 0 d` is `f` (the divergence is not kept then, `poisson`).
            for (x, f) in pp.iter_mut().zip(f) {
                *x += rho * f;
            }
        } else {
            for (x, (f, d)) in pp.iter_mut().zip(f.iter().zip(d)) {
                *x += rho * (f - c.half_nu * d);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::ViscousScheme;
    use crate::testing::{couette, noise};

    /// The row kernels against the point operators, bit for bit, on random fields (walls
    /// in y, periodic neighbours in x and z).
    #[test]
    fn correct_rows_match_point_operators() {
        for viscous in [ViscousScheme::CrankNicolson, ViscousScheme::AdamsBashforth2] {
            let mut s = couette([7, 5, 6], viscous);
            let n = s.stencil.n;
            let len = n.iter().product();
            s.u = noise(len, 1);
            s.v = noise(len, 2);
            s.w = noise(len, 3);
            s.p = noise(len, 4);
            s.phi = noise(len, 5);
            s.div = noise(len, 6);
            let (u0, v0, w0, p0) = (s.u.clone(), s.v.clone(), s.w.clone(), s.p.clone());
            let dt = 0.37;
            s.correct(dt);
            let st = &s.stencil;
            let half_nu = if viscous == ViscousScheme::CrankNicolson {
                0.5 * s.nu
            } else {
                0.0
            };
            for k in 0..n[2] {
                for j in 0..n[1] {
                    for i in 0..n[0] {
                        let id = st.id(i, j, k);
                        let v = if st.walls && j == 0 {
                            v0[id]
                        } else {
                            v0[id] - dt * st.grad_y(&s.phi, i, j, k)
                        };
                        assert_eq!(s.u[id], u0[id] - dt * st.grad_x(&s.phi, i, j, k));
                        assert_eq!(s.v[id], v);
                        assert_eq!(s.w[id], w0[id] - dt * st.grad_z(&s.phi, i, j, k));
                        let p = p0[id] + s.params.density * (s.phi[id] - half_nu * s.div[id]);
                        assert_eq!(s.p[id], p);
                    }
                }
            }
        }
    }
}
